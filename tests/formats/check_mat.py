#!/usr/bin/python3
"""Reads a .mat file that servotune wrote, with scipy.io.loadmat (v5) or h5py (v7.3), and checks
it against an FRF in protobuf JSON: the frd layout servotune documents (ResponseData outputs x
inputs x points, Frequency in Hz, FrequencyUnit 'Hz', Ts, names and units), every value exact.

  check_mat.py FILE.mat VARIABLE EXPECTED.json     exit 0 when it matches, 1 (and why) if not
"""
import json
import sys

import h5py
import numpy as np
import scipy.io


def text_h5(f, ds):
    return "".join(chr(c) for c in np.asarray(ds).ravel())


def read_v73(path, var):
    with h5py.File(path, "r") as f:
        g = f[var]
        assert g.attrs["MATLAB_class"] == b"struct", g.attrs["MATLAB_class"]
        rd = g["ResponseData"][()]
        h = (rd["real"] + 1j * rd["imag"]).T  # HDF5 shape is MATLAB's size reversed
        freq = g["Frequency"][()].T.ravel()
        unit = text_h5(f, g["FrequencyUnit"])
        ts = float(g["Ts"][()].ravel()[0])
        names = {}
        for field in ("OutputName", "InputName", "OutputUnit", "InputUnit"):
            if field in g:
                refs = g[field][()].T.ravel()
                names[field] = [text_h5(f, f[r]) if f[r].size and f[r].attrs.get("MATLAB_class")
                                == b"char" else "" for r in refs]
        return h, freq, unit, ts, names


def read_v5(path, var):
    m = scipy.io.loadmat(path, squeeze_me=False, struct_as_record=True)
    s = m[var][0, 0]
    h = s["ResponseData"]
    freq = s["Frequency"].ravel()
    unit = str(s["FrequencyUnit"][0])
    ts = float(s["Ts"].ravel()[0])
    names = {}
    for field in ("OutputName", "InputName", "OutputUnit", "InputUnit"):
        if field in s.dtype.names:
            names[field] = [str(c[0]) if c.size else "" for c in s[field].ravel()]
    return h, freq, unit, ts, names


def main():
    path, var, expected_path = sys.argv[1:4]
    with open(path, "rb") as fh:
        is_v73 = b"MATLAB 7.3" in fh.read(128)
    h, freq, unit, ts, names = (read_v73 if is_v73 else read_v5)(path, var)
    with open(expected_path) as fh:
        e = json.load(fh)
    ny, nu, nf = e["outputs"], e["inputs"], len(e["freq_hz"])
    if h.ndim == 2:  # a 1 x 1 x nf array may come back with its trailing dims squeezed
        h = h.reshape(ny, nu, nf)
    errors = []
    if h.shape != (ny, nu, nf):
        errors.append("ResponseData is %s, expected %s" % (h.shape, (ny, nu, nf)))
    else:
        re = np.array(e["re"]).reshape(nf, ny, nu).transpose(1, 2, 0)
        im = np.array(e["im"]).reshape(nf, ny, nu).transpose(1, 2, 0)
        if not (np.array_equal(h.real, re) and np.array_equal(h.imag, im)):
            errors.append("ResponseData differs")
    if not np.array_equal(freq, np.array(e["freq_hz"])):
        errors.append("Frequency differs")
    if unit != "Hz":
        errors.append("FrequencyUnit is %r" % unit)
    if ts != e.get("sample_time_s", 0.0):
        errors.append("Ts is %r" % ts)
    for field, key in (("OutputName", "output_names"), ("InputName", "input_names"),
                       ("OutputUnit", "output_units"), ("InputUnit", "input_units")):
        if e.get(key) and names.get(field) != e[key]:
            errors.append("%s is %r, expected %r" % (field, names.get(field), e[key]))
    if errors:
        print("; ".join(errors))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
