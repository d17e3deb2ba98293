#!/usr/bin/python3
"""Writes a bundled SISO example of deploy/examples: a conditionally stable motion loop (issue 21).

Plant (continuous time, SI units): a 1 kg mass whose sensor sees a 420 Hz resonance (zeta 0.05),

    P(s) = 1 / (m s^2) * w_r^2 / (s^2 + 2 zeta_r w_r s + w_r^2)

Controller: lead (zero at f_c/3, pole at 3 f_c) + PI (zero at f_c/8) + second-order low-pass
(1 kHz, zeta 0.7), the gain set so that |P C| = 1 at f_c = 50 Hz:

    C(s) = k (1 + s/w_z) / (1 + s/w_p) * (s + w_i) / s * w_l^2 / (s^2 + 2 zeta_l w_l s + w_l^2)

The double integrator and the PI take the phase below -180 deg at low frequency and the lead lifts
it above near the crossover, so the loop is conditionally stable: Octave's `margin` reports the
upper gain margin (16.16 dB at 249.90 Hz) and a phase margin of 41.30 deg at 50 Hz, and a gain
reduction by 18.82 dB (the phase crossover at 11.34 Hz) destabilises it too.
tests/analysis/analysis_margins_test.cc holds `servotune analyze` on these files against Octave.
The grid is 2000 log-spaced points from 1 Hz to 2 kHz.

Run with Debian's python (numpy): /usr/bin/python3 clients/sim/make_example_mass_420hz.py deploy/examples
"""
import json
import os
import sys

import numpy as np

F_HZ = np.logspace(0, np.log10(2000.0), 2000)
S = 2j * np.pi * F_HZ

MASS_KG = 1.0
RESONANCE_HZ, RESONANCE_ZETA = 420.0, 0.05
CROSSOVER_HZ = 50.0
LOW_PASS_HZ, LOW_PASS_ZETA = 1000.0, 0.7


def plant(s):
    w_r = 2 * np.pi * RESONANCE_HZ
    return 1.0 / (MASS_KG * s**2) * w_r**2 / (s**2 + 2 * RESONANCE_ZETA * w_r * s + w_r**2)


def controller_shape(s):
    w_c = 2 * np.pi * CROSSOVER_HZ
    w_z, w_p, w_i = w_c / 3.0, 3.0 * w_c, w_c / 8.0
    w_l = 2 * np.pi * LOW_PASS_HZ
    return (1 + s / w_z) / (1 + s / w_p) * (s + w_i) / s * \
        w_l**2 / (s**2 + 2 * LOW_PASS_ZETA * w_l * s + w_l**2)


def frf_json(values, name, output_name, input_name):
    return {
        "name": name,
        "freq_hz": F_HZ.tolist(),
        "outputs": 1,
        "inputs": 1,
        "re": values.real.tolist(),
        "im": values.imag.tolist(),
        "sample_time_s": 0.0,
        "output_names": [output_name],
        "input_names": [input_name],
    }


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    s_c = 2j * np.pi * CROSSOVER_HZ
    k = 1.0 / abs(plant(s_c) * controller_shape(s_c))
    files = {
        "mass_420hz_plant.json":
            frf_json(plant(S), "1 kg mass with a 420 Hz resonance", "x", "F"),
        "mass_420hz_controller.json":
            frf_json(k * controller_shape(S), "lead + PI + low-pass, 50 Hz crossover", "F", "e"),
    }
    for name, frf in files.items():
        with open(os.path.join(out_dir, name), "w") as f:
            json.dump(frf, f)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "deploy/examples")
