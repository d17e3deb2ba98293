#!/usr/bin/python3
# M 4.4, Table 4.1, computed independently of the C++ code (numpy/scipy only): the open-loop
# simulations of G2 (4.36) and G4 (4.39) at T_s = 5 ms with
#   - LPFF [1, xi_mr, xi_mr^2] theta = [k, b, m] (4.37-4.38) and [xi_mr^2, xi_mr^4]
#     theta = [m1 + m2, m1 m2 / k] (4.40-4.41), "model parameters";
#   - the same bases with theta = argmin |e[k]|_2 ("tuning min |e[k]|_2"; e is affine in theta,
#     so this is one least-squares problem, the ILC's fixed point with W_ff = W_dff = 0);
#   - MRFF: exact state tracking of the ZOH plant every n samples (n = 2 for G2, 4 for G4).
# The reference r(t) is the degree-7 move (zero velocity, acceleration, jerk at both ends) of
# 4 pi rad in 0.15 s starting at 0.02 s in a 0.3 s trial. Fig. 4.5 gives no numbers; this move
# reproduces the thesis's G2 row and both MRFF values within 6 % (printed below). e(t) is
# evaluated on the grid T_s / 8 as clients/sim does. Run: /usr/bin/python3 table41_reference.py
from math import factorial

import numpy as np
import scipy.linalg as sla

TS, FINE, TRIAL, START, DURATION, DISTANCE = 5e-3, 8, 0.3, 0.02, 0.15, 4 * np.pi
N = int(round(TRIAL / TS))


def reference(t, order):
    # r^(order)(t) of p(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7, tau = (t - START) / DURATION.
    tau = (t - START) / DURATION
    if tau <= 0:
        return 0.0
    if tau >= 1:
        return DISTANCE if order == 0 else 0.0
    coefficients = {4: 35, 5: -84, 6: 70, 7: -20}
    value = sum(c * factorial(p) / factorial(p - order) * tau ** (p - order)
                for p, c in coefficients.items() if p >= order)
    return DISTANCE * value / DURATION ** order


def zoh(a, b, h):
    n = a.shape[0]
    e = sla.expm(np.block([[a, b], [np.zeros((b.shape[1], n + b.shape[1]))]]) * h)
    return e[:n, :n], e[:n, n:]


def lifted_inverse(a, b, n, states):
    # u[n i .. n i + n - 1] = B_lifted^-1 (x[i + 1] - A_d^n x[i]) (4.31 / MRFF), x[i] = states(i n T_s).
    ad, bd = zoh(a, b, TS)
    an = np.linalg.matrix_power(ad, n)
    bl = np.hstack([np.linalg.matrix_power(ad, n - 1 - j) @ bd for j in range(n)])
    u = np.zeros(N)
    for i in range((N + n - 1) // n):
        block = np.linalg.solve(bl, states((i + 1) * n * TS) - an @ states(i * n * TS))
        u[i * n:min(N, (i + 1) * n)] = block[:min(n, N - i * n)]
    return u


def xi_mr(n):
    # Multirate ZOH differentiator (4.31): the n-integrator chain (4.17) inverted every n samples.
    if n == 0:
        return np.array([reference(k * TS, 0) for k in range(N)])
    a = np.diag(np.ones(n - 1), 1)
    b = np.zeros((n, 1))
    b[-1] = 1
    return lifted_inverse(a, b, n, lambda t: np.array([reference(t, m) for m in range(n)]))


def simulate(plant, u):
    # e(t) = r(t) - y(t) on the grid T_s / FINE and e[k] at the samples, u held over each T_s.
    a, b, c = plant
    af, bf = zoh(a, b.reshape(-1, 1), TS / FINE)
    x = np.zeros(a.shape[0])
    e_t = []
    for k in range(N):
        for step in range(FINE):
            e_t.append(reference(k * TS + step * TS / FINE, 0) - c @ x)
            x = af @ x + bf[:, 0] * u[k]
    e_t = np.array(e_t)
    return e_t, e_t[::FINE]


def rms(v):
    return float(np.sqrt(np.mean(v ** 2)))


def lpff(plant, orders, theta_model):
    psi = np.column_stack([xi_mr(n) for n in orders])
    e0_t, e0_k = simulate(plant, np.zeros(N))
    # e(theta) = e0 - J theta, J's columns by simulating each basis function.
    j_t = np.column_stack([e0_t - simulate(plant, psi[:, p])[0] for p in range(len(orders))])
    j_k = j_t[::FINE]
    theta_tuned = np.linalg.lstsq(j_k, e0_k, rcond=None)[0]
    return rms(e0_t - j_t @ theta_model), rms(e0_t - j_t @ theta_tuned), theta_tuned, e0_t, j_t


def companion(coefficients):
    # 1 / (c_n s^n + ... + c_0) in controllable canonical form, state [y, y', ..., y^(n-1)].
    n = len(coefficients) - 1
    a = np.diag(np.ones(n - 1), 1)
    a[-1, :] = -np.array(coefficients[:n]) / coefficients[n]
    b = np.zeros(n)
    b[-1] = 1 / coefficients[n]
    c = np.zeros(n)
    c[0] = 1
    return a, b, c


def mrff(coefficients):
    a, b, c = companion(coefficients)
    n = len(coefficients) - 1
    u = lifted_inverse(a, b.reshape(-1, 1), n, lambda t: np.array([reference(t, m) for m in range(n)]))
    return rms(simulate((a, b, c), u)[0])


m, b, k = 4e-4, 8e-2, 4.0  # (4.36)
m1 = m2 = 2e-4
spring = 20.0  # (4.39)
mass, snap = m1 + m2, m1 * m2 / spring
g2 = companion([k, b, m])
g4 = companion([0.0, 0.0, mass, 0.0, snap])

g2_model, g2_tuned, g2_theta, _, _ = lpff(g2, [0, 1, 2], np.array([k, b, m]))
g4_model, g4_tuned, g4_theta, e0, jac = lpff(g4, [2, 4], np.array([mass, snap]))
print("G2: LPFF model %.4g, tuned %.4g, MRFF %.4g rad (thesis 1.78e-1, 2.20e-3, 1.81e-3); tuned theta %s"
      % (g2_model, g2_tuned, mrff([k, b, m]), g2_theta))
print("G4: LPFF model %.4g, tuned %.4g, MRFF %.4g rad (thesis 4.14e-3, 8.35e-4, 4.65e-4); tuned theta %s"
      % (g4_model, g4_tuned, mrff([0.0, 0.0, mass, 0.0, snap]), g4_theta))
# Which snap parameter theta_s = f m1 m2 / k (theta_a = m1 + m2) gives the thesis's 4.14e-3?
def excess(factor):
    return rms(e0 - jac @ np.array([mass, factor * snap])) - 4.14e-3


for f in (0.5, 1.5):  # one root on each side of the optimum, by Newton with a central difference
    for _ in range(50):
        f -= excess(f) / ((excess(f + 1e-6) - excess(f - 1e-6)) / 2e-6)
    print("G4: RMS 4.14e-3 needs theta_s = %.3f m1 m2 / k" % f)
