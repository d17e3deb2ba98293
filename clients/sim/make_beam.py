#!/usr/bin/python3
"""Writes the mode_shape fixtures (tests/data/mode_shape, deploy/examples): a flexible beam as in
Hoogendijk et al. 2014 §5, with the true mode shapes taken from the beam's physics.

Beam: uniform, free-free Euler-Bernoulli, length 1 (positions x in [0, 1]), mass M_BEAM. Its
flexible mode shapes are the classical free-free ones,
    phi_n(x) = cosh(b x) + cos(b x) - s_n (sinh(b x) + sin(b x)),  s_n = (cosh b - cos b)/(sinh b - sin b),
b = beta_n L = 4.7300, 7.8532, 10.9956, ... (normalised so that int_0^1 phi_n^2 dx = 1), and its two
rigid-body modes are the translation y and the rotation about the centre x = 0.5. Actuators and
sensors are collocated force/position pairs, so the input and output mode shapes are the same:
    b_i = c_i = phi_i(x_actuators) / sqrt(m_i)
and the plant (H eq. 9, continuous time, SI units, frequencies in Hz on the grid) is
    H(s) = e^{-s T_d} [ sum_rigid c b^T / s^2 + sum_i c_i b_i^T / (s^2 + 2 zeta_i w_i s + w_i^2) ].
The flexible modal mass m_i is M_FLEX (the mounted carriers move with the beam in its flexible modes
too, which lowers the modal participation at the actuators); the modal frequencies are the ones
measured on the paper's setup (99, 179, 286.5 Hz) for the 2x2 case, the free-free ratios
(beta_n / beta_1)^2 from 99 Hz for the 6x6 case.

2x2 (paper §5): three actuators/sensors at x = 0.08, 0.4, 0.7, the outer two used; decoupling
T_y = [[1, 1], [3, -1]], T_u = T_y^-1 (H eq. 24); per decoupled loop a lead-lag (zero f_c/4, pole
4 f_c) times a second-order low-pass (400 Hz, zeta 0.7), gain for |H_d,ll C_l| = 1 at f_c = 50 Hz on
the rigid-body part. 6x6: six collocated pairs, no decoupling, the same controller shape at 30 Hz.

The true angles (H eq. 23 inverted, the first entry of b made >= 0) go into *_truth.json.

Run with Debian's python (numpy): /usr/bin/python3 clients/sim/make_beam.py
"""
import json
import os
import sys

import numpy as np

BETA_L = [4.730040745, 7.853204624, 10.99560784, 14.13716549, 17.27875966, 20.42035225]
M_BEAM = 2.0  # kg
M_FLEX = 4.0  # kg, modal mass of the flexible modes
DELAY_S = 30e-6


def phi(n, x):
    b = BETA_L[n]
    s = (np.cosh(b) - np.cos(b)) / (np.sinh(b) - np.sin(b))
    return np.cosh(b * x) + np.cos(b * x) - s * (np.sinh(b * x) + np.sin(b * x))


def angles_from_shape(b):
    """H eq. 23 inverted: b = [prod cos; sin t_{n-1} prod_{m<=n-2} cos; ...; sin t_1]."""
    b = b / np.linalg.norm(b)
    if b[0] < 0:
        b = -b
    n = len(b)
    theta = []
    for j in range(1, n):  # theta_j from entry n-j (0-based n-j)
        rest = np.linalg.norm(b[: n - j])
        theta.append(np.degrees(np.arctan2(b[n - j], rest)))
    return b, theta


def plant(freq_hz, positions, modes):
    s = 2j * np.pi * freq_hz
    n = len(positions)
    h = np.zeros((len(freq_hz), n, n), dtype=complex)
    translation = np.ones(n) / np.sqrt(M_BEAM)
    rotation = (positions - 0.5) / np.sqrt(M_BEAM / 12.0)
    rigid = np.outer(translation, translation) + np.outer(rotation, rotation)
    h += rigid[None] / (s**2)[:, None, None]
    shapes = []
    for i, (f, zeta) in enumerate(modes):
        w = 2 * np.pi * f
        b = phi(i, positions) / np.sqrt(M_FLEX)
        shapes.append(b)
        h += np.outer(b, b)[None] / (s**2 + 2 * zeta * w * s + w**2)[:, None, None]
    return h * np.exp(-s * DELAY_S)[:, None, None], rigid, shapes


def controller(freq_hz, rigid_decoupled, crossover_hz, lowpass_hz, common_gain=False):
    """Per loop lead-lag x low-pass, |gain| for crossover at f_c on the rigid-body part: per loop
    on its diagonal term, or (common_gain) one gain for all loops on the largest eigenvalue of the
    rigid-body loop (six loops on a beam with two rigid-body modes)."""
    s = 2j * np.pi * freq_hz
    wc = 2 * np.pi * crossover_hz
    wl = 2 * np.pi * lowpass_hz
    shape = lambda s: (1 + s / (wc / 4)) / (1 + s / (wc * 4)) * wl**2 / (s**2 + 1.4 * wl * s + wl**2)
    n = rigid_decoupled.shape[0]
    c = np.zeros((len(freq_hz), n, n), dtype=complex)
    largest = max(abs(np.linalg.eigvals(rigid_decoupled)))
    for l in range(n):
        p_ll = (largest if common_gain else rigid_decoupled[l, l]) / wc**2
        c[:, l, l] = shape(s) / abs(shape(1j * wc) * p_ll)
    return c


def frf_json(freq_hz, values, name):
    _, n_out, n_in = values.shape
    r = lambda a: [float("%.12g" % v) for v in a.reshape(-1)]
    return {"name": name, "freq_hz": r(freq_hz), "outputs": n_out, "inputs": n_in,
            "re": r(values.real), "im": r(values.imag), "sample_time_s": 0.0}


def matrix_json(m):
    return {"rows": m.shape[0], "cols": m.shape[1], "data": [float(v) for v in m.reshape(-1)]}


def write(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)


def truth_json(modes, shapes):
    out = []
    for (f, zeta), b in zip(modes, shapes):
        unit, theta = angles_from_shape(np.asarray(b))
        out.append({"frequency_hz": f, "zeta": zeta, "mode_shape": unit.tolist(), "angles_deg": theta})
    return {"modes": out}


def beam_2x2(data_dir, example_dir):
    freq_hz = np.logspace(0, 3, 2000)
    positions = np.array([0.08, 0.4, 0.7])[[0, 2]]  # outer two of three (A1, A3)
    modes = [(99.0, 0.01), (179.0, 0.01), (286.5, 0.01)]
    h, rigid, shapes = plant(freq_hz, positions, modes)
    t_y = np.array([[1.0, 1.0], [3.0, -1.0]])
    t_u = np.linalg.inv(t_y)
    c = controller(freq_hz, t_y @ rigid @ t_u, 50.0, 400.0)
    request = {
        "plant": frf_json(freq_hz, h, "flexible beam, actuators A1 A3, sensors S1 S3"),
        "t_u": matrix_json(t_u), "t_y": matrix_json(t_y),
        "controller": frf_json(freq_hz, c, "lead-lag + low-pass, 50 Hz, per decoupled loop"),
        "side": "INPUT", "ga": {"population": 100, "generations": 20, "seed": 1},
        "circle_radius": 0.5, "sample_time_s": 1e-4,
    }
    write(os.path.join(data_dir, "beam_2x2_request.json"), request)
    write(os.path.join(example_dir, "mode_shape_request.json"), request)
    write(os.path.join(data_dir, "beam_2x2_truth.json"), truth_json(modes, shapes))


def beam_6x6(data_dir):
    freq_hz = np.logspace(0, np.log10(1500.0), 700)
    positions = np.array([0.03, 0.21, 0.38, 0.57, 0.76, 0.96])
    ratios = [(b / BETA_L[0]) ** 2 for b in BETA_L[:4]]
    modes = [(99.0 * r, 0.01) for r in ratios]
    h, rigid, shapes = plant(freq_hz, positions, modes)
    c = controller(freq_hz, rigid, 30.0, 300.0, common_gain=True)
    request = {
        "plant": frf_json(freq_hz, h, "flexible beam, six collocated pairs"),
        "controller": frf_json(freq_hz, c, "lead-lag + low-pass, 30 Hz, per loop"),
        "mode_frequencies_hz": [f for f, _ in modes],
        "side": "INPUT", "ga": {"population": 100, "generations": 20, "seed": 7},
        "circle_radius": 0.5,
    }
    write(os.path.join(data_dir, "beam_6x6_request.json"), request)
    write(os.path.join(data_dir, "beam_6x6_truth.json"), truth_json(modes, shapes))


if __name__ == "__main__":
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    data_dir = os.path.join(root, "tests/data/mode_shape")
    example_dir = os.path.join(root, "deploy/examples")
    os.makedirs(data_dir, exist_ok=True)
    beam_2x2(data_dir, example_dir)
    beam_6x6(data_dir)
