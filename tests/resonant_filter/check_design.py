#!/usr/bin/python3
"""Independent check of a resonant_filter design (numpy only, nothing from servotune).

usage: check_design.py request.json result.json

Evaluates the returned biquad cascades F_p, F_v at z = exp(j 2 pi f T_s), forms 1 + L = 1 + G_p F_p +
G_v F_v for every case of the request, and checks (6.14) at every grid point: the stroke
|G_p F_p d / (1 + L)| <= y_p,max (6.12-6.13), |1 + L| >= min(10^(-6/20), min|1 + G|) (6.14d, the
case's own margin where the given loop has less), the phase of 1 + L within +-90 deg of 1 + G (6.4d);
and that the worst |e| over the cases falls and the RMS of e falls in every case. Also checks the
figures the result reports. Prints one line per case; exit status 1 on any failure.
"""
import json
import sys

import numpy as np

RELATIVE = 1e-8  # what an interior-point solution meets its bounds to


def complex_of(frf):
    return np.array(frf["re"]) + 1j * np.array(frf["im"])


def cascade_response(discrete, freq_hz, ts):
    q = np.exp(-2j * np.pi * freq_hz * ts)  # z^-1
    h = np.full(freq_hz.shape, discrete.get("gain", 1.0), dtype=complex)
    for s in discrete.get("sections", []):
        num = s.get("b0", 0.0) + q * (s.get("b1", 0.0) + q * s.get("b2", 0.0))
        den = 1.0 + q * (s.get("a1", 0.0) + q * s.get("a2", 0.0))
        h *= num / den
    return h


def rms(amplitude, freq_hz, bin_hz, nyquist_hz):
    """RMS from a one-sided amplitude spectrum: a sinusoid of amplitude A in a bin below Nyquist has
    RMS A/sqrt(2); the Nyquist bin (scaled (1/N) DFT) holds A itself, and half of it is in the band.
    Each point stands for (its cell) / bin_hz bins (cells meeting midway, the outer ones bin_hz / 2
    wide outside, clipped at Nyquist); bin_hz 0: one bin per point."""
    at_nyquist = np.isclose(freq_hz, nyquist_hz, rtol=1e-9, atol=0)
    if bin_hz > 0:
        edges = np.concatenate(([max(0.0, freq_hz[0] - bin_hz / 2)],
                                (freq_hz[1:] + freq_hz[:-1]) / 2,
                                [min(nyquist_hz, freq_hz[-1] + bin_hz / 2)]))
        bins = np.diff(edges) / bin_hz
    else:
        bins = np.where(at_nyquist, 0.5, 1.0)
    power = np.where(at_nyquist, 2 * amplitude ** 2, amplitude ** 2 / 2)
    return np.sqrt(np.sum(bins * power))


def main(request_path, result_path):
    request = json.load(open(request_path))
    result = json.load(open(result_path))
    freq = np.array(request["freq_hz"], dtype=float)
    ts = request["sample_time_s"]
    bin_hz = request.get("spectrum_bin_hz", 0.0)
    filters = {f["actuator"]: f for f in result["filters"]}
    fp = cascade_response(filters["pzt"]["filter"]["discrete"], freq, ts)
    fv = cascade_response(filters["vcm"]["filter"]["discrete"], freq, ts)
    cases = [(complex_of(c["g_pzt"]), complex_of(c["g_vcm"]), complex_of(c["disturbance"]))
             for c in request["cases"]]
    y_max = max(np.max(np.abs(gp * d / (1 + gp + gv))) for gp, gv, d in cases)
    failures = []
    worst_before = worst_after = 0.0
    for i, (gp, gv, d) in enumerate(cases):
        given = 1 + gp + gv
        loop = 1 + gp * fp + gv * fv
        bound = min(10 ** (-6 / 20), np.min(np.abs(given)))
        e_before, e_after = np.abs(d / given), np.abs(d / loop)
        rms_before = rms(e_before, freq, bin_hz, 0.5 / ts)
        rms_after = rms(e_after, freq, bin_hz, 0.5 / ts)
        stroke = np.max(np.abs(gp * fp * d / loop))
        margin = np.min(np.abs(loop))
        cos_phase = np.min(np.real(np.conj(given) * loop) / (np.abs(given) * np.abs(loop)))
        worst_before = max(worst_before, e_before.max())
        worst_after = max(worst_after, e_after.max())
        print("case %d: max|e| %.4f -> %.4f nm, RMS %.4f -> %.4f nm, stroke %.5f <= %.5f nm, "
              "min|1+L| %.5f >= %.5f, min cos(phase dev) %.2e"
              % (i + 1, e_before.max() * 1e9, e_after.max() * 1e9, rms_before * 1e9,
                 rms_after * 1e9, stroke * 1e9, y_max * 1e9, margin, bound, cos_phase))
        if stroke > y_max * (1 + RELATIVE):
            failures.append("case %d: stroke %.6g > %.6g" % (i + 1, stroke, y_max))
        if margin < bound * (1 - RELATIVE):
            failures.append("case %d: min|1+L| %.8g < %.8g" % (i + 1, margin, bound))
        if cos_phase < -RELATIVE:
            failures.append("case %d: phase deviation beyond 90 deg" % (i + 1))
        if not rms_after < rms_before:
            failures.append("case %d: RMS of e did not fall" % (i + 1))
        reported = result["cases"][i]
        for key, value in (("rms_error_before_m", rms_before), ("rms_error_after_m", rms_after)):
            if abs(reported[key] - value) > 1e-6 * value:
                failures.append("case %d: reported %s %.8g, computed %.8g"
                                % (i + 1, key, reported[key], value))
    if not worst_after < worst_before:
        failures.append("worst |e| did not fall")
    if abs(result["worst_error_after_m"] - worst_after) > 1e-6 * worst_after:
        failures.append("reported worst |e| %.8g, computed %.8g"
                        % (result["worst_error_after_m"], worst_after))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
