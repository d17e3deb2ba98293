#!/usr/bin/python3
"""Writes deploy/examples/suspended_beam.json: the suspended beam of M 5.5.1 as a modal model.

2x2 after static decoupling: inputs (F_y [N], T_z [N m]) -> outputs (y [m], R_z [rad]), F_s = 128 Hz.
Rigid modes (omega 0): translation with mass M_KG, rotation with inertia J_KGM2; one flexible mode
(FLEX_HZ) whose shape appears in both y and R_z and is driven by both inputs, so it couples the loops.
Feedback per loop: PD (series form k (1 + s/w_d) / (1 + s/w_lp), w_d = w_c/3, w_lp = 3 w_c, k so that
|C G_rigid| = 1 at the crossover w_c) times a notch at the flexible mode, discretised by Tustin. The
script checks the closed loop of the full 2x2 discrete system (ZOH plant, Tustin controller): stable,
and prints the bandwidth and the modulus margin of each loop.

Run with Debian's python (numpy, scipy): /usr/bin/python3 clients/sim/make_suspended_beam.py deploy/examples
"""
import json
import os
import sys

import numpy as np
from scipy import signal

FS_HZ = 128.0
TS = 1.0 / FS_HZ
M_KG = 2.0
J_KGM2 = 0.2
FLEX_HZ = 24.0
FLEX_ZETA = 0.01
FLEX_B = [0.6, -0.1]
FLEX_C = [0.3, 2.5]
CROSSOVER_HZ = 5.0
NOTCH = dict(notch_hz=FLEX_HZ, notch_zeta_num=0.02, notch_zeta_den=0.4)


def pd_gains(mass, fc):
    wc = 2 * np.pi * fc
    wd, wlp = wc / 3.0, wc * 3.0
    k = mass * wc**2 / abs((1 + 1j * wc / wd) / (1 + 1j * wc / wlp))
    return dict(kp=k, kd=k * (1.0 / wd - 1.0 / wlp), derivative_lowpass_hz=wlp / (2 * np.pi))


def controller_tf(g):
    wlp = 2 * np.pi * g["derivative_lowpass_hz"]
    num = np.polyadd(np.polymul([g["kp"] / wlp + g["kd"], g["kp"]], [1]), [0])
    den = [1 / wlp, 1]
    wn = 2 * np.pi * g["notch_hz"]
    num = np.polymul(num, [1, 2 * g["notch_zeta_num"] * wn, wn**2])
    den = np.polymul(den, [1, 2 * g["notch_zeta_den"] * wn, wn**2])
    return num, den


def main(out_dir):
    feedback = []
    for mass in (M_KG, J_KGM2):
        g = pd_gains(mass, CROSSOVER_HZ)
        g.update(NOTCH)
        feedback.append(g)
    modes = [dict(omega_hz=0.0, zeta=0.0, b=[1.0 / M_KG, 0.0], c=[1.0, 0.0]),
             dict(omega_hz=0.0, zeta=0.0, b=[0.0, 1.0 / J_KGM2], c=[0.0, 1.0]),
             dict(omega_hz=FLEX_HZ, zeta=FLEX_ZETA, b=FLEX_B, c=FLEX_C)]
    # Frequency responses on the discrete grid: G by ZOH, K by Tustin.
    f = np.logspace(-1, np.log10(63.9), 4000)
    z = np.exp(2j * np.pi * f * TS)
    a = np.zeros((6, 6)); b = np.zeros((6, 2)); c = np.zeros((2, 6))
    for i, m in enumerate(modes):
        w = 2 * np.pi * m["omega_hz"]
        a[2 * i, 2 * i + 1] = 1; a[2 * i + 1, 2 * i] = -w * w; a[2 * i + 1, 2 * i + 1] = -2 * m["zeta"] * w
        b[2 * i + 1] = m["b"]; c[:, 2 * i] = m["c"]
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, np.zeros((2, 2))), TS, "zoh")
    kd = [signal.cont2discrete(controller_tf(g), TS, "bilinear") for g in feedback]
    n = len(f)
    s_max = []
    for loop in range(2):
        gz = np.array([(cd @ np.linalg.solve(zz * np.eye(6) - ad, bd))[loop, loop] for zz in z])
        num, den = kd[loop][0].ravel(), kd[loop][1]
        kz = np.polyval(num, z) / np.polyval(den, z)
        l = gz * kz
        sens = 1 / (1 + l)
        bw = f[np.argmax(np.abs(l) < 1)]
        s_max.append(np.max(np.abs(sens)))
        print(f"loop {loop}: crossover {bw:.2f} Hz, max|S| {20*np.log10(s_max[-1]):.2f} dB "
              f"(modulus margin {1/s_max[-1]:.3f}, >= 0.5 is 6 dB)")
    # Closed-loop stability of the full 2x2 discrete system.
    ak = []; bk = []; ck = []; dk = []
    for loop in range(2):
        ss = signal.tf2ss(kd[loop][0].ravel(), kd[loop][1])
        ak.append(ss[0]); bk.append(ss[1]); ck.append(ss[2]); dk.append(ss[3])
    from scipy.linalg import block_diag
    AK = block_diag(*ak); BK = block_diag(*bk); CK = block_diag(*ck); DK = block_diag(*dk)
    # u = K (r - y), y = cd x: x+ = ad x + bd (CK xk - DK cd x), xk+ = AK xk - BK cd x
    acl = np.block([[ad - bd @ DK @ cd, bd @ CK], [-BK @ cd, AK]])
    rho = max(abs(np.linalg.eigvals(acl)))
    print(f"closed-loop spectral radius {rho:.5f} ({'stable' if rho < 1 else 'UNSTABLE'})")
    plant = {
        "description": "Suspended beam of M 5.5.1 after static decoupling: (F_y, T_z) -> (y, R_z), "
                       "rigid translation and rotation plus a flexible mode that couples them; "
                       "PD + notch feedback per loop (make_suspended_beam.py)",
        "sample_time_s": TS,
        "outputs": ["y", "Rz"], "inputs": ["Fy", "Tz"],
        "output_units": ["m", "rad"], "input_units": ["N", "N m"],
        "modes": modes,
        "feedback": [{k: float(v) for k, v in g.items()} for g in feedback],
        "reference": {"trial_length_s": 2.5,
                      "moves": [{"output": 0, "start_s": 0.25, "duration_s": 1.0, "distance": 0.01}]},
        "update_model": {"masses": [M_KG, J_KGM2]},
        "feedforward": {"basis": ["position", "velocity", "acceleration", "snap"]},
    }
    with open(os.path.join(out_dir, "suspended_beam.json"), "w") as fh:
        json.dump(plant, fh, indent=2)
        fh.write("\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
