"""Throughput of one curvetess call on many B-splines against scipy evaluating them curve
by curve, and what a kept Tessellator saves on later calls.

    python python/benches/vs_scipy.py [--curves 100000] [--points 16] [--samples 64] [--runs 5]

Prints a Markdown table of medians (BENCHMARKS.md, "Python package")."""

import argparse
import statistics
import time

import numpy as np
from scipy import interpolate

import curvetess


def median_seconds(f, runs):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), max(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--curves", type=int, default=100_000)
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--degree", type=int, default=3)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    rng = np.random.default_rng(1)
    k, n = a.degree, a.points
    knots = np.concatenate([[0.0] * (k + 1), np.linspace(0, 1, n - k + 1)[1:-1], [1.0] * (k + 1)])
    splines = [interpolate.BSpline(knots, rng.uniform(-1, 1, (n, 2)), k) for _ in range(a.curves)]
    t = np.linspace(0.0, 1.0, a.samples)

    rows = []

    def row(what, stats, note=""):
        rows.append((what, stats, note))

    row("scipy, BSpline(t) curve by curve", median_seconds(lambda: [s(t) for s in splines], a.runs))
    curves = []
    row("curvetess.from_scipy of every curve",
        median_seconds(lambda: curves.__setitem__(slice(None), [curvetess.from_scipy(s) for s in splines]), a.runs))
    for backend, precision in (("auto", None), ("cpu-parallel", "f64"), ("cpu", None), ("gpu", "f32")):
        tess = curvetess.Tessellator(backend)
        tess.tessellate(curves[:10], samples=a.samples, precision=precision)  # start the device
        holder = {}
        stats = median_seconds(
            lambda: holder.__setitem__("r", tess.tessellate(curves, samples=a.samples, precision=precision)),
            a.runs,
        )
        r = holder["r"]
        row(f"curvetess.tessellate, backend={backend!r}", stats, f"ran on {r.backend} {r.precision}")

    # A kept Tessellator: its first call starts the device and compiles the kernels.
    small = curves[:100]
    first = []
    later = []
    for _ in range(3):
        tess = curvetess.Tessellator("gpu")
        start = time.perf_counter()
        tess.tessellate(small, samples=a.samples)
        first.append(time.perf_counter() - start)
        for _ in range(a.runs):
            start = time.perf_counter()
            tess.tessellate(small, samples=a.samples)
            later.append(time.perf_counter() - start)
    print(f"{a.curves:,} B-splines, degree {k}, {n} points, {a.samples} samples each "
          f"({a.curves * a.samples:,} vertices); medians of {a.runs} runs\n")
    print("| what | median s | min–max s | |")
    print("|---|---|---|---|")
    base = rows[0][1][0]
    for what, (med, lo, hi), note in rows:
        print(f"| {what} | {med:.3f} | {lo:.3f}–{hi:.3f} | {note} {base / med:.1f}× scipy |")
    f_med, l_med = statistics.median(first), statistics.median(later)
    print(f"\nTessellator('gpu') on 100 curves: first call {f_med * 1e3:.1f} ms (median of 3), "
          f"later calls {l_med * 1e3:.2f} ms (median of {len(later)}): {l_med / f_med:.3%} of the first")


if __name__ == "__main__":
    main()
