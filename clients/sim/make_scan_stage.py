#!/usr/bin/python3
"""Writes peak_filter requests (DESIGN.md §3.1, M ch. 7) for a simulated 6-DOF FPD scan stage.

Plant (continuous time, SI units: N -> m for x, y, z and N m -> rad for theta_z, theta_x, theta_y),
axes in the order (x, y, theta_z, z, theta_x, theta_y) of M §7.2.1:

    P(s) = e^{-s T_d} [ T_y diag(1 / (m_i s^2)) T_u + sum_j c_j b_j^T / (s^2 + 2 zeta_j w_j s + w_j^2) ]

  - rigid body: masses / inertias of a large FPD fine stage (m = 280 kg, J_z = 55 kg m^2, ...);
  - T_u: the thrust distribution's residual coupling (x's force line 13 cm off the centre of mass
    puts a torque on theta_z, a tilted actuator a little force on y, ...) and T_y the sensors' Abbe
    offsets, both as the geometry gives them (no tuning factor). The interaction index (Perron root
    of |P_lm / P_mm|, M 7.16) is then about 0.40 from low frequency through the 25-30 Hz
    crossovers, rising to 0.47 at 50 Hz (the flexible modes). The x design is limited by the
    generalized Gershgorin condition (7.21) at about 22 Hz, below its crossover: without the band
    the circle (7.20) would allow a 13-14 % larger alpha, with it the circle keeps ~17 % of margin
    (tests/peak_filter checks both: the band lowers alpha, and without it the circle is active);
  - flexible modes above 100 Hz with their own input/output shapes; T_d = 300 us (sampling and
    computation of a 5 kHz controller).

Controller per axis (diagonal, continuous): PID in series form, a disturbance-observer-like
low-frequency boost (s + w_b) / (s + w_b / 6), a lead around the crossover f_c, a notch on the axis'
first flexible mode and a second-order low-pass at 8 f_c; |C_l P_ll| = 1 at f_c.

Scan error: an output disturbance spectrum d (one-sided amplitude spectral density [unit/sqrt(Hz)])
with a broadband floor, the 5-10 Hz gravity-canceller vibration bump and a cogging line per axis
(x: 6.54 Hz as in M §7.4), e = S d through the full MIMO sensitivity S = (I + P C)^-1; the request
carries e (error_spectrum). Grid: 1000 log-spaced points 1-500 Hz (M §7.4.2).

The balanced variant: the same stage with the thrust lever arms E_u scaled by
COUPLING_SCALE_BALANCED, the coupling at which the circle (7.20) and the Gershgorin condition (7.21)
bound the x design equally. Both bound rho - eta near the crossover, so both can be active only
where their bounds meet: with a little more coupling the Gershgorin band alone limits alpha (as on
the geometric stage, scale 1, where the circle keeps ~17 %), with a little less the circle alone. It is a test
that the design is not needlessly conservative when both constraints matter, not a property of
the geometric stage. The scale was found by bisection on it with the plugin itself, offline
(tests/peak_filter/find_balanced_coupling.py: per scale, this script writes the x request with
--coupling-scale, `servotune design peak_filter --local` designs it, and the circle and Gershgorin
activities min (right - left) / right of (7.20), (7.21) are recomputed from the returned rho, eta;
the bisection on the sign of their difference from [0.6, 1.0] ends in [0.80430, 0.80439]: 0.8043,
where the design reaches alpha 7.844e6, the circle-only value, with both activities at 0.82 %;
at 0.80 the Gershgorin activity is 1.3 %, at 0.8125 the circle's 1.6 %).

Writes into OUT_DIR (default deploy/examples):
  peak_filter_request.json             x-axis design (the thesis' case), discrete at 5 kHz
  peak_filter_request_all_axes.json    all six axes at once (axes left empty: every clear peak)
  peak_filter_request_infeasible.json  gain margin 12 dB / phase margin 60 deg, which the loops
                                       without a filter already violate
  peak_filter_request_balanced.json    the x-axis design on the balanced stage (E_u scaled by
                                       COUPLING_SCALE_BALANCED)
Run with Debian's python (numpy): /usr/bin/python3 clients/sim/make_scan_stage.py OUT_DIR [which]
with which = all (default) or x (the x-axis request only); with --coupling-scale S instead of
which, only peak_filter_request_coupling.json: the x-axis request with E_u scaled by S.
"""
import json
import os
import sys

import numpy as np

F_HZ = np.logspace(np.log10(1.0), np.log10(500.0), 1000)
S = 2j * np.pi * F_HZ
AXES = ["x", "y", "theta_z", "z", "theta_x", "theta_y"]
INPUTS = ["f_x", "f_y", "tau_z", "f_z", "tau_x", "tau_y"]
N = 6

MASS = np.array([280.0, 280.0, 55.0, 280.0, 40.0, 48.0])  # kg, kg m^2
DELAY_S = 300e-6
SAMPLE_TIME_S = 2e-4
CROSSOVER_HZ = np.array([25.0, 28.0, 30.0, 30.0, 30.0, 30.0])

# Residual thrust-distribution coupling T_u = I + E_u: E_u[l, m] is the generalised force on axis l
# per unit command of axis m (lever arms in m for force -> torque, 1/m for torque -> force).
E_U = np.zeros((N, N))
E_U[2, 0] = 0.134  # x force line off the CoM -> theta_z torque [m]
E_U[5, 0] = 0.108  # x force line above the CoM -> theta_y torque
E_U[1, 0] = 0.09   # x actuator tilt -> y force
E_U[0, 1] = 0.09
E_U[2, 1] = 0.179   # y force line -> theta_z
E_U[4, 1] = 0.09   # y force above the CoM -> theta_x
E_U[0, 2] = 0.179   # theta_z torque pair imbalance -> x force [1/m]
E_U[1, 2] = 0.269
E_U[4, 3] = 0.09   # z force off-centre -> theta_x
E_U[5, 3] = 0.072  # -> theta_y
E_U[3, 4] = 0.358   # theta_x torque pair imbalance -> z force
E_U[3, 5] = 0.358
E_U[0, 5] = 0.448   # theta_y torque -> x force (the tilt actuators push the stage)
# The balanced stage's factor on E_u (see the top of the file: found by bisection, the coupling at
# which the circle and the Gershgorin bounds of the x design meet).
COUPLING_SCALE_BALANCED = 0.8043
# Sensor Abbe offsets T_y = I + E_y: x measured at 2 cm above the CoM sees theta_y, etc.
E_Y = np.zeros((N, N))
E_Y[0, 5] = 0.02
E_Y[1, 4] = -0.02
E_Y[3, 4] = 0.01
E_Y[3, 5] = -0.01

# Flexible modes (frequency [Hz], damping, modal mass-normalised input shape b, output shape c).
FLEXIBLE_MODES = [
    (128.0, 0.02, [0.3, 0.1, 0.3, 1.0, 1.0, 0.6], [0.3, 0.1, 0.2, 1.0, 0.9, 0.7]),  # plate bending
    (176.0, 0.015, [1.0, 0.6, 1.0, 0.1, 0.2, 0.25], [1.0, 0.5, 0.9, 0.1, 0.2, 0.25]),  # torsion
    (245.0, 0.01, [0.2, 0.4, 0.3, 0.2, 0.3, 0.1], [0.3, 0.4, 0.2, 0.1, 0.3, 0.1]),
    (390.0, 0.01, [0.4, 0.3, 0.2, 0.5, 0.3, 0.5], [0.3, 0.3, 0.3, 0.5, 0.3, 0.5]),
]
MODAL_SCALE = 0.9  # modal masses as a fraction of the rigid ones
NOTCH_HZ = np.array([176.0, 176.0, 176.0, 128.0, 128.0, 128.0])


def plant(coupling_scale=1.0):
    t_u = np.eye(N) + coupling_scale * E_U
    t_y = np.eye(N) + E_Y
    p = np.einsum("ij,kj,jl->kil", t_y, 1.0 / (MASS[None, :] * (S**2)[:, None]), t_u)
    for f, zeta, b, c in FLEXIBLE_MODES:
        w = 2 * np.pi * f
        shape = np.outer(np.array(c) / np.sqrt(MODAL_SCALE * MASS),
                         np.array(b) / np.sqrt(MODAL_SCALE * MASS))
        p += shape[None, :, :] / (S**2 + 2 * zeta * w * S + w**2)[:, None, None]
    return p * np.exp(-S * DELAY_S)[:, None, None]


def controller_shape(s, l):
    wc = 2 * np.pi * CROSSOVER_HZ[l]
    w_i = wc / 8.0           # PID integrator
    w_b = 2 * np.pi * 2.0    # DOB-like low-frequency boost, x6 below 2 Hz / 6
    lead_z, lead_p = wc / 3.5, wc * 3.5
    w_n, zn, zd = 2 * np.pi * NOTCH_HZ[l], 0.05, 0.25
    w_lp, zeta_lp = 8 * wc, 0.5
    return ((1 + w_i / s) * (s + w_b) / (s + w_b / 6.0) * (1 + s / lead_z) / (1 + s / lead_p)
            * (s**2 + 2 * zn * w_n * s + w_n**2) / (s**2 + 2 * zd * w_n * s + w_n**2)
            * w_lp**2 / (s**2 + 2 * zeta_lp * w_lp * s + w_lp**2))


def controller(p):
    c = np.zeros((len(F_HZ), N, N), dtype=complex)
    for l in range(N):
        # |C_l P_ll| = 1 at the crossover, from the plant's own diagonal term.
        k = np.argmin(np.abs(F_HZ - CROSSOVER_HZ[l]))
        gain = 1.0 / abs(controller_shape(S[k], l) * p[k, l, l])
        c[:, l, l] = gain * controller_shape(S, l)
    return c


def disturbance():
    """Output disturbance amplitude spectral density d [m/sqrt(Hz) or rad/sqrt(Hz)] per axis."""
    rng = np.random.default_rng(7)
    peak_hz = np.array([6.54, 8.3, 11.0, 15.5, 5.2, 9.6])
    peak_amp = np.array([2.0e-5, 6.0e-6, 3.0e-6, 4.0e-6, 6.0e-6, 2.5e-6])
    floor = np.array([3.0e-7, 1.5e-7, 6.0e-8, 1.2e-7, 5.0e-8, 5.0e-8])
    d = np.zeros((len(F_HZ), N), dtype=complex)
    for l in range(N):
        w0 = 2 * np.pi * peak_hz[l]
        # The cogging / coarse-stage line: a band-pass of damping 0.02 at the line, rolled off above.
        line = 2 * 0.02 * w0 * S / (S**2 + 2 * 0.02 * w0 * S + w0**2) / (1 + S / (1.3 * w0))**2
        # The 5-10 Hz band of gravity-canceller vibration (M 7.4.2), falling as 1/f^2 above it.
        wb = 2 * np.pi * 7.0
        bump = (2 * 0.35 * wb * S / (S**2 + 2 * 0.35 * wb * S + wb**2))**2
        low = 1.0 / (1 + S / (2 * np.pi * 2.0))**2  # broadband floor
        phase = np.exp(1j * rng.uniform(-np.pi, np.pi, len(F_HZ)) * 0.3)
        d[:, l] = (peak_amp[l] * line + 0.02 * peak_amp[l] * bump + floor[l] * low) * phase
    return d


def frf_json(values, names_out, names_in, name):
    k, n_out, n_in = values.shape
    return {
        "name": name,
        "freq_hz": [float("%.12g" % f) for f in F_HZ],
        "outputs": n_out,
        "inputs": n_in,
        "re": [float("%.10g" % v) for v in values.real.reshape(-1)],
        "im": [float("%.10g" % v) for v in values.imag.reshape(-1)],
        "sample_time_s": 0.0,
        "output_names": names_out,
        "input_names": names_in,
    }


def requests_for(coupling_scale):
    """The request data of the stage with E_u scaled by coupling_scale (1: the geometric stage)."""
    p = plant(coupling_scale)
    c = controller(p)
    d = disturbance()
    # e = S d with S = (I + P C)^-1 (M 7.7, 7.10).
    e = np.linalg.solve(np.eye(N)[None, :, :] + p @ c, d[:, :, None])
    return {
        "plant": frf_json(p, AXES, INPUTS, "6-DOF FPD scan stage (simulated)"),
        "controller": frf_json(c, INPUTS, AXES, "PID + DOB boost + lead + notch + low-pass"),
        "error_spectrum": frf_json(e, AXES, ["scan"], "scan error amplitude spectral density"),
        "sample_time_s": SAMPLE_TIME_S,
    }


def main(out_dir, which, coupling_scale=None):
    os.makedirs(out_dir, exist_ok=True)
    if coupling_scale is not None:
        base = requests_for(coupling_scale)
        base["plant"]["name"] += ", E_u scaled by %g" % coupling_scale
        requests = {"peak_filter_request_coupling.json": dict(base, axes=[0])}
    else:
        base = requests_for(1.0)
        requests = {"peak_filter_request.json": dict(base, axes=[0])}
        if which == "all":
            requests["peak_filter_request_all_axes.json"] = dict(base)
            requests["peak_filter_request_infeasible.json"] = dict(
                base, axes=[0], gain_margin_db=12.0, phase_margin_deg=60.0)
            balanced = requests_for(COUPLING_SCALE_BALANCED)
            balanced["plant"]["name"] += (", balanced: E_u scaled by %g" %
                                          COUPLING_SCALE_BALANCED)
            requests["peak_filter_request_balanced.json"] = dict(balanced, axes=[0])
    for name, request in requests.items():
        with open(os.path.join(out_dir, name), "w") as f:
            json.dump(request, f, separators=(",", ":"))


if __name__ == "__main__":
    args = sys.argv[1:]
    scale = None
    if "--coupling-scale" in args:
        at = args.index("--coupling-scale")
        scale = float(args[at + 1])
        del args[at:at + 2]
    main(args[0] if len(args) > 0 else "deploy/examples",
         args[1] if len(args) > 1 else "all", scale)
