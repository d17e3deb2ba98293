#!/usr/bin/python3
"""Reference problems for the conic solver, solved with CVXOPT's conelp.

    /usr/bin/python3 make_problems.py [--out DIR]   writes DIR/problem_NN.txt (default: this folder)
    /usr/bin/python3 make_problems.py --solve FILE  solves FILE with conelp, prints one JSON line

A problem is  minimise c'x  s.t.  G x <= h (linear rows)  and  |a_j + A_j x| <= b_j + g_j'x (cones),
the model of plugins/sdk/include/servotune/sdk/conic/problem.h. In conelp's form the cone j is the
second-order cone of dimension 3 with slack (b_j + g_j'x, Re(a_j + A_j x), Im(a_j + A_j x)), i.e. rows
(-g_j', -Re A_j, -Im A_j) of G and entries (b_j, Re a_j, Im a_j) of h.

File format (text, one item per line, numbers in %.17g so they read back exactly):
    servotune-conic-problem 1
    n <n>
    c <n numbers>
    linear <ml>            then ml lines: <G row (n numbers)> <h>
    cones <mc>             then mc lines: <Re a> <Im a> <b> <Re A row> <Im A row> <g row>
    cvxopt <status> <objective> <iterations>      (optimal | primal_infeasible | dual_infeasible)
"""
import argparse
import json
import os
import sys
import time

import numpy as np
from cvxopt import matrix, solvers


def write_problem(path, c, G, h, a, A, b, g, reference=None):
    n = len(c)
    fmt = lambda values: " ".join("%.17g" % v for v in values)
    with open(path, "w") as f:
        f.write("servotune-conic-problem 1\n")
        f.write("n %d\n" % n)
        f.write("c %s\n" % fmt(c))
        f.write("linear %d\n" % G.shape[0])
        for i in range(G.shape[0]):
            f.write("%s %s\n" % (fmt(G[i]), fmt([h[i]])))
        f.write("cones %d\n" % len(a))
        for j in range(len(a)):
            f.write("%s %s %s %s\n" % (fmt([a[j].real, a[j].imag, b[j]]), fmt(A[j].real),
                                       fmt(A[j].imag), fmt(g[j])))
        if reference is not None:
            f.write("cvxopt %s %.17g %d\n" % reference)


def read_problem(path):
    with open(path) as f:
        lines = f.read().split("\n")
    assert lines[0].startswith("servotune-conic-problem"), path
    n = int(lines[1].split()[1])
    c = np.array([float(v) for v in lines[2].split()[1:]])
    ml = int(lines[3].split()[1])
    rows = [np.array([float(v) for v in lines[4 + i].split()]) for i in range(ml)]
    G = np.array([r[:n] for r in rows]).reshape(ml, n)
    h = np.array([r[n] for r in rows])
    k = 4 + ml
    mc = int(lines[k].split()[1])
    cones = [np.array([float(v) for v in lines[k + 1 + j].split()]) for j in range(mc)]
    a = np.array([r[0] + 1j * r[1] for r in cones])
    b = np.array([r[2] for r in cones])
    A = np.array([r[3:3 + n] + 1j * r[3 + n:3 + 2 * n] for r in cones]).reshape(mc, n)
    g = np.array([r[3 + 2 * n:3 + 3 * n] for r in cones]).reshape(mc, n)
    return c, G, h, a, A, b, g


def conelp_data(c, G, h, a, A, b, g):
    """c, G, h, dims of conelp (linear rows first, then one 3-row block per cone)."""
    mc, n = A.shape
    Gq = np.empty((3 * mc, n))
    hq = np.empty(3 * mc)
    Gq[0::3], Gq[1::3], Gq[2::3] = -g, -A.real, -A.imag
    hq[0::3], hq[1::3], hq[2::3] = b, a.real, a.imag
    G_all = np.vstack([G, Gq])
    h_all = np.concatenate([h, hq])
    dims = {"l": G.shape[0], "q": [3] * mc, "s": []}
    return matrix(c), matrix(G_all), matrix(h_all), dims


def solve_conelp(problem, tolerances=(1e-9, 1e-8, 1e-7)):
    """conelp at the tightest tolerance it reaches (it can break down with a domain error when
    pushed past what its arithmetic resolves; then the next looser tolerance is tried)."""
    c, G, h, dims = conelp_data(*problem)
    for tolerance in tolerances:
        solvers.options.update({"show_progress": False, "abstol": tolerance, "reltol": tolerance,
                                "feastol": tolerance, "maxiters": 200})
        start = time.perf_counter()
        try:
            result = solvers.conelp(c, G, h, dims)
        except (ValueError, ArithmeticError):
            result = {"status": "unknown", "iterations": 0}
            seconds = time.perf_counter() - start
            continue
        seconds = time.perf_counter() - start
        if result["status"] != "unknown":
            break
    status = result["status"].replace(" ", "_")
    if status == "optimal":
        objective = result["primal objective"]
    elif status == "primal_infeasible":
        objective = float("inf")
    elif status == "dual_infeasible":
        objective = float("-inf")
    else:
        objective = float("nan")
    return status, objective, result["iterations"], seconds


def random_problem(rng, n, mc, ml, with_g, kind):
    """Strictly feasible primal (at x0) and dual (z0 inside K) unless kind says otherwise."""
    x0 = rng.standard_normal(n)
    A = rng.standard_normal((mc, n)) + 1j * rng.standard_normal((mc, n))
    a = rng.standard_normal(mc) + 1j * rng.standard_normal(mc)
    g = 0.3 * rng.standard_normal((mc, n)) if with_g else np.zeros((mc, n))
    b = np.abs(a + A @ x0) - g @ x0 + rng.uniform(0.1, 2.0, mc)
    G = rng.standard_normal((ml, n))
    h = G @ x0 + rng.uniform(0.1, 2.0, ml)
    zl = rng.uniform(0.1, 1.0, ml)
    zu = rng.standard_normal((mc, 2))
    zt = np.hypot(zu[:, 0], zu[:, 1]) + rng.uniform(0.1, 1.0, mc)
    # c = -G_all' z0 with the cone rows (-g, -Re A, -Im A).
    c = -(G.T @ zl) + g.T @ zt + A.real.T @ zu[:, 0] + A.imag.T @ zu[:, 1]
    if kind == "infeasible":
        # Absorb G'y and h'y + 1 into cone 0 for a y inside K: then G'y = 0, h'y = -1.
        yl = rng.uniform(0.0, 1.0, ml)
        yu = rng.standard_normal((mc, 2))
        yt = np.hypot(yu[:, 0], yu[:, 1]) + rng.uniform(0.0, 1.0, mc)
        yt[0] += 1.0
        gty = G.T @ yl - g.T @ yt - A.real.T @ yu[:, 0] - A.imag.T @ yu[:, 1]
        hy = h @ yl + b @ yt + a.real @ yu[:, 0] + a.imag @ yu[:, 1]
        g[0] += gty / yt[0]
        b[0] -= (hy + 1.0) / yt[0]
    elif kind == "unbounded":
        # A direction d with |A_j d| < g_j'd, G d < 0 and c'd = -1; x = 0 strictly feasible.
        d = rng.standard_normal(n)
        need = np.abs(A @ d) + 0.1 - g @ d
        g += np.outer(np.maximum(need, 0.0), d) / (d @ d)
        excess = G @ d + 0.1
        G -= np.outer(np.maximum(excess, 0.0), d) / (d @ d)
        b = np.abs(a) + 1.0
        h = np.ones(ml)
        c = rng.standard_normal(n)
        c -= (c @ d + 1.0) * d / (d @ d)
    return c, G, h, a, A, b, g


# (n, cones, linear rows, with g, kind): small to moderate, so conelp's per-cone Python loops stay fast.
SHAPES = [
    (1, 1, 0, False, "feasible"), (1, 4, 2, True, "feasible"), (2, 1, 0, True, "feasible"),
    (2, 10, 0, False, "feasible"), (2, 50, 4, True, "feasible"), (3, 20, 3, True, "feasible"),
    (4, 100, 0, False, "feasible"), (5, 30, 5, True, "feasible"), (6, 200, 6, False, "feasible"),
    (8, 80, 0, True, "feasible"), (10, 300, 10, True, "feasible"), (12, 150, 0, False, "feasible"),
    (15, 400, 15, True, "feasible"), (20, 500, 0, True, "feasible"), (25, 250, 25, False, "feasible"),
    (33, 600, 0, True, "feasible"), (3, 10, 2, True, "infeasible"), (10, 100, 5, True, "infeasible"),
    (3, 10, 2, True, "unbounded"), (10, 100, 5, True, "unbounded"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--solve", help="solve this problem file with conelp and print JSON")
    parser.add_argument("--tolerance", type=float,
                        help="with --solve: conelp's abstol = reltol = feastol (default: the "
                             "tightest of 1e-9, 1e-8, 1e-7 it reaches)")
    args = parser.parse_args()
    if args.solve:
        tolerances = (args.tolerance,) if args.tolerance else (1e-9, 1e-8, 1e-7)
        status, objective, iterations, seconds = solve_conelp(read_problem(args.solve), tolerances)
        print(json.dumps({"status": status, "objective": objective, "iterations": iterations,
                          "solve_time_s": seconds}))
        return 0
    rng = np.random.default_rng(20261212)
    for index, (n, mc, ml, with_g, kind) in enumerate(SHAPES):
        problem = random_problem(rng, n, mc, ml, with_g, kind)
        status, objective, iterations, _ = solve_conelp(problem)
        path = os.path.join(args.out, "problem_%02d.txt" % index)
        write_problem(path, *problem, reference=(status, objective, iterations))
        print("%s: n %d, cones %d, linear %d, %s: %s %.12g (%d iterations)" %
              (path, n, mc, ml, kind, status, objective, iterations))
    return 0


if __name__ == "__main__":
    sys.exit(main())
