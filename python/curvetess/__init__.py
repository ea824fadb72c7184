"""Tessellation of Bézier, rational Bézier, B-spline, NURBS, Hermite, Catmull–Rom,
polynomial and Lagrange curves into numpy arrays, on the CPU (f64 reference, or every
core) or on a Vulkan device's compute kernels.

Curves are dicts in the scene-file schema (README, "Scene files"), or what
:func:`from_scipy` and :func:`from_geomdl` make of scipy and geomdl curves::

    >>> import curvetess
    >>> res = curvetess.tessellate([{"kind": "bezier", "points": [[0, 0], [1, 2], [2, 0]]}],
    ...                            samples=3, backend="cpu")
    >>> res.points[1].tolist()
    [1.0, 1.0, 0.0]
    >>> res["params"].tolist()
    [0.0, 0.5, 1.0]

Invalid input raises ``ValueError`` with the message the command line gives, naming the
curve and field (``curves[3] (bspline): knots[2] ...``).
"""

from __future__ import annotations

import json
from typing import Any, Iterable, Iterator, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

__all__ = [
    "Result",
    "Tessellator",
    "default_scene",
    "from_geomdl",
    "from_scipy",
    "tessellate",
]

DEFAULT_SAMPLES: int = _native.DEFAULT_SAMPLES
"""The sample count of a curve when neither it, the call nor the scene gives one."""

_ARRAYS = ("params", "points", "d1", "d2", "curve_first", "curve_count", "curve_dim")


class Result(Mapping):
    """A tessellation: the arrays of the command line's ``.npz`` output, readable as
    ``res["points"]`` and ``res.points``.

    - ``params`` (V,): the parameter of every vertex;
    - ``points`` (V, 3): positions (2D curves have z = 0);
    - ``d1``, ``d2`` (V, 3): first and second derivatives, when asked for;
    - ``curve_first``, ``curve_count``, ``curve_dim`` (N,) int64: each curve's first
      vertex, vertex count and dimension.

    ``backend``, ``precision`` and ``device`` say where it ran; ``notes`` what the caller
    may want to know (a fallback from the gpu, curves not within the tolerance).
    """

    def __init__(self, arrays: dict, info: dict):
        self._arrays = arrays
        self.backend: str = info["backend"]
        self.precision: str = info["precision"]
        self.device: Optional[str] = info["device"]
        self.notes: list = list(info["notes"])
        self.why: str = info["why"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __getattr__(self, name: str) -> np.ndarray:
        # Only for the arrays; everything else is a normal attribute.
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._arrays[name]
        except KeyError:
            if name in _ARRAYS:
                raise AttributeError(
                    f"{name}: not computed (derivatives={1 if name == 'd1' else 2} gives it)"
                ) from None
            raise AttributeError(name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        v, n = len(self._arrays["params"]), len(self._arrays["curve_first"])
        return (
            f"<curvetess.Result: {n} curves, {v} vertices, "
            f"{self.backend} {self.precision}, arrays {', '.join(self._arrays)}>"
        )

    def curve(self, i: int, name: str = "points") -> np.ndarray:
        """The rows of array ``name`` that belong to curve ``i`` (a view)."""
        first = int(self._arrays["curve_first"][i])
        return self._arrays[name][first : first + int(self._arrays["curve_count"][i])]

    def split(self, name: str = "points") -> list:
        """Array ``name`` split by curve: one view per curve."""
        return np.split(self._arrays[name], self._arrays["curve_first"][1:])


CurvesLike = Union[Mapping, Sequence[Any]]


def _flatten(curves: CurvesLike) -> CurvesLike:
    """A scene dict or one curve dict as given; a list with the lists that converters
    return for one source (a scipy ``PPoly`` gives one curve per interval) spliced in."""
    if isinstance(curves, Mapping):
        return curves
    out = []
    for c in curves:
        if isinstance(c, (list, tuple)) and (not c or isinstance(c[0], Mapping)):
            out.extend(c)
        else:
            out.append(c)
    return out


class Tessellator:
    """Keeps a backend — for the gpu, its Vulkan device and compiled kernels — across
    calls, so that later calls do not pay for starting it.

    ``backend`` is ``"auto"`` (the command line's rule: cpu-parallel, but the gpu when a
    device is named or adaptive tessellation in f32 is asked for), ``"gpu"``, ``"cpu"``
    (the f64 reference) or ``"cpu-parallel"``. ``device`` names a Vulkan device by index
    or part of its name (or set ``CURVETESS_DEVICE``).

    >>> t = curvetess.Tessellator(backend="cpu")                # doctest: +SKIP
    >>> t.tessellate(curves, samples=32).points.shape           # doctest: +SKIP
    """

    def __init__(self, backend: str = "auto", device: Optional[Union[str, int]] = None):
        if device is not None and not isinstance(device, str):
            device = str(device)
        self._native = _native.Tessellator(backend, device)

    @property
    def backend(self) -> str:
        """The backend asked for."""
        return self._native.backend

    def tessellate(
        self,
        curves: CurvesLike,
        samples: Optional[Union[int, Sequence[int]]] = None,
        tolerance: Optional[Union[float, Sequence[float]]] = None,
        derivatives: int = 0,
        precision: Optional[str] = None,
        dtype: Any = None,
    ) -> Result:
        """Tessellates ``curves`` (see :func:`tessellate`)."""
        arrays, info = self._native.tessellate(
            _flatten(curves), samples, tolerance, derivatives, precision, dtype
        )
        return Result(arrays, info)


def tessellate(
    curves: CurvesLike,
    samples: Optional[Union[int, Sequence[int]]] = None,
    tolerance: Optional[Union[float, Sequence[float]]] = None,
    derivatives: int = 0,
    backend: str = "auto",
    precision: Optional[str] = None,
    device: Optional[Union[str, int]] = None,
    dtype: Any = None,
) -> Result:
    """Tessellates ``curves`` and returns a :class:`Result`.

    ``curves``: a list of curve dicts in the scene-file schema (numpy arrays allowed for
    any list), a whole scene dict (``{"samples": 32, "curves": [...]}``), one curve dict,
    or what :func:`from_scipy` and :func:`from_geomdl` return.

    Uniform unless ``tolerance`` is given: ``samples`` per curve, where a curve's own
    ``samples`` comes first, then this argument (one count, or one per curve), then the
    scene's, then 64. ``derivatives`` 1 adds ``d1``, 2 also ``d2`` (with respect to the
    parameter).

    Adaptive with ``tolerance`` (model units; one number, or one per curve): every
    curve's polyline within the tolerance of the curve, guaranteed.

    ``precision`` is ``"f32"`` or ``"f64"`` (default: f32 where the backend has it; the
    cpu backend and adaptive cpu-parallel compute in f64). ``dtype`` (float64 default, or
    float32) is that of the returned reals.
    """
    return Tessellator(backend, device).tessellate(
        curves, samples, tolerance, derivatives, precision, dtype
    )


def default_scene() -> dict:
    """The embedded default scene (one curve of every kind) as a dict."""
    return json.loads(_native.DEFAULT_SCENE_JSON)


def _points(c: np.ndarray, what: str) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] not in (2, 3):
        raise ValueError(f"{what}: points of 2 or 3 coordinates are needed, not shape {c.shape}")
    return c


def _greville(t: np.ndarray, k: int, n: int) -> np.ndarray:
    """The B-spline coefficients of the identity x(t) = t: the Greville abscissae."""
    if k == 0:
        return t[:n].copy()
    return np.array([t[i + 1 : i + k + 1].mean() for i in range(n)])


def _bspline(scipy_spline: Any) -> dict:
    t = np.asarray(scipy_spline.t, dtype=np.float64)
    k = int(scipy_spline.k)
    n = len(t) - k - 1
    c = np.asarray(scipy_spline.c, dtype=np.float64)
    if n < 1 or c.shape[0] < n:
        raise ValueError(f"BSpline: {c.shape[0]} coefficients for {len(t)} knots of degree {k}")
    c = c[:n]
    if c.ndim == 1 or (c.ndim == 2 and c.shape[1] == 1):
        # A function y(x): the curve (x, y(x)), its x the identity, exactly.
        c = np.column_stack([_greville(t, k, n), c.reshape(n)])
    elif c.ndim != 2:
        raise ValueError(f"BSpline: coefficients of shape {c.shape} (1, 2 or 3 values each) are needed")
    return {"kind": "bspline", "degree": k, "knots": t, "points": _points(c, "BSpline")}


def _ppoly(pp: Any) -> list:
    """One clamped single-interval B-spline per interval: on [x_i, x_{i+1}] its control
    points are the Bernstein coefficients of the local power basis (a stable change of
    basis), and its parameter is x itself."""
    from math import comb

    x = np.asarray(pp.x, dtype=float)
    c = np.asarray(pp.c, dtype=float)
    if getattr(pp, "axis", 0) != 0:
        raise ValueError("PPoly: axis must be 0")
    k = c.shape[0] - 1
    if c.ndim == 2:
        c = c[:, :, None]
    if c.ndim != 3 or c.shape[2] not in (1, 2, 3):
        raise ValueError(f"PPoly: coefficients of shape {pp.c.shape} (1, 2 or 3 values each) are needed")
    dim = c.shape[2]
    out = []
    for i in range(len(x) - 1):
        lo, hi = x[i], x[i + 1]
        if not hi > lo:
            raise ValueError(f"PPoly: interval {i} [{lo}, {hi}] is empty or descending")
        h = hi - lo
        # Local power coefficients a_j of (x - x_i)^j, scaled to s in [0, 1]: a_j h^j.
        a = np.array([c[k - j, i] * h**j for j in range(k + 1)])
        b = np.array(
            [sum(comb(j, l) / comb(k, l) * a[l] for l in range(j + 1)) for j in range(k + 1)]
        )
        if dim == 1:
            xs = lo + h * np.arange(k + 1) / max(k, 1)
            b = np.column_stack([xs if k > 0 else [lo], b[:, 0]])
        if k == 0:
            # A constant piece: a degree-1 line between its two ends.
            b = np.vstack([b, b if dim != 1 else [[hi, b[0, 1]]]])
            deg = 1
        else:
            deg = k
        out.append(
            {
                "kind": "bspline",
                "degree": deg,
                "knots": [lo] * (deg + 1) + [hi] * (deg + 1),
                "points": _points(b, "PPoly"),
            }
        )
    return out


def from_scipy(spline: Any) -> Union[dict, list]:
    """A curve dict of a ``scipy.interpolate.BSpline``, or a list of curve dicts (one per
    interval) of a ``PPoly`` (``CubicSpline``, ``CubicHermiteSpline``, ``Akima1DInterpolator``,
    ``PchipInterpolator`` …), evaluated with the same parameter.

    Coefficients with 2 or 3 values are the curve's points; a spline of one value per
    coefficient, a function ``y(x)``, becomes the curve ``(x, y(x))`` (its x coefficients
    the Greville abscissae, so that x is the parameter exactly).
    """
    from scipy import interpolate

    if isinstance(spline, interpolate.BSpline):
        return _bspline(spline)
    if isinstance(spline, interpolate.PPoly):
        return _ppoly(spline)
    if isinstance(spline, (list, tuple)):
        return [from_scipy(s) for s in spline]
    raise ValueError(
        f"from_scipy: expected a scipy.interpolate BSpline or PPoly, not {type(spline).__name__}"
    )


def from_geomdl(curve: Any) -> Union[dict, list]:
    """A curve dict of a geomdl ``BSpline.Curve`` or ``NURBS.Curve`` (2D or 3D; its
    knot vector, degree, control points and weights as they are), or a list of them for a
    sequence or ``multi.CurveContainer``."""
    if isinstance(curve, (list, tuple)) or type(curve).__name__ == "CurveContainer":
        return [from_geomdl(c) for c in curve]
    for attr in ("degree", "knotvector", "ctrlpts"):
        if not hasattr(curve, attr):
            raise ValueError(
                f"from_geomdl: expected a geomdl BSpline.Curve or NURBS.Curve, not {type(curve).__name__}"
            )
    spec = {
        "kind": "bspline",
        "degree": int(curve.degree),
        "knots": [float(u) for u in curve.knotvector],
        "points": _points(np.asarray(curve.ctrlpts, dtype=float), "geomdl curve"),
    }
    weights = getattr(curve, "weights", None)
    if weights is not None and getattr(curve, "rational", False):
        spec["kind"] = "nurbs"
        spec["weights"] = [float(w) for w in weights]
    return spec
