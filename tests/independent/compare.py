"""Evaluates a scene with independent implementations (scipy, numpy) at the parameters
curvetess wrote, and prints, per curve, the largest difference of the points and
derivatives relative to the curve's scale, as JSON on stdout.

usage: compare.py SCENE.json CURVETESS_OUTPUT.json

Independent evaluators:
  bezier            scipy.interpolate.BPoly (Bernstein basis), derivatives by BPoly
  rational_bezier   BPoly on homogeneous points (w·x, w), divided with the quotient rule
  bspline           scipy.interpolate.BSpline (any knot vector, clamped or not)
  nurbs             BSpline on homogeneous points, divided with the quotient rule
  hermite           scipy.interpolate.CubicHermiteSpline
  catmull_rom       the Barry–Goldman pyramid (positions only)
  polynomial        numpy.polynomial.Polynomial
  lagrange          scipy.interpolate.KroghInterpolator
"""

import json
import math
import sys

import numpy as np
from scipy.interpolate import BPoly, BSpline, CubicHermiteSpline, KroghInterpolator


def quotient(h, nu_max):
    """Point and derivatives of A/w from homogeneous derivatives h[k] = (A^(k), w^(k))."""
    out = []
    w = h[0][:, -1:]
    for k in range(nu_max + 1):
        v = h[k][:, :-1].copy()
        for i in range(1, k + 1):
            v -= math.comb(k, i) * h[i][:, -1:] * out[k - i]
        out.append(v / w)
    return out


def homogeneous(points, weights):
    w = np.asarray(weights, float)[:, None]
    return np.hstack([points * w, w])


def barry_goldman(points, alpha, t):
    n = len(points)
    p = np.vstack([2 * points[0] - points[1], points, 2 * points[-1] - points[-2]])
    d = np.ones(n - 1) if alpha == 0 else np.linalg.norm(np.diff(points, axis=0), axis=1) ** alpha
    knots = np.concatenate([[-d[0], 0.0], np.cumsum(d), [np.sum(d) + d[-1]]])
    out = []
    for x in t:
        seg = min(max(np.searchsorted(knots[1:-1], x, side="right") - 1, 0), n - 2)
        k = knots[seg:seg + 4]
        q = p[seg:seg + 4]
        lerp = lambda a, b, ta, tb: a + (b - a) * ((x - ta) / (tb - ta))
        a1, a2, a3 = lerp(q[0], q[1], k[0], k[1]), lerp(q[1], q[2], k[1], k[2]), lerp(q[2], q[3], k[2], k[3])
        b1, b2 = lerp(a1, a2, k[0], k[2]), lerp(a2, a3, k[1], k[3])
        out.append(lerp(b1, b2, k[1], k[2]))
    return [np.array(out)]


def evaluate(curve, t):
    """Returns [points, d1, d2] (or fewer) evaluated independently at t."""
    kind = curve["kind"]
    pts = np.asarray(curve.get("points", []), float)
    if kind == "bezier":
        bp = BPoly(pts[:, None, :], [0.0, 1.0])
        return [bp(t, nu) for nu in range(3)]
    if kind == "rational_bezier":
        bp = BPoly(homogeneous(pts, curve["weights"])[:, None, :], [0.0, 1.0])
        return quotient([bp(t, nu) for nu in range(3)], 2)
    if kind in ("bspline", "nurbs"):
        k = int(curve["degree"])
        c = pts if kind == "bspline" else homogeneous(pts, curve["weights"])
        spl = BSpline(np.asarray(curve["knots"], float), c, k, extrapolate=False)
        vals = [spl(t, nu) for nu in range(3)]
        return vals if kind == "bspline" else quotient(vals, 2)
    if kind == "hermite":
        h = CubicHermiteSpline(np.asarray(curve["params"], float), pts, np.asarray(curve["tangents"], float))
        return [h(t, nu) for nu in range(3)]
    if kind == "catmull_rom":
        return barry_goldman(pts, float(curve.get("alpha", 0.5)), t)
    if kind == "polynomial":
        c = np.asarray(curve["coefficients"], float)
        polys = [np.polynomial.Polynomial(c[:, j]) for j in range(c.shape[1])]
        return [np.stack([p.deriv(nu)(t) for p in polys], axis=1) for nu in range(3)]
    if kind == "lagrange":
        kr = KroghInterpolator(np.asarray(curve["params"], float), pts)
        d = kr.derivatives(t, der=3)
        return [d[0], d[1], d[2]]
    raise ValueError(kind)


def main():
    scene = json.load(open(sys.argv[1]))
    ours = json.load(open(sys.argv[2]))["curves"]
    report = []
    for curve, out in zip(scene["curves"], ours):
        t = np.asarray(out["params"], float)
        mine = [np.asarray(out[key], float) for key in ("points", "d1", "d2") if key in out]
        theirs = evaluate(curve, t)
        row = {"kind": curve["kind"]}
        for name, a, b in zip(("points", "d1", "d2"), mine, theirs):
            # Relative to the scale of the quantity over the whole curve.
            scale = max(np.max(np.abs(b)), 1e-300)
            row[name] = float(np.max(np.abs(a - b)) / scale)
        report.append(row)
    json.dump(report, sys.stdout)


if __name__ == "__main__":
    main()
