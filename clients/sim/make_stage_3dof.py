#!/usr/bin/python3
"""Writes deploy/examples/loop_shaping_request.json: a 3-DOF stage in the spirit of Boeren et al.,
Section V (one translation and two rotations of a plate, three actuators and three sensors), as the
modal model of their Def. 8 (3), with a "measured" FRF of it.

Plate: mass M_KG, inertias J_KGM2 about x and y. Vertical actuators at ACTUATORS and quasi-collocated
vertical sensors at SENSORS (x, y in m). The rigid-body modes, mass-normalised, are the translation z
(shape 1 / sqrt(m)) and the rotations R_x (y / sqrt(J)) and R_y (-x / sqrt(J)) evaluated at those
points: b_i for the actuators, c_i for the sensors, so P_rb = sum c_i b_i^T / s^2 couples all three
loops. Flexible modes (mass-normalised shapes at the actuator and sensor points, so c b^T is the
modal residue): the first at 129 Hz with zeta 0.00437 (B Table I) moves all three actuator and
sensor points with comparable amplitude (strongly coupled); two more below 250 Hz; six higher ones
(410 Hz - 1.8 kHz) with smaller participation, so Assumption 10 holds (sigma_max of the higher modes'
static part about 0.28 times sigma_min of the first three's).

The request: integral action below f_1 = 7 Hz, crossover 28 Hz = f_2, derivative action on the first
resonance's direction in [f_2, f_3] = [28, 250] Hz, roll-off at 500 Hz, controller at 8 kHz, the
process sensitivity judged in [40, 200] Hz (B Section V-C). The measured FRF is the model with the
1.5-sample delay of a sampled loop (ZOH and computation, 187.5 us), continuous-time data on a
log grid refined around every mode.

Run with Debian's python (numpy): /usr/bin/python3 clients/sim/make_stage_3dof.py deploy/examples
"""
import json
import os
import sys

import numpy as np

M_KG = 15.0
J_KGM2 = 0.2
ACTUATORS = np.array([[0.15, 0.15], [-0.15, 0.10], [0.0, -0.15]])
SENSORS = np.array([[0.17, 0.13], [-0.13, 0.13], [0.02, -0.17]])
FLEXIBLE = [  # (f [Hz], zeta, amplitude, shape at the actuators, shape at the sensors)
    (129.0, 0.00437, 1.0, [0.8, -0.9, 0.7], [0.9, -0.8, 0.75]),
    (185.0, 0.006, 0.35, [0.6, 0.5, 0.1], [0.55, 0.55, 0.15]),
    (232.0, 0.008, 0.3, [-0.2, 0.3, 0.9], [-0.25, 0.3, 0.85]),
]
HIGHER_HZ = [410.0, 560.0, 730.0, 980.0, 1350.0, 1800.0]
HIGHER_SHAPES = [[0.5, -0.3, 0.4], [-0.4, 0.6, 0.2], [0.3, 0.3, -0.6], [0.6, 0.2, 0.3],
                 [-0.2, 0.5, 0.5], [0.4, -0.5, 0.3]]
SAMPLE_TIME_S = 1.0 / 8000.0
DELAY_S = 1.5 * SAMPLE_TIME_S


def modes():
    out = [
        dict(omega_hz=0.0, zeta=0.0, b=[1 / np.sqrt(M_KG)] * 3, c=[1 / np.sqrt(M_KG)] * 3),
        dict(omega_hz=0.0, zeta=0.0, b=list(ACTUATORS[:, 1] / np.sqrt(J_KGM2)),
             c=list(SENSORS[:, 1] / np.sqrt(J_KGM2))),
        dict(omega_hz=0.0, zeta=0.0, b=list(-ACTUATORS[:, 0] / np.sqrt(J_KGM2)),
             c=list(-SENSORS[:, 0] / np.sqrt(J_KGM2))),
    ]
    for f, zeta, a, b, c in FLEXIBLE:
        out.append(dict(omega_hz=f, zeta=zeta, b=list(a * np.array(b)), c=list(a * np.array(c))))
    for f, shape in zip(HIGHER_HZ, HIGHER_SHAPES):
        s = np.array(shape)
        out.append(dict(omega_hz=f, zeta=0.01, b=list(0.3 * s), c=list(0.3 * (s + 0.05))))
    return [{k: (float(v) if np.isscalar(v) else [float(x) for x in v]) for k, v in m.items()}
            for m in out]


def response(freq_hz, ms):
    s = 2j * np.pi * freq_hz
    p = np.zeros((len(freq_hz), 3, 3), complex)
    for m in ms:
        w = 2 * np.pi * m["omega_hz"]
        residue = np.outer(m["c"], m["b"])
        p += residue[None] / (s * s + 2 * m["zeta"] * w * s + w * w)[:, None, None]
    return p * np.exp(-s * DELAY_S)[:, None, None]


def measured_grid(ms):
    grid = list(np.logspace(0, np.log10(3000.0), 800))
    for m in ms:
        if m["omega_hz"] > 0:
            f, z = m["omega_hz"], m["zeta"]
            grid += list(f * (1 + 0.5 * z * np.arange(-20, 21)))
    return np.unique(np.round(np.array(grid), 9))


def main(out_dir):
    ms = modes()
    rest = sum(np.outer(m["c"], m["b"]) / (2 * np.pi * m["omega_hz"]) ** 2 for m in ms[6:])
    first = sum(np.outer(m["c"], m["b"]) / (2 * np.pi * m["omega_hz"]) ** 2 for m in ms[3:6])
    print("Assumption 10 ratio:",
          np.linalg.svd(rest, compute_uv=False)[0] / np.linalg.svd(first, compute_uv=False)[-1])
    f = measured_grid(ms)
    p = response(f, ms)
    request = {
        "description": "3-DOF stage (z, Rx, Ry) after B Section V: three rigid-body modes, the "
                       "first resonance at 129 Hz strongly coupled, crossover 28 Hz, derivative "
                       "action in [28, 250] Hz (make_stage_3dof.py)",
        "output_names": ["s1", "s2", "s3"],
        "input_names": ["F1", "F2", "F3"],
        "modes": ms,
        "crossover_low_hz": 7.0,
        "crossover_high_hz": 28.0,
        "damping_band_high_hz": 250.0,
        "rolloff_hz": 500.0,
        "derivative_gain": 0.3,
        "gamma_factor": 1.1,
        "sample_time_s": SAMPLE_TIME_S,
        "performance_low_hz": 40.0,
        "performance_high_hz": 200.0,
        "measured": {
            "name": "3-DOF stage, model with a 1.5-sample delay",
            "freq_hz": [float(x) for x in f],
            "outputs": 3, "inputs": 3,
            "re": [float(x) for x in p.real.ravel()],
            "im": [float(x) for x in p.imag.ravel()],
            "sample_time_s": 0.0,
            "output_names": ["s1", "s2", "s3"],
            "input_names": ["F1", "F2", "F3"],
        },
    }
    path = os.path.join(out_dir, "loop_shaping_request.json")
    with open(path, "w") as fh:
        json.dump(request, fh, indent=1)
        fh.write("\n")
    print("wrote", path, len(f), "measured points")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
