#!/usr/bin/python3
"""Finds the balanced stage's coupling scale of clients/sim/make_scan_stage.py (offline, not a test).

The x design of the scan stage is limited by the circle (7.20) or by the generalized Gershgorin
condition (7.21); both bound rho - eta near the crossover. The Gershgorin bound tightens as the
coupling grows, the circle's hardly moves, so there is one scale of the thrust lever arms E_u at
which the two bounds meet: above it the Gershgorin band alone limits alpha, below it the circle
alone. This script bisects on that scale with the plugin itself: per scale, make_scan_stage.py
--coupling-scale writes the x request, `servotune design peak_filter --local` designs it, and the
activities min over the grid of (right - left) / right of (7.20) and (7.21) (in [0.5, 2) f_c) are
recomputed here from the request and the returned rho, eta (the Tustin filter pre-warped at w, as
the plugin implements it at sample_time_s). The sign of circle - Gershgorin activity is bisected.

    /usr/bin/python3 tests/peak_filter/find_balanced_coupling.py BUILD_DIR [lo hi]

BUILD_DIR holds bin/servotune and plugins/lib/servotune_peak_filter.so. Prints every step.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def frf(r):
    k, o, i = len(r["freq_hz"]), r["outputs"], r["inputs"]
    return (np.array(r["re"]) + 1j * np.array(r["im"])).reshape(k, o, i)


def activities(request, axis, gm_db=4.0, pm_deg=20.0):
    """(circle, Gershgorin) activity of the returned x filter, recomputed from the request."""
    f = np.array(request["plant"]["freq_hz"])
    p, c = frf(request["plant"]), frf(request["controller"])
    T = request["sample_time_s"]
    w = 2 * np.pi * axis["frequency_hz"]
    rho, eta = axis["rho"], axis["eta"]
    s = 1j * w * np.tan(np.pi * f * T) / np.tan(w * T / 2)  # Tustin pre-warped at w
    F = (s**2 + 2 * rho * w * s + w**2) / (s**2 + 2 * eta * w * s + w**2)  # (7.1)
    L0 = p[:, 0, 0] * c[:, 0, 0]
    L = L0 * F
    g, phi = 10 ** (gm_db / 20), np.radians(pm_deg)
    sigma = (g * g - 1) / (2 * g * (g * np.cos(phi) - 1))  # (7.14)-(7.15)
    r_m = ((g - 1) ** 2 + 2 * g * (1 - np.cos(phi))) / (2 * g * (g * np.cos(phi) - 1))
    circle = np.min(1 - r_m / np.abs(L + sigma))
    # The first gain crossover of L0, interpolated in log|L| over log f.
    a = np.log(np.abs(L0))
    k = np.nonzero(np.sign(a[:-1]) != np.sign(a[1:]))[0][0]
    fc = np.exp(np.log(f[k]) - a[k] / (a[k + 1] - a[k]) * (np.log(f[k + 1]) - np.log(f[k])))
    band = (f >= 0.5 * fc) & (f < 2 * fc)
    gersh = 1.0
    for k in np.nonzero(band)[0]:
        m = np.abs(p[k] / np.diag(p[k])[None, :])  # |P_lm / P_mm| (7.16)
        np.fill_diagonal(m, 0)
        lam = np.max(np.abs(np.linalg.eigvals(m)))
        gersh = min(gersh, 1 - lam * abs(L[k]) / abs(1 + L[k]))  # (7.21)
    return circle, gersh


def design(build, scale, tmp):
    subprocess.run(["/usr/bin/python3", os.path.join(SOURCE, "clients/sim/make_scan_stage.py"), tmp,
                    "x", "--coupling-scale", repr(scale)], check=True)
    request_path = os.path.join(tmp, "peak_filter_request_coupling.json")
    out = os.path.join(tmp, "result.json")
    subprocess.run([os.path.join(build, "bin/servotune"), "design", "peak_filter", "--local",
                    "--plugin-dir", os.path.join(build, "plugins/lib"), "--request", request_path,
                    "--out", out], check=True, stdout=subprocess.DEVNULL)
    with open(request_path) as r, open(out) as a:
        request, axis = json.load(r), json.load(a)["axes"][0]
    circle, gersh = activities(request, axis)
    print("scale %.5f: alpha %.5e rho %.5f eta %.6f, activity circle %.5f Gershgorin %.5f"
          % (scale, axis["alpha"], axis["rho"], axis["eta"], circle, gersh), flush=True)
    return circle - gersh


def main(build, lo, hi):
    with tempfile.TemporaryDirectory() as tmp:
        # lo: the circle limits (its activity below Gershgorin's); hi: the Gershgorin band does.
        assert design(build, lo, tmp) < 0 < design(build, hi, tmp)
        while hi - lo > 1e-4:
            mid = 0.5 * (lo + hi)
            if design(build, mid, tmp) < 0:
                lo = mid
            else:
                hi = mid
        print("balanced coupling scale: %.4f (bracket [%.5f, %.5f])" % (0.5 * (lo + hi), lo, hi))


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 0.6,
         float(sys.argv[3]) if len(sys.argv) > 3 else 1.0)
