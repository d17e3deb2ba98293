#!/usr/bin/python3
"""Independent reference for the multirate_ff plugin: numpy/scipy only, nothing taken from the C++.

It follows the thesis's own routes where the plugin takes shorter ones: the desired state through
the controllable canonical form and the filter 1/B(s) (M 2.24-2.41; the plugin uses the normal
form), the multiplicative decomposition through the modal permutation T_mu and the Sylvester
transformation T_ms (M 2.86-2.93; the plugin reads the factors off in the coordinates [V, V_x]),
eigenvector bases instead of reordered Schur forms, and scipy's expm for every discretisation.

  table21                      M Table 2.1 on (2.100)-(2.101), delta = 10 ms, e(t) on delta / 20:
                               "case <c> <rms G_c> <rms G-hat> <max G_c> <max G-hat>" per case, and
                               "dstar <c> <|D*_mr|>" and "sylvester <c> <residual>" for cases 5-8
  track21 <u-file>             the given u (K values, one per line) on G_c from rest, exactly
                               between samples: "state_error <max_i |x(4 i delta) - x^|_inf / max
                               |x^|_inf>" with x^ of (2.29)-(2.41)
  bench                        M 3.5, the two-inertia bench (3.39)-(3.40), T_u = 0.4 ms: per set of
                               multiplicities "set <s1> <s2> <sigma_c1> <rms e_1> <rms e_2>"
  trackbench <u-file> <s1> <s2>  the given u (2 lines of K values) on the bench: "state_error ..."

The reference of Table 2.1 (the thesis gives none numerically, Fig. 2.8 shows a "4th order
polynomial trajectory"): the degree-7 rest-to-rest move of 0.5 mm in 37.5 ms from t = 37.5 ms, in
a 0.35 s window; the bench: both outputs 0 -> 0.1 mrad from 0.8 ms to 2 ms (M 3.5.2), 6 ms window.
Run: /usr/bin/python3 tests/multirate_ff/multirate_ff_reference.py table21
"""
import sys
from math import factorial

import numpy as np
import scipy.linalg as sla

FINE = 20


def move(distance, start, duration):
    """The degree-7 move as (start, end, coefficients of (t - start)^k)."""
    shape = [0, 0, 0, 0, 35, -84, 70, -20]
    return start, start + duration, [distance * c / duration ** k for k, c in enumerate(shape)]


def r_at(piece, t, order):
    start, end, c = piece
    if t < start:
        return 0.0
    if t >= end:
        return sum(ck * (end - start) ** k for k, ck in enumerate(c)) if order == 0 else 0.0
    tau = t - start
    return sum(ck * factorial(k) / factorial(k - order) * tau ** (k - order)
               for k, ck in enumerate(c) if k >= order)


def zoh(a, b, h):
    n, m = b.shape
    e = sla.expm(np.block([[a, b], [np.zeros((m, n + m))]]) * h)
    return e[:n, :n], e[:n, n:]


def simulate(a, b, c, u, delta):
    """y(t) on the grid delta / FINE and x(k delta), u (m x K) held, from rest."""
    af, bf = zoh(a, b, delta / FINE)
    x = np.zeros(a.shape[0])
    ys, xs = [], []
    for k in range(u.shape[1]):
        xs.append(x.copy())
        for _ in range(FINE):
            ys.append(c @ x)
            x = af @ x + bf @ u[:, k]
    xs.append(x.copy())
    return np.array(ys).T, np.array(xs).T


# --- M Table 2.1 ---------------------------------------------------------------------------------
DELTA, TRIAL = 0.01, 0.35
K = int(round(TRIAL / DELTA))
PIECE = move(5e-4, 0.0375, 0.0375)
DESIGN = [(0.0, 0.0, 2.44), (30.0, 0.024, 1.1)]                          # (2.101): G_1 + G_2
TRUE = DESIGN + [(89.0, 0.038, -2.44), (297.0, 0.07, -1.1)]                # (2.100): + G_3 + G_4


def modal(modes):
    n = 2 * len(modes)
    a, b, c = np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, n))
    for i, (f, zeta, gain) in enumerate(modes):
        w = 2 * np.pi * f
        a[2 * i, 2 * i + 1], a[2 * i + 1, 2 * i], a[2 * i + 1, 2 * i + 1] = 1, -w * w, -2 * zeta * w
        b[2 * i + 1, 0], c[0, 2 * i] = 1.0, gain
    return a, b, c


def transfer_function(modes):
    num, den = np.zeros(1), np.ones(1)
    for f, zeta, gain in modes:
        w = 2 * np.pi * f
        d = np.array([1.0, 2 * zeta * w, w * w])
        num, den = np.polyadd(np.polymul(num, d), gain * den), np.polymul(den, d)
    return np.trim_zeros(num, 'f'), den


def desired_state_ccf(times):
    """(2.24)-(2.41): x_ccf = beta * rbar_n with beta = L^-1[1/B(s)], x = T_ccf^-1 x_ccf.
    B(D) z = r is integrated exactly piece by piece (the polynomial input as a Taylor chain)."""
    a, b, _ = modal(DESIGN)
    num, den = transfer_function(DESIGN)
    n, m = len(den) - 1, len(num) - 1
    bc = num[::-1] / den[0]                     # b_0 .. b_m
    ac = den[::-1][:n] / den[0]                 # a_0 .. a_(n-1)
    f = np.zeros((m, m))
    f[:-1, 1:] = np.eye(m - 1)
    f[-1, :] = -bc[:m] / bc[m]
    g = np.zeros(m)
    g[-1] = 1 / bc[m]
    degree = len(PIECE[2]) - 1
    chain = np.diag(np.ones(degree), -1)        # p_k' = p_(k-1), p_k = tau^k / k!

    def advance(z, t0, t1):
        rho = np.array([r_at(PIECE, t0, k) for k in range(degree + 1)])
        mm = np.block([[f, np.outer(g, rho)], [np.zeros((degree + 1, m)), chain]])
        p0 = np.zeros(degree + 1)
        p0[0] = 1
        return (sla.expm(mm * (t1 - t0)) @ np.concatenate([z, p0]))[:m]

    knots = sorted(set([0.0, PIECE[0], PIECE[1]] + list(times)))
    z, states = np.zeros(m), {}
    for t0, t1 in zip([knots[0]] + knots[:-1], knots):
        z = advance(z, t0, t1) if t1 > t0 else z
        states[t1] = z.copy()
    controllability = np.hstack([np.linalg.matrix_power(a, i) @ b for i in range(n)])
    hankel = np.zeros((n, n))
    coefficients = list(ac[1:]) + [1.0]
    for i in range(n):
        for j in range(n - i):
            hankel[i, j] = coefficients[i + j]
    t_ccf_inverse = controllability @ hankel      # (2.39)
    out = []
    for t in times:
        d = list(states[t])                      # z, z'
        for j in range(n - m):                   # z^(m + j) = (r^(j) - sum_i b_i z^(i + j)) / b_m
            d.append((r_at(PIECE, t, j) - sum(bc[i] * d[i + j] for i in range(m))) / bc[m])
        out.append(t_ccf_inverse @ np.array(d[:n]))
    return np.array(out).T


def real_basis(vectors):
    if vectors.shape[1] == 0:
        return np.zeros((vectors.shape[0], 0))
    u, _, _ = np.linalg.svd(np.hstack([vectors.real, vectors.imag]))
    return u[:, :vectors.shape[1]]


def bounded(ai, bi, ci, di, w):
    """(2.13)-(2.17) with eigenvectors: stable part forward, unstable part backward."""
    lam, vec = np.linalg.eig(ai)
    stable = np.abs(lam) <= 1 + 1e-9
    t = np.hstack([real_basis(vec[:, stable]), real_basis(vec[:, ~stable])])
    ns = int(stable.sum())
    ab, bb = np.linalg.solve(t, ai @ t), np.linalg.solve(t, bi)
    a_s, a_u, b_s, b_u = ab[:ns, :ns], ab[ns:, ns:], bb[:ns], bb[ns:]
    k = w.shape[1]
    xs, xu = np.zeros((ns, k)), np.zeros((len(lam) - ns, k))
    if ns:
        xs[:, 0] = np.linalg.solve(np.eye(ns) - a_s, b_s @ w[:, 0])
        for i in range(k - 1):
            xs[:, i + 1] = a_s @ xs[:, i] + b_s @ w[:, i]
    if len(lam) - ns:
        xu[:, -1] = np.linalg.solve(np.eye(len(lam) - ns) - a_u, b_u @ w[:, -1])
        for i in range(k - 1, 0, -1):
            xu[:, i - 1] = np.linalg.solve(a_u, xu[:, i] - b_u @ w[:, i - 1])
    return ci @ (t @ np.vstack([xs, xu])) + di @ w


def lifted_inverse(ad, bd, n, frames):
    """(2.23): u_[i] = B_n^-1 (x[i+1] - A_d^n x[i]) over the frames, as one sequence."""
    an = np.linalg.matrix_power(ad, n)
    bn = np.hstack([np.linalg.matrix_power(ad, n - 1 - j) @ bd for j in range(n)])
    return np.concatenate([np.linalg.solve(bn, frames[:, i + 1] - an @ frames[:, i])
                           for i in range(frames.shape[1] - 1)])


def table21():
    a, b, c = modal(DESIGN)
    n = a.shape[0]
    ad, bd = zoh(a, b, DELTA)
    xk = desired_state_ccf([k * DELTA for k in range(K + 9)])
    u = {}
    # Case 1 (2.11)-(2.17).
    ct, dt = c @ ad, c @ bd
    di = np.linalg.inv(dt)
    r_next = np.array([[r_at(PIECE, (k + 1) * DELTA, 0) for k in range(K + 8)]])
    u[1] = bounded(ad - bd @ di @ ct, bd @ di, -di @ ct, di, r_next)[0, :K]
    u[2] = lifted_inverse(ad, bd, 4, xk[:, ::4])[:K]                      # (2.23)
    for case, sel in ((3, [0, 1]), (4, [2, 3])):                          # (2.81)
        u[case] = lifted_inverse(ad[np.ix_(sel, sel)], bd[sel], 2, xk[sel][:, ::2])[:K]
    # Cases 5-8 (2.82)-(2.97), through T_mu and the Sylvester equation (2.92).
    a_cross = ad - bd @ di @ ct
    zeros, zero_vectors = np.linalg.eig(a_cross)
    num, _ = transfer_function(DESIGN)
    intrinsic = np.zeros(len(zeros), bool)
    for image in np.exp(np.roots(num) * DELTA):
        d = np.abs(zeros - image)
        d[intrinsic] = np.inf
        intrinsic[np.argmin(d)] = True
    lines = []
    for case, poles, to_sr in ((5, [0, 1], True), (6, [0, 1], False), (7, [2, 3], True),
                               (8, [2, 3], False)):
        nu = len(poles)
        v_cross = real_basis(zero_vectors[:, intrinsic == to_sr])
        t_mu = np.eye(n)[poles + [i for i in range(n) if i not in poles]]   # (2.70)
        ap, bp, cp = t_mu @ ad @ t_mu.T, t_mu @ bd, ct @ t_mu.T
        vp = t_mu @ v_cross
        x_syl = vp[:nu] @ np.linalg.inv(vp[nu:])
        t_ms = np.linalg.inv(np.block([[np.eye(nu), x_syl], [np.zeros((n - nu, nu)), np.eye(n - nu)]]))
        ams, bms, cms = t_ms @ ap @ np.linalg.inv(t_ms), t_ms @ bp, cp @ np.linalg.inv(t_ms)
        a_mr, b_mr, c_mr = ams[:nu, :nu], bms[:nu] @ di, cms[:, :nu]
        a_sr, b_sr, c_sr = ams[nu:, nu:], bms[nu:], cms[:, nu:]
        residual = np.abs(a_mr @ x_syl - x_syl @ ap[nu:, nu:] - b_mr @ c_sr).max()   # (2.92)
        d_star = np.abs(np.eye(1) - c_mr @ np.linalg.solve(a_mr, b_mr)).max()       # (2.98)
        lines.append(f"sylvester {case} {residual!r}")
        lines.append(f"dstar {case} {d_star!r}")
        r_sr = lifted_inverse(a_mr, b_mr, nu, ((t_ms @ t_mu)[:nu] @ xk)[:, ::nu])     # (2.95)
        u[case] = bounded(a_sr - b_sr @ di @ c_sr, b_sr @ di, -di @ c_sr, di,          # (2.97)
                          r_sr[None, :K + 8])[0, :K]
    r_fine = np.array([r_at(PIECE, j * DELTA / FINE, 0) for j in range(K * FINE)])
    at, bt, ctrue = modal(TRUE)
    for case in range(1, 9):
        e_c = r_fine - simulate(a, b, c, u[case][None, :], DELTA)[0][0]
        e_t = r_fine - simulate(at, bt, ctrue, u[case][None, :], DELTA)[0][0]
        print(f"case {case} {np.sqrt(np.mean(e_c ** 2))!r} {np.sqrt(np.mean(e_t ** 2))!r} "
              f"{np.abs(e_c).max()!r} {np.abs(e_t).max()!r}")
    print("\n".join(lines))


def track21(path):
    u = np.loadtxt(path, ndmin=1)
    a, b, c = modal(DESIGN)
    _, xs = simulate(a, b, c, u[None, :], DELTA)
    frames = list(range(0, len(u) + 1, 4))
    target = desired_state_ccf([k * DELTA for k in frames])
    error = np.abs(xs[:, frames] - target).max() / np.abs(target).max()
    print(f"state_error {error!r}")


# --- M 3.5: the two-inertia motor bench (Table 3.2, 3.39-3.40) ----------------------------------
TU, BENCH_TRIAL = 0.4e-3, 6e-3
BENCH_K = int(round(BENCH_TRIAL / TU))
BENCH_PIECE = move(1e-4, 0.8e-3, 1.2e-3)


def bench_model():
    jl, jr, dl, dr, k = 8.40e-4, 8.20e-4, 4.00e-3, 4.00e-3, 95.5
    a = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-k / jl, k / jl, -dl / jl, 0],
                  [k / jr, -k / jr, 0, -dr / jr]])
    b = np.array([[0, 0], [0, 0], [1 / jl, 0], [0, 1 / jr]])
    c = np.hstack([np.eye(2), np.zeros((2, 2))])
    return a, b, c


def bench_state(t):
    """No zeros: x^ = [r_1, r_2, r_1', r_2'] (both outputs move alike)."""
    r, v = r_at(BENCH_PIECE, t, 0), r_at(BENCH_PIECE, t, 1)
    return np.array([r, r, v, v])


def bench_input(sigma):
    """(3.17)-(3.25): u on the T_u grid for multiplicities sigma, and sigma_c1(B)."""
    a, b, _ = bench_model()
    n_frame = max(sigma)
    columns, hold = [], []
    for l, s in enumerate(sigma):
        if s == 0:
            continue
        a_s, b_s = zoh(a, b[:, [l]], n_frame // s * TU)
        for j in range(s):
            columns.append(np.linalg.matrix_power(a_s, s - 1 - j) @ b_s[:, 0])
            hold.append((l, j * (n_frame // s), (j + 1) * (n_frame // s)))
    big_b = np.array(columns).T
    a_frame = sla.expm(a * n_frame * TU)
    frames = (BENCH_K + n_frame - 1) // n_frame
    u = np.zeros((2, frames * n_frame))
    for i in range(frames):
        values = np.linalg.solve(big_b, bench_state((i + 1) * n_frame * TU)
                                 - a_frame @ bench_state(i * n_frame * TU))
        for value, (l, p0, p1) in zip(values, hold):
            u[l, i * n_frame + p0:i * n_frame + p1] = value
    return u[:, :BENCH_K], np.linalg.svd(big_b, compute_uv=False)[-1]


def bench():
    a, b, c = bench_model()
    r_fine = np.array([r_at(BENCH_PIECE, j * TU / FINE, 0) for j in range(BENCH_K * FINE)])
    for s1 in range(5):
        u, sigma_c1 = bench_input((s1, 4 - s1))
        y, _ = simulate(a, b, c, u, TU)
        rms = np.sqrt(np.mean((r_fine[None, :] - y) ** 2, axis=1))
        print(f"set {s1} {4 - s1} {sigma_c1!r} {rms[0]!r} {rms[1]!r}")


def trackbench(path, s1, s2):
    u = np.loadtxt(path, ndmin=2)
    a, b, c = bench_model()
    _, xs = simulate(a, b, c, u, TU)
    n_frame = max(s1, s2)
    frames = list(range(0, u.shape[1] + 1, n_frame))
    target = np.array([bench_state(k * TU) for k in frames]).T
    print(f"state_error {np.abs(xs[:, frames] - target).max() / np.abs(target).max()!r}")


if __name__ == "__main__":
    command = sys.argv[1] if len(sys.argv) > 1 else "table21"
    if command == "table21":
        table21()
    elif command == "track21":
        track21(sys.argv[2])
    elif command == "bench":
        bench()
    elif command == "trackbench":
        trackbench(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    else:
        sys.exit(f"unknown command {command}")
