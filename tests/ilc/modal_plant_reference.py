#!/usr/bin/python3
"""Independent reference for SimulatedMachine::Run (clients/sim, issue 8), run by
tests/ilc/simulated_machine_test.cc through popen.

A 2x2 modal plant (M 5.21) with a rigid mode per axis and one flexible mode at 7.3 Hz that couples
both, under a diagonal discrete feedback (axis 0: PD with derivative low-pass times a notch at the
flexible mode, axis 1: PD), a reference move on output 0 and a given feedforward sequence u_ff[k].
The input u[k] = u_ff[k] + K(r - y)[k] is held by a ZOH over [k T_s, (k+1) T_s) and the
continuous-time plant is integrated by scipy's solve_ivp (DOP853, rtol 1e-12) from sample to
sample, y(t) read from its dense output on the grid T_s / 8. Nothing here comes from the C++ code:
the feedback is discretised here by Tustin (the notch pre-warped at its frequency, the PD not) as
polynomials in z, the move polynomial is written out again.

Output (parsed by the test), one item per line:
  plant {json}                   the plant in the IlcSimPlant schema (the test builds its machine from it)
  u_ff <i> <N values>            the feedforward of input i
  e <i> <N values>               the on-sample error e_i[k] = r_i(k T_s) - y_i(k T_s)
  rms_continuous <n_y values>    RMS of e(t) on the grid t = k T_s / 8, k = 0 .. 8N - 1
  rms_on_sample <n_y values>
"""
import json

import numpy as np
from numpy.polynomial import polynomial as P
from scipy.integrate import solve_ivp

FINE = 8
TS = 0.005
TRIAL = 0.6
PLANT = {
    "sample_time_s": TS,
    "outputs": ["y", "Rz"],
    "inputs": ["Fy", "Tz"],
    "modes": [
        {"omega_hz": 0.0, "zeta": 0.0, "b": [0.5, 0.0], "c": [1.0, 0.0]},
        {"omega_hz": 0.0, "zeta": 0.0, "b": [0.0, 5.0], "c": [0.0, 1.0]},
        {"omega_hz": 7.3, "zeta": 0.02, "b": [0.6, -0.1], "c": [0.3, 2.5]},
    ],
    "feedback": [
        {"kp": 400.0, "kd": 40.0, "derivative_lowpass_hz": 30.0, "notch_hz": 7.3,
         "notch_zeta_num": 0.05, "notch_zeta_den": 0.5},
        {"kp": 20.0, "kd": 2.0, "derivative_lowpass_hz": 30.0},
    ],
    "reference": {"trial_length_s": TRIAL,
                  "moves": [{"output": 0, "start_s": 0.05, "duration_s": 0.3, "distance": 0.01}]},
    "update_model": {"masses": [2.0, 0.2]},
}


def reference(move, t):
    """The degree-7 point-to-point move, 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7."""
    tau = (t - move["start_s"]) / move["duration_s"]
    if tau <= 0.0:
        return 0.0
    if tau >= 1.0:
        return move["distance"]
    return move["distance"] * tau**4 * (35.0 + tau * (-84.0 + tau * (70.0 - 20.0 * tau)))


def r_of(output, t):
    return sum(reference(m, t) for m in PLANT["reference"]["moves"] if m["output"] == output)


def tustin(num, den, ts, prewarp_hz=0.0):
    """Continuous num/den (ascending powers of s) -> discrete (ascending powers of z^-1), by
    s = c (z - 1)/(z + 1), c = 2/T_s or w/tan(w T_s/2) when pre-warped at w."""
    c = 2.0 / ts
    if prewarp_hz > 0.0:
        w = 2.0 * np.pi * prewarp_hz
        c = w / np.tan(w * ts / 2.0)
    order = max(len(num), len(den)) - 1

    def substitute(poly):
        out = np.zeros(order + 1)
        for i, a in enumerate(poly):
            # a s^i -> a c^i (z - 1)^i (z + 1)^(order - i), polynomials in z (ascending)
            term = a * c**i * P.polymul(P.polypow([-1.0, 1.0], i), P.polypow([1.0, 1.0], order - i))
            out[: len(term)] += term
        return out[::-1]  # descending in z = ascending in z^-1

    b, a = substitute(num), substitute(den)
    return b / a[0], a / a[0]


def controller(k):
    wl = 2.0 * np.pi * k["derivative_lowpass_hz"]
    # kp + kd s / (1 + s/w_lp) = (kp w_lp + (kp + kd w_lp) s) / (w_lp + s)
    b, a = tustin([k["kp"] * wl, k["kp"] + k["kd"] * wl], [wl, 1.0], TS)
    if k.get("notch_hz", 0.0) > 0.0:
        w = 2.0 * np.pi * k["notch_hz"]
        bn, an = tustin([w * w, 2.0 * k["notch_zeta_num"] * w, 1.0],
                        [w * w, 2.0 * k["notch_zeta_den"] * w, 1.0], TS, k["notch_hz"])
        b, a = np.convolve(b, bn), np.convolve(a, an)
    return b, a


def main():
    n = int(round(TRIAL / TS))
    modes = PLANT["modes"]
    ny, nu, nm = 2, 2, len(modes)
    a_c = np.zeros((2 * nm, 2 * nm))
    b_c = np.zeros((2 * nm, nu))
    c_c = np.zeros((ny, 2 * nm))
    for i, m in enumerate(modes):
        w = 2.0 * np.pi * m["omega_hz"]
        a_c[2 * i, 2 * i + 1] = 1.0
        a_c[2 * i + 1, 2 * i] = -w * w
        a_c[2 * i + 1, 2 * i + 1] = -2.0 * m["zeta"] * w
        b_c[2 * i + 1, :] = m["b"]
        c_c[:, 2 * i] = m["c"]
    t_k = np.arange(n) * TS
    u_ff = np.vstack([0.3 * np.sin(2.0 * np.pi * 5.0 * t_k) * (t_k < 0.45),
                      0.02 * np.cos(2.0 * np.pi * 9.0 * t_k) * (t_k < 0.4)])
    filters = [controller(k) for k in PLANT["feedback"]]
    e_hist = [np.zeros(len(b)) for b, _ in filters]  # e[k], e[k-1], ...
    v_hist = [np.zeros(len(a)) for _, a in filters]  # v[k], v[k-1], ... (controller outputs)

    x = np.zeros(2 * nm)
    e = np.zeros((ny, n))
    e_fine = np.zeros((ny, FINE * n))
    for k in range(n):
        y = c_c @ x
        u = u_ff[:, k].copy()
        for i, (b, a) in enumerate(filters):
            e[i, k] = r_of(i, t_k[k]) - y[i]
            e_hist[i] = np.roll(e_hist[i], 1)
            e_hist[i][0] = e[i, k]
            v_hist[i] = np.roll(v_hist[i], 1)
            v_hist[i][0] = b @ e_hist[i] - a[1:] @ v_hist[i][1:]
            u[i] += v_hist[i][0]
        t0 = t_k[k]
        t_fine = t0 + np.arange(FINE) * TS / FINE
        sol = solve_ivp(lambda t, s: a_c @ s + b_c @ u, (t0, t0 + TS), x, method="DOP853",
                        rtol=1e-12, atol=1e-18, dense_output=True)
        y_fine = c_c @ sol.sol(t_fine)
        for i in range(ny):
            e_fine[i, FINE * k: FINE * (k + 1)] = [r_of(i, t) for t in t_fine] - y_fine[i]
        x = sol.y[:, -1]

    print("plant " + json.dumps(PLANT))
    for i in range(nu):
        print(f"u_ff {i} " + " ".join(f"{v:.17g}" for v in u_ff[i]))
    for i in range(ny):
        print(f"e {i} " + " ".join(f"{v:.17g}" for v in e[i]))
    print("rms_continuous " + " ".join(f"{v:.17g}" for v in np.sqrt(np.mean(e_fine**2, axis=1))))
    print("rms_on_sample " + " ".join(f"{v:.17g}" for v in np.sqrt(np.mean(e**2, axis=1))))


if __name__ == "__main__":
    main()
