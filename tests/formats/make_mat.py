#!/usr/bin/python3
"""MATLAB .mat test files made without servotune: v5 by scipy.io.savemat, v7.3 by h5py in the
layout MATLAB writes (an HDF5 file behind a 512-byte MAT header; every variable a dataset or a
group with a MATLAB_class attribute; arrays stored transposed, i.e. the HDF5 shape is MATLAB's
size reversed; complex numbers as a compound of 'real' and 'imag'; char arrays as uint16).

  make_mat.py OUT_DIR

writes OUT_DIR/*.mat and, for each good file, OUT_DIR/<name>.expected.json (protobuf JSON of
servotune.v1.FrequencyResponse: what the reader must produce, values exactly as stored).
"""
import json
import math
import os
import sys
import time

import h5py
import numpy as np
import scipy.io

NF = 60
F_HZ = np.geomspace(2.0, 2000.0, NF)
OUT = ["x", "y"]
IN = ["Fx", "Fy", "Tz"]


def response():
    """H (2 x 3 x NF), a lightly damped mode per entry with coupling of both signs."""
    h = np.zeros((2, 3, NF), complex)
    s = 2j * np.pi * F_HZ
    for o in range(2):
        for i in range(3):
            w = 2 * np.pi * (50.0 + 70 * o + 20 * i)
            h[o, i, :] = (1 + o - 0.5 * i) * (-1) ** (o * i) * w * w / (s * s + 0.04 * w * s + w * w)
    return h


def expected(path, h, f_hz, names=True, units=True, ts=0.0):
    ny, nu, nf = h.shape
    re, im = [], []
    for k in range(nf):
        for o in range(ny):
            for i in range(nu):
                re.append(float(h[o, i, k].real))
                im.append(float(h[o, i, k].imag))
    e = {"freq_hz": [float(v) for v in f_hz], "outputs": ny, "inputs": nu, "re": re, "im": im,
         "sample_time_s": ts}
    if names:
        e["output_names"] = OUT[:ny]
        e["input_names"] = IN[:nu]
    if units:
        e["output_units"] = ["m"] * ny
        e["input_units"] = ["N", "N", "N m"][:nu]
    with open(path[:-4] + ".expected.json", "w") as fh:
        json.dump(e, fh)


def cell(strings):
    c = np.empty((len(strings), 1), dtype=object)
    for j, s in enumerate(strings):
        c[j, 0] = s
    return c


def frd_struct(h, w, unit, ts=0.0):
    return {"ResponseData": h, "Frequency": w.reshape(-1, 1), "FrequencyUnit": unit, "Ts": ts,
            "OutputName": cell(OUT), "InputName": cell(IN), "OutputUnit": cell(["m", "m"]),
            "InputUnit": cell(["N", "N", "N m"])}


# ---- v7.3 in MATLAB's HDF5 layout ------------------------------------------------------------
def mat73_header():
    text = ("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: %s HDF5 schema 1.00 ."
            % time.strftime("%a %b %d %H:%M:%S %Y", time.gmtime(0)))
    header = text.encode().ljust(116, b" ") + b"\0" * 8 + b"\x00\x02" + b"IM"
    return header.ljust(512, b"\0")


def set_class(obj, matlab_class):
    """MATLAB_class as MATLAB writes it: a fixed-length ASCII string, H5T_STR_NULLTERM, sized to
    the name (h5py's default for bytes would be NULLPAD)."""
    tid = h5py.h5t.C_S1.copy()
    tid.set_size(len(matlab_class))
    tid.set_strpad(h5py.h5t.STR_NULLTERM)
    space = h5py.h5s.create(h5py.h5s.SCALAR)
    attr = h5py.h5a.create(obj.id, b"MATLAB_class", tid, space)
    attr.write(np.array(matlab_class.encode(), dtype="S%d" % len(matlab_class)), mtype=tid)


def set_fields(group, names):
    """MATLAB_fields of a struct: a vector of variable-length arrays of single characters."""
    vlen = h5py.vlen_dtype(np.dtype("S1"))
    group.attrs.create("MATLAB_fields", [np.array(list(n), "S1") for n in names], dtype=vlen)


def h5_double(parent, name, array):
    """A MATLAB double array (complex when array is): HDF5 shape = MATLAB size reversed."""
    a = np.asarray(array)
    if a.ndim < 2:
        a = a.reshape(1, -1) if a.ndim == 1 else a.reshape(1, 1)  # MATLAB sizes are >= 2-D
    data = a.T  # numpy's C order of the transpose = MATLAB's column-major order
    if np.iscomplexobj(data):
        ctype = np.dtype([("real", "<f8"), ("imag", "<f8")])
        c = np.empty(data.shape, ctype)
        c["real"], c["imag"] = data.real, data.imag
        data = c
    ds = parent.create_dataset(name, data=data)
    set_class(ds, "double")
    return ds


def h5_char(parent, name, text):
    ds = parent.create_dataset(name, data=np.array([[ord(c)] for c in text], "<u2"))
    set_class(ds, "char")
    ds.attrs["MATLAB_int_decode"] = np.int32(2)
    return ds


def write_mat73(path, variables):
    """variables: name -> ndarray (double) | str (char) | dict (struct of those)."""
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            if isinstance(value, dict):
                g = f.create_group(name)
                set_class(g, "struct")
                set_fields(g, list(value))
                for field, v in value.items():
                    (h5_char if isinstance(v, str) else h5_double)(g, field, v)
            elif isinstance(value, str):
                h5_char(f, name, value)
            else:
                h5_double(f, name, value)
    with open(path, "r+b") as fh:
        fh.write(mat73_header())


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    p = lambda name: os.path.join(out, name)
    h = response()
    w = 2 * np.pi * F_HZ

    # v5: an frd's fields in a struct, Frequency in rad/s (MATLAB's default unit).
    scipy.io.savemat(p("v5_frd_struct.mat"), {"sys": frd_struct(h, w, "rad/s"), "note": "x"})
    expected(p("v5_frd_struct.mat"), h, w / (2 * np.pi))
    # v5, compressed, in Hz, a discrete-time frd (Ts = 0.1 ms).
    scipy.io.savemat(p("v5_frd_hz_compressed.mat"),
                     {"G": frd_struct(h, F_HZ, "Hz", ts=1e-4)}, do_compression=True)
    expected(p("v5_frd_hz_compressed.mat"), h, F_HZ, ts=1e-4)
    # v5, the frd fields as top-level variables (no unit given: rad/s).
    scipy.io.savemat(p("v5_top_level.mat"), {"ResponseData": h, "Frequency": w})
    expected(p("v5_top_level.mat"), h, w / (2 * np.pi), names=False, units=False)
    # v5, plain arrays named by --var H,f (f in Hz), beside another variable.
    scipy.io.savemat(p("v5_plain.mat"), {"H": h, "f": F_HZ, "coherence": np.ones(NF)})
    expected(p("v5_plain.mat"), h, F_HZ, names=False, units=False)
    # v5, a SISO response as a plain vector.
    scipy.io.savemat(p("v5_siso_vector.mat"), {"H": h[0, 0, :], "f": F_HZ})
    expected(p("v5_siso_vector.mat"), h[:1, :1, :], F_HZ, names=False, units=False)

    # v7.3: the same frd struct (without the name cells), and plain arrays.
    write_mat73(p("v73_frd_struct.mat"),
                {"sys": {"ResponseData": h, "Frequency": w.reshape(-1, 1),
                         "FrequencyUnit": "rad/s", "Ts": np.array(0.0)}})
    expected(p("v73_frd_struct.mat"), h, w / (2 * np.pi), names=False, units=False)
    write_mat73(p("v73_plain.mat"), {"H": h, "f": F_HZ.reshape(-1, 1)})
    expected(p("v73_plain.mat"), h, F_HZ, names=False, units=False)

    # Malformed.
    bad = h.copy()
    bad[1, 2, 16] = complex(float("nan"), 0.0)
    scipy.io.savemat(p("bad_nan.mat"), {"sys": frd_struct(bad, w, "rad/s")})
    scipy.io.savemat(p("bad_lengths.mat"), {"sys": frd_struct(h[:, :, :50], w, "rad/s")})
    wd = w.copy()
    wd[30] = wd[29]
    scipy.io.savemat(p("bad_frequency.mat"), {"sys": frd_struct(h, wd, "rad/s")})
    scipy.io.savemat(p("bad_unit.mat"), {"sys": frd_struct(h, w, "furlongs")})
    scipy.io.savemat(p("bad_no_frd.mat"), {"H": h, "f": F_HZ})
    with open(p("bad_not_mat.mat"), "w") as fh:
        fh.write("freq_hz,1_1_re,1_1_im\n1,2,3\n")


if __name__ == "__main__":
    main()
