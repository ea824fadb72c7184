"""The Python package against scipy and geomdl, which nobody here wrote: random batches
of every kind they share, on every backend (the gpu on lavapipe in CI: a missing Vulkan
device fails these tests, it does not skip them)."""

import math

import numpy as np
import pytest
from geomdl import BSpline as GeomdlBSpline
from geomdl import NURBS as GeomdlNURBS
from scipy import interpolate

import curvetess

RNG_SEED = 20261222
# f32 kernels: the error of a few f32 operations on coordinates of size ~1.
F32_ATOL = 2e-5
F64_ATOL = 1e-12


def random_knots(rng, k, n, clamped):
    """n + k + 1 non-decreasing knots, interior ones possibly repeated up to k times."""
    interior = np.sort(rng.uniform(0.0, 1.0, n - k - 1))
    if rng.random() < 0.3 and len(interior) >= 2:
        interior[1] = interior[0]  # a double knot
    if clamped:
        return np.concatenate([[0.0] * (k + 1), interior, [1.0] * (k + 1)]) * 3.0 - 1.0
    ends = np.sort(rng.uniform(-0.5, 1.5, 2 * (k + 1)))
    return np.sort(np.concatenate([ends, interior]))


def random_bsplines(rng, count, dims=(1, 2, 3)):
    out = []
    for _ in range(count):
        k = int(rng.integers(1, 6))
        n = int(rng.integers(k + 1, k + 9))
        t = random_knots(rng, k, n, clamped=rng.random() < 0.5)
        dim = int(rng.choice(dims))
        c = rng.uniform(-2, 2, (n,) if dim == 1 else (n, dim))
        out.append(interpolate.BSpline(t, c, k))
    return out


def domain(spl):
    if isinstance(spl, interpolate.BSpline):
        return spl.t[spl.k], spl.t[len(spl.t) - spl.k - 1]
    return spl.x[0], spl.x[-1]


def scipy_points(spl, params):
    """scipy's value at params, as curvetess places it: (x, y(x)) for a function. f32
    parameters may round outside the domain: they are taken at its ends."""
    params = np.clip(params, *domain(spl))
    y = spl(params)
    if y.ndim == 1:
        return np.column_stack([params, y, np.zeros_like(y)])
    if y.shape[1] == 2:
        return np.column_stack([y, np.zeros(len(y))])
    return y


def scipy_derivative(spl, params, order):
    params = np.clip(params, *domain(spl))
    if isinstance(spl, interpolate.BSpline) and order > spl.k:
        y = np.zeros_like(spl(params))
    else:
        y = spl(params, order)
    if y.ndim == 1:
        dx = np.ones_like(y) if order == 1 else np.zeros_like(y)
        return np.column_stack([dx, y, np.zeros_like(y)])
    if y.shape[1] == 2:
        return np.column_stack([y, np.zeros(len(y))])
    return y


def assert_close(got, want, atol, what):
    err = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))
    assert err <= atol, f"{what}: max relative error {err:.3g} > {atol:g}"


@pytest.mark.parametrize(
    "backend,precision,atol",
    [("cpu", None, F64_ATOL), ("cpu-parallel", "f64", F64_ATOL), ("cpu-parallel", "f32", F32_ATOL),
     ("gpu", "f32", F32_ATOL), ("gpu", "f64", F64_ATOL)],
)
def test_bsplines_agree_with_scipy(backend, precision, atol):
    rng = np.random.default_rng(RNG_SEED)
    splines = random_bsplines(rng, 60)
    res = curvetess.tessellate(
        [curvetess.from_scipy(s) for s in splines], samples=33, derivatives=2,
        backend=backend, precision=precision,
    )
    assert res.backend == backend
    assert res.precision == (precision or "f64")
    assert len(res.curve_first) == len(splines)
    for i, spl in enumerate(splines):
        t = res.curve(i, "params")
        k = spl.k
        lo, hi = spl.t[k], spl.t[len(spl.t) - k - 1]
        assert len(t) == 33
        if atol == F64_ATOL:
            assert t[0] == lo and t[-1] == hi
        else:
            assert abs(t[0] - lo) <= 1e-6 * max(1, abs(lo)) and abs(t[-1] - hi) <= 1e-6 * max(1, abs(hi))
        assert_close(res.curve(i), scipy_points(spl, t), atol, f"curves[{i}] points")
        for order, name in ((1, "d1"), (2, "d2")):
            want = scipy_derivative(spl, t, order)
            err = np.max(np.abs(res.curve(i, name) - want))
            bound = derivative_bound(spl, order, atol)
            assert err <= bound, f"curves[{i}] {name}: error {err:.3g} > {bound:.3g}"


def derivative_bound(spl, order, unit):
    """What rounding at `unit` allows in a derivative: each order differences the
    coefficients and divides by a knot span, so the bound grows by degree over the
    shortest span per order (with a factor for the operations of de Boor)."""
    c = np.asarray(spl.c, dtype=float)
    size = max(1.0, float(np.max(np.abs(c))), float(np.max(np.abs(spl.t))))
    spans = np.diff(spl.t)
    shortest = float(np.min(spans[spans > 0]))
    return 64 * unit * size * (spl.k / shortest) ** order


def test_ppoly_kinds_agree_with_scipy():
    rng = np.random.default_rng(RNG_SEED + 1)
    x = np.sort(rng.uniform(0, 10, 9))
    y = rng.uniform(-1, 1, 9)
    sources = {
        "CubicSpline": interpolate.CubicSpline(x, y),
        "CubicSpline 2D": interpolate.CubicSpline(x, rng.uniform(-1, 1, (9, 2))),
        "CubicHermiteSpline": interpolate.CubicHermiteSpline(x, y, rng.uniform(-2, 2, 9)),
        "Akima": interpolate.Akima1DInterpolator(x, y),
        "Pchip": interpolate.PchipInterpolator(x, rng.uniform(-1, 1, (9, 3))),
        "PPoly degree 5": interpolate.PPoly(rng.uniform(-1, 1, (6, 8)), x),
    }
    for name, pp in sources.items():
        curves = curvetess.from_scipy(pp)
        assert len(curves) == len(x) - 1, name
        res = curvetess.tessellate(curves, samples=17, backend="cpu")
        t = res.params
        assert t[0] == x[0] and t[-1] == x[-1], name
        # Each interval is its own curve, ending in its left limit where scipy takes the
        # next interval's value (they differ where the PPoly jumps).
        ends = np.zeros(len(t), bool)
        ends[res.curve_first + res.curve_count - 1] = True
        t_scipy = np.where(ends, np.nextafter(t, -np.inf), t)
        want = scipy_points(pp, t_scipy)
        want[:, 0] = np.where(ends, t, want[:, 0]) if pp.c.ndim == 2 else want[:, 0]
        assert_close(res.points, want, 1e-12, name)


def random_geomdl(rng, rational):
    k = int(rng.integers(1, 5))
    n = int(rng.integers(k + 1, k + 8))
    dim = int(rng.choice([2, 3]))
    curve = GeomdlNURBS.Curve() if rational else GeomdlBSpline.Curve()
    curve.degree = k
    pts = rng.uniform(-3, 3, (n, dim))
    if rational:
        w = rng.uniform(0.3, 3.0, n)
        # geomdl takes weighted points for a NURBS curve.
        curve.ctrlptsw = np.column_stack([pts * w[:, None], w]).tolist()
    else:
        curve.ctrlpts = pts.tolist()
    interior = np.sort(rng.uniform(0, 1, n - k - 1)).tolist()
    curve.knotvector = [0.0] * (k + 1) + interior + [1.0] * (k + 1)
    return curve


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("backend,atol", [("cpu", 1e-12), ("gpu", 5e-5)])
def test_geomdl_curves_agree(rational, backend, atol):
    rng = np.random.default_rng(RNG_SEED + 2 + rational)
    curves = [random_geomdl(rng, rational) for _ in range(40)]
    specs = curvetess.from_geomdl(curves)
    assert all(s["kind"] == ("nurbs" if rational else "bspline") for s in specs)
    res = curvetess.tessellate(specs, samples=21, derivatives=1, backend=backend)
    for i, c in enumerate(curves):
        t = res.curve(i, "params")
        want = np.array([c.derivatives(float(u), order=1) for u in t])  # (S, 2, dim)
        dim = c.dimension
        pts = res.curve(i)[:, :dim]
        assert_close(pts, want[:, 0, :], atol, f"curves[{i}] points")
        d1 = res.curve(i, "d1")[:, :dim]
        size = max(1.0, float(np.max(np.abs(want[:, 1, :]))))
        assert np.max(np.abs(d1 - want[:, 1, :])) / size <= 100 * atol, f"curves[{i}] d1"


def test_adaptive_vertices_lie_on_the_curve_and_are_within_tolerance():
    rng = np.random.default_rng(RNG_SEED + 4)
    splines = random_bsplines(rng, 30, dims=(2, 3))
    tol = 1e-3
    for backend, precision in (("cpu", None), ("cpu-parallel", None), ("gpu", "f32")):
        res = curvetess.tessellate(
            [curvetess.from_scipy(s) for s in splines], tolerance=tol, backend=backend,
            precision=precision,
        )
        atol = 1e-11 if precision is None else 1e-4
        for i, spl in enumerate(splines):
            t = res.curve(i, "params")
            assert np.all(np.diff(t) >= 0), f"{backend} curves[{i}]: parameters go back"
            pts = res.curve(i)
            assert_close(pts, scipy_points(spl, t), atol, f"{backend} curves[{i}]")
            # Between consecutive vertices the curve stays within tol of the chord.
            fine = np.linspace(0, 1, 9)[1:-1]
            for a, b, pa, pb in zip(t[:-1], t[1:], pts[:-1], pts[1:]):
                if b == a:
                    continue  # a break: both limits of a jump
                mid = scipy_points(spl, a + (b - a) * fine)
                d = distance_to_segment(mid, pa, pb)
                assert np.max(d) <= tol * (1 + 1e-3) + atol, f"{backend} curves[{i}]"


def distance_to_segment(p, a, b):
    ab = b - a
    denom = float(ab @ ab)
    s = np.clip(((p - a) @ ab) / denom, 0, 1) if denom > 0 else np.zeros(len(p))
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def test_result_reads_like_the_npz_output():
    scene = curvetess.default_scene()
    res = curvetess.tessellate(scene, derivatives=1, backend="cpu")
    n = len(scene["curves"])
    assert set(res) == {"params", "points", "d1", "curve_first", "curve_count", "curve_dim"}
    assert res["points"] is res.points
    assert res.points.shape == (len(res.params), 3) and res.points.dtype == np.float64
    for name in ("curve_first", "curve_count", "curve_dim"):
        assert res[name].dtype == np.int64 and res[name].shape == (n,)
    assert np.all(res.curve_first[1:] == np.cumsum(res.curve_count)[:-1])
    assert [len(p) for p in res.split()] == res.curve_count.tolist()
    with pytest.raises(AttributeError, match="derivatives=2"):
        res.d2
    # Sample precedence: a curve's own samples, then the call's, then the scene's.
    own = [c.get("samples") for c in scene["curves"]]
    res = curvetess.tessellate(scene, samples=5, backend="cpu")
    assert res.curve_count.tolist() == [s or 5 for s in own]
    res = curvetess.tessellate({"samples": 7, "curves": scene["curves"]}, backend="cpu")
    assert res.curve_count.tolist() == [s or 7 for s in own]
    counts = list(range(2, 2 + n))
    res = curvetess.tessellate(scene["curves"], samples=counts, backend="cpu")
    assert res.curve_count.tolist() == [s or c for s, c in zip(own, counts)]
    res32 = curvetess.tessellate(scene, backend="cpu-parallel", precision="f32", dtype="float32")
    assert res32.points.dtype == np.float32 and res32.params.dtype == np.float32


def test_numpy_arrays_and_one_curve_dict_are_accepted():
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
    one = curvetess.tessellate({"kind": "bezier", "points": pts}, samples=3, backend="cpu")
    assert one.points[1].tolist() == [1.0, 1.0, 0.0]
    two = curvetess.tessellate(
        [{"kind": "rational_bezier", "points": pts, "weights": np.ones(3, np.float32)}],
        samples=np.int64(3), backend="cpu",
    )
    assert two.points.tolist() == one.points.tolist()


def test_a_scenes_shapes_are_sampled_one_curve_per_segment():
    square = {"fill": {"paint": "#ff0000"}, "transform": [2, 0, 0, 2, 10, 0],
              "subpaths": [{"start": [0, 0], "closed": True, "segments": [
                  {"kind": "line", "to": [1, 0]},
                  {"kind": "quad", "ctrl": [1, 1], "to": [0, 1]}]}]}
    res = curvetess.tessellate({"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}],
                                "shapes": [square]}, samples=3, backend="cpu")
    # The curve, the two segments and the closing line, in the file's coordinates.
    assert res.curve_count.tolist() == [3, 3, 3, 3]
    line, quad, closing = res.split()[1:]
    assert line[:, :2].tolist() == [[10, 0], [11, 0], [12, 0]]
    assert quad[1, :2].tolist() == [11.5, 1.5]
    assert closing[-1, :2].tolist() == [10, 0]
    with pytest.raises(ValueError, match=r"^shapes\[0\]: subpaths\[0\]\.segments\[1\]: "
                                         r"a quad segment needs ctrl"):
        del square["subpaths"][0]["segments"][1]["ctrl"]
        curvetess.tessellate({"shapes": [square]}, backend="cpu")


def test_auto_is_cpu_parallel_for_uniform_and_gpu_for_f32_adaptive():
    curves = [{"kind": "bezier", "points": [[0, 0], [1, 2], [2, 0]]}]
    assert curvetess.tessellate(curves).backend == "cpu-parallel"
    assert curvetess.tessellate(curves, tolerance=1e-3).backend == "cpu-parallel"
    res = curvetess.tessellate(curves, tolerance=1e-3, precision="f32")
    assert res.backend == "gpu" and res.device


def test_a_tessellator_keeps_its_device():
    t = curvetess.Tessellator(backend="gpu")
    rng = np.random.default_rng(RNG_SEED + 5)
    curves = [curvetess.from_scipy(s) for s in random_bsplines(rng, 10, dims=(2,))]
    first = t.tessellate(curves, samples=9)
    second = t.tessellate(curves, samples=9)
    assert first.device == second.device and first.backend == "gpu"
    np.testing.assert_array_equal(first.points, second.points)
    adaptive = t.tessellate(curves, tolerance=1e-3)
    assert adaptive.backend == "gpu" and len(adaptive.params) > 20


BAD = [
    ([{"kind": "bezier", "points": [[0, 0], [1, 1, 2]]}], {},
     r"^curves\[0\] \(bezier\): points\[1\] has 3 coordinates"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}, {"kind": "spline"}], {},
     r"^curves\[1\]\.kind: kind `spline` is unknown \(one of bezier, "),
    ([{"kind": "bezier", "points": [[0, 0], [1, math.nan]]}], {},
     r"^curves\[0\] \(bezier\): points\[1\]\[1\] is NaN, not a finite number"),
    ([{"kind": "bezier", "points": ((0, 0), (1, math.inf))}], {},
     r"^curves\[0\] \(bezier\): points\[1\]\[1\] is inf, not a finite number"),
    ([{"kind": "bezier", "points": [[0, 0], [1, "a"]]}], {},
     r"^curves\[0\]\.points\[1\]\[1\]: invalid type: string \"a\", expected f64"),
    ([{"kind": "bezier", "points": [[0, 0], [1, object()]]}], {},
     r"^curves\[0\]\.points\[1\]\[1\]: cannot use a value of type object"),
    ([{"kind": "bspline", "degree": 2, "knots": [0, 1, 0, 1, 1, 1], "points": [[0, 0], [1, 1], [2, 0]]}],
     {}, r"^curves\[0\] \(bspline\): knots"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]], "colour": 1}], {},
     r"^curves\[0\]\.colour: unknown field `colour`, expected one of `kind`"),
    ([], {}, r"^curves: the scene has no curves"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"samples": 1}, r"^samples 1: at least 2"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"samples": [3, 4]},
     r"^samples: 2 counts given for 1 curves"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"backend": "vulkan"},
     r"^backend \"vulkan\": expected \"auto\""),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"backend": "cpu", "precision": "f32"},
     r"^precision=\"f32\": the cpu backend computes in f64"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"precision": "f16"}, r"^precision \"f16\""),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"tolerance": -1.0},
     r"tolerance"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"tolerance": 1e-3, "derivatives": 1},
     r"^derivatives: adaptive tessellation gives positions only"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1e39]]}], {"backend": "gpu"},
     r"^curves\[0\] \(bezier\): .*1e39 does not fit in f32 \(use precision=\"f64\"\)"),
    ([{"kind": "bezier", "points": [[0, 0], [1, 1]]}], {"dtype": "int32"}, r"^dtype int32"),
]


@pytest.mark.parametrize("curves,kwargs,message", BAD)
def test_invalid_input_raises_value_error_naming_it(curves, kwargs, message):
    with pytest.raises(ValueError, match=message):
        curvetess.tessellate(curves, **kwargs)


def test_converters_refuse_what_they_do_not_know():
    with pytest.raises(ValueError, match="from_scipy: expected"):
        curvetess.from_scipy(interpolate.interp1d([0, 1], [0, 1]))
    with pytest.raises(ValueError, match="from_geomdl: expected"):
        curvetess.from_geomdl(object())
    spl = interpolate.BSpline(np.arange(8.0), np.ones((4, 4)), 3)
    with pytest.raises(ValueError, match="2 or 3 coordinates"):
        curvetess.from_scipy(spl)
