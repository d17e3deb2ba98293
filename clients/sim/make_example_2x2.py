#!/usr/bin/python3
"""Writes the bundled example of deploy/examples: a 2x2 flexible stage and its diagonal controller.

Plant (continuous time, SI units, frequencies in Hz on the grid): a rigid body with two actuators and
two position sensors at +-a from the centre of mass, measured in actuator/sensor coordinates, so the
translation and rotation modes couple the two loops, plus three flexible modes with their own mode
shapes, and a 150 us loop delay:

    P(s) = e^{-s T_d} * sum_i  c_i b_i^T / (s^2 + 2 zeta_i w_i s + w_i^2)

Controller per loop: PID-like (integrator below f_c/8), lead around the crossover f_c = 30 Hz, and a
second-order low-pass at 10 f_c. The grid is 1000 log-spaced points from 1 Hz to 1 kHz.

Run with Debian's python (numpy): /usr/bin/python3 clients/sim/make_example_2x2.py deploy/examples
"""
import json
import os
import sys

import numpy as np

F_HZ = np.logspace(0, 3, 1000)
S = 2j * np.pi * F_HZ

MASS_KG = 5.0
ARM_M = 0.2
INERTIA_KGM2 = 2.0 * MASS_KG * ARM_M**2  # translation and rotation differ: the loops interact
DELAY_S = 150e-6
CROSSOVER_HZ = 30.0

# (frequency [Hz], damping, input shape b [2], output shape c [2])
FLEXIBLE_MODES = [
    (99.0, 0.010, [1.0, -0.6], [1.0, -0.6], 0.25),
    (179.0, 0.008, [0.5, 1.0], [0.5, 1.0], 0.2),
    (286.5, 0.012, [1.0, 0.9], [1.0, 0.9], 0.2),
]


def plant():
    p = np.zeros((len(F_HZ), 2, 2), dtype=complex)
    rigid = np.array([[1.0, 1.0], [1.0, 1.0]]) / MASS_KG + \
        np.array([[1.0, -1.0], [-1.0, 1.0]]) * ARM_M**2 / INERTIA_KGM2
    p += rigid[None, :, :] / (S**2)[:, None, None]
    for f, zeta, b, c, gain in FLEXIBLE_MODES:
        w = 2 * np.pi * f
        shape = gain * np.outer(c, b) / MASS_KG
        p += shape[None, :, :] / (S**2 + 2 * zeta * w * S + w**2)[:, None, None]
    return p * np.exp(-S * DELAY_S)[:, None, None]


def controller(p_diag_at_wc):
    wc = 2 * np.pi * CROSSOVER_HZ
    w_i = wc / 8.0
    lead_z, lead_p = wc / 3.0, wc * 3.0
    w_lp, zeta_lp = 10 * wc, 0.7
    sc = 1j * wc
    shape = lambda s: (1 + w_i / s) * (1 + s / lead_z) / (1 + s / lead_p) * \
        w_lp**2 / (s**2 + 2 * zeta_lp * w_lp * s + w_lp**2)
    k = 1.0 / abs(shape(sc) * p_diag_at_wc)
    return k * shape(S)


def frf_json(values, names_out, names_in, name):
    k, n_out, n_in = values.shape
    return {
        "name": name,
        "freq_hz": F_HZ.tolist(),
        "outputs": n_out,
        "inputs": n_in,
        "re": values.real.reshape(-1).tolist(),
        "im": values.imag.reshape(-1).tolist(),
        "sample_time_s": 0.0,
        "output_names": names_out,
        "input_names": names_in,
    }


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    p = plant()
    # Size each loop's controller on the rigid-body diagonal term at the crossover.
    wc = 2 * np.pi * CROSSOVER_HZ
    rigid_diag = (1.0 / MASS_KG + ARM_M**2 / INERTIA_KGM2) / (1j * wc) ** 2
    c_loop = controller(rigid_diag)
    c = np.zeros_like(p)
    c[:, 0, 0] = c_loop
    c[:, 1, 1] = c_loop
    plant_json = frf_json(p, ["y1", "y2"], ["u1", "u2"], "2x2 flexible stage")
    ctrl_json = frf_json(c, ["u1", "u2"], ["e1", "e2"], "diagonal PID + lead + low-pass")
    with open(os.path.join(out_dir, "plant_2x2.json"), "w") as f:
        json.dump(plant_json, f)
    with open(os.path.join(out_dir, "controller_2x2.json"), "w") as f:
        json.dump(ctrl_json, f)
    request = {"plant": plant_json, "controller": ctrl_json,
               "rga_frequencies_hz": [1.0, 30.0, 99.0], "circle_radius": 0.5}
    with open(os.path.join(out_dir, "analysis_request.json"), "w") as f:
        json.dump(request, f)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "deploy/examples")
