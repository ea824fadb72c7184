//! `curvetess._native`: the Rust side of the Python package. It turns Python's dicts and
//! lists into the scene's JSON value (so a curve is validated by the very rules, and
//! refused with the very messages, of a scene file), runs the job on a
//! [`curvetess::engine::Engine`] with the interpreter released, and hands the vertices
//! back as numpy arrays named as in the `.npz` output.
//!
//! The package's Python layer (`curvetess/__init__.py`) wraps this module; its names are
//! not meant to be called directly.

use curvetess::engine::{Backend, Engine, Job, Outcome};
use curvetess::packing::adaptive::Tolerance;
use curvetess::real::Precision;
use curvetess::tessellate::Tessellation;
use curvetess::{Error, Scene};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::sync::Mutex;

/// Why a Python object has no JSON value, and where: the path's segments, innermost
/// first (collected as the error unwinds, so that the common case builds no paths).
struct Unusable {
    reversed_path: Vec<String>,
    message: String,
}

impl Unusable {
    fn new(message: String) -> Self {
        Unusable {
            reversed_path: Vec::new(),
            message,
        }
    }

    fn at(mut self, segment: String) -> Self {
        self.reversed_path.push(segment);
        self
    }

    /// The `ValueError`, its path under `root` (`curves[3].points[1][0]`).
    fn into_py(self, root: &str) -> PyErr {
        let mut path = root.to_string();
        for segment in self.reversed_path.iter().rev() {
            if !segment.starts_with('[') && !path.is_empty() {
                path.push('.');
            }
            path.push_str(segment);
        }
        PyValueError::new_err(format!("{}: {}", shown(&path), self.message))
    }
}

impl From<PyErr> for Unusable {
    fn from(e: PyErr) -> Self {
        Unusable::new(e.to_string())
    }
}

/// The JSON value of a Python object in the scene schema: dicts with string keys, lists
/// and tuples, numbers, strings, booleans and `None`; numpy arrays and scalars through
/// their `tolist()`.
fn to_json(obj: &Bound<'_, PyAny>) -> Result<serde_json::Value, Unusable> {
    use serde_json::Value;
    // Floats first (the bulk of any scene); bool before int, as Python's bool is an int.
    if let Ok(f) = obj.cast::<PyFloat>() {
        finite(Some(f.value()))
    } else if let Ok(list) = obj.cast::<PyList>() {
        items(list.iter(), list.len())
    } else if obj.is_none() {
        Ok(Value::Null)
    } else if let Ok(b) = obj.cast::<PyBool>() {
        Ok(Value::Bool(b.is_true()))
    } else if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            Ok(Value::from(i))
        } else if let Ok(u) = obj.extract::<u64>() {
            Ok(Value::from(u))
        } else {
            finite(obj.extract::<f64>().ok())
        }
    } else if let Ok(s) = obj.cast::<PyString>() {
        Ok(Value::String(s.to_str()?.to_owned()))
    } else if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::with_capacity(d.len());
        for (key, value) in d.iter() {
            let Ok(key) = key.cast::<PyString>() else {
                return Err(Unusable::new(format!(
                    "keys must be strings, not {}",
                    type_name(&key)
                )));
            };
            let key = key.to_str()?.to_owned();
            match to_json(&value) {
                Ok(v) => map.insert(key, v),
                Err(e) => return Err(e.at(key)),
            };
        }
        Ok(Value::Object(map))
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        items(tuple.iter(), tuple.len())
    } else if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        // numpy arrays and scalars: plain Python lists and numbers.
        to_json(&obj.call_method0("tolist")?)
    } else {
        Err(Unusable::new(format!(
            "cannot use a value of type {} (numbers, lists, dicts and numpy arrays are)",
            type_name(obj)
        )))
    }
}

fn items<'py>(
    iter: impl Iterator<Item = Bound<'py, PyAny>>,
    len: usize,
) -> Result<serde_json::Value, Unusable> {
    let mut out = Vec::with_capacity(len);
    for (i, item) in iter.enumerate() {
        out.push(to_json(&item).map_err(|e| e.at(format!("[{i}]")))?);
    }
    Ok(serde_json::Value::Array(out))
}

/// A finite number, or the error the scene gives one that is not.
fn finite(v: Option<f64>) -> Result<serde_json::Value, Unusable> {
    match v.and_then(serde_json::Number::from_f64) {
        Some(n) => Ok(serde_json::Value::Number(n)),
        None => Err(Unusable::new(format!(
            "{} is not a finite number",
            v.map_or("an integer this large".to_string(), |v| v.to_string())
        ))),
    }
}

fn shown(path: &str) -> &str {
    if path.is_empty() { "scene" } else { path }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// The scene of `curves`: a scene dict (with `curves`, `shapes` or both), one curve
/// dict, or a list of curve dicts.
///
/// Curves in the expected shape — known keys; lists of Python floats and ints or
/// float64 numpy arrays — are read straight into their specs. Anything else goes the
/// general way, through a JSON value and the scene's deserializer, so that every refusal
/// is the one a scene file gets for the same content.
fn scene_of(curves: &Bound<'_, PyAny>) -> PyResult<Scene> {
    let dict = curves.cast::<PyDict>().ok();
    let is_scene = dict.is_some_and(|d| {
        d.contains("curves").unwrap_or(false) || !d.contains("kind").unwrap_or(false)
    });
    let fast = match (dict, is_scene) {
        (Some(scene), true) => fast::scene(scene),
        (Some(one), false) => fast::curve(one).map(|spec| (None, vec![spec])),
        (None, _) => fast::curves(curves).map(|specs| (None, specs)),
    };
    if let Some((samples, specs)) = fast {
        return Scene::from_specs(samples, specs).map_err(|e| PyValueError::new_err(e.to_string()));
    }
    let value = if is_scene {
        to_json(curves).map_err(|e| e.into_py(""))?
    } else if dict.is_some() {
        serde_json::json!({ "curves": [to_json(curves).map_err(|e| e.into_py("curves[0]"))?] })
    } else {
        serde_json::json!({ "curves": to_json(curves).map_err(|e| e.into_py("curves"))? })
    };
    // A scene's shapes are sampled as one curve per segment, after its curves, as
    // `curvetess tessellate` samples them.
    Scene::from_value(value)
        .and_then(Scene::with_shape_curves)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Reading curve dicts straight into [`CurveSpec`]s; `None` wherever the general path
/// must decide (and word the refusal).
mod fast {
    use super::*;
    use curvetess::{CurveKind, CurveSpec};
    use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};

    pub(super) fn scene(d: &Bound<'_, PyDict>) -> Option<(Option<f64>, Vec<CurveSpec>)> {
        let mut samples = None;
        let mut specs = None;
        for (key, value) in d.iter() {
            match key.cast::<PyString>().ok()?.to_str().ok()? {
                "samples" => samples = Some(number(&value)?),
                "curves" => specs = Some(curves(&value)?),
                _ => return None,
            }
        }
        Some((samples, specs?))
    }

    pub(super) fn curves(list: &Bound<'_, PyAny>) -> Option<Vec<CurveSpec>> {
        each(list, |c| curve(c.cast::<PyDict>().ok()?))
    }

    pub(super) fn curve(d: &Bound<'_, PyDict>) -> Option<CurveSpec> {
        let mut spec = CurveSpec::default();
        for (key, value) in d.iter() {
            match key.cast::<PyString>().ok()?.to_str().ok()? {
                "kind" => {
                    spec.kind = Some(
                        value
                            .cast::<PyString>()
                            .ok()?
                            .to_str()
                            .ok()?
                            .parse::<CurveKind>()
                            .ok()?,
                    )
                }
                "points" => spec.points = Some(rows(&value)?),
                "tangents" => spec.tangents = Some(rows(&value)?),
                "coefficients" => spec.coefficients = Some(rows(&value)?),
                "weights" => spec.weights = Some(numbers(&value)?),
                "knots" => spec.knots = Some(numbers(&value)?),
                "params" => spec.params = Some(numbers(&value)?),
                "domain" => spec.domain = Some(numbers(&value)?),
                "degree" => spec.degree = Some(number(&value)?),
                "alpha" => spec.alpha = Some(number(&value)?),
                "samples" => spec.samples = Some(number(&value)?),
                _ => return None,
            }
        }
        Some(spec)
    }

    /// A Python float or int (not a bool, which a scene refuses), or a numpy float64
    /// scalar (a float subclass).
    fn number(v: &Bound<'_, PyAny>) -> Option<f64> {
        if let Ok(f) = v.cast::<PyFloat>() {
            Some(f.value())
        } else if v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>() {
            v.extract::<i64>().ok().map(|i| i as f64)
        } else {
            None
        }
    }

    fn numbers(v: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
        if let Ok(a) = v.cast::<PyArray1<f64>>() {
            return Some(a.readonly().as_array().to_vec());
        }
        each(v, |x| number(&x))
    }

    /// `f` of each item of a list or tuple.
    fn each<T>(
        v: &Bound<'_, PyAny>,
        f: impl FnMut(Bound<'_, PyAny>) -> Option<T>,
    ) -> Option<Vec<T>> {
        if let Ok(list) = v.cast::<PyList>() {
            list.iter().map(f).collect()
        } else {
            v.cast::<PyTuple>().ok()?.iter().map(f).collect()
        }
    }

    fn rows(v: &Bound<'_, PyAny>) -> Option<Vec<Vec<f64>>> {
        if let Ok(a) = v.cast::<PyArray2<f64>>() {
            if a.shape()[1] == 0 {
                return None;
            }
            let a = a.readonly();
            return Some(
                a.as_array()
                    .rows()
                    .into_iter()
                    .map(|r| r.to_vec())
                    .collect(),
            );
        }
        each(v, |r| numbers(&r))
    }
}

/// The Python exception for a curvetess error: `ValueError` for the input's faults (with
/// what to change where there is something), `MemoryError` and `RuntimeError` for the
/// machine's.
fn py_error(e: Error) -> PyErr {
    use curvetess::packing::batch::PackError;
    let hint = match &e {
        Error::Pack(PackError::OutOfRange {
            value, precision, ..
        }) if *precision == "f32" && value.is_finite() => " (use precision=\"f64\")",
        Error::Pack(PackError::DegreeTooHigh { .. } | PackError::ConversionInaccurate { .. }) => {
            " (use backend=\"cpu\")"
        }
        Error::Adaptive(curvetess::adaptive::AdaptiveError::BelowPrecision {
            precision: "f32",
            ..
        }) => " (use precision=\"f64\" or a larger tolerance)",
        _ => "",
    };
    let message = match &e {
        Error::Engine(e) => e
            .to_string()
            .replacen("precision f32", "precision=\"f32\"", 1),
        e => e.to_string(),
    };
    let message = format!("{message}{hint}");
    let out_of_memory = matches!(
        e,
        Error::Pack(PackError::OutOfMemory { .. })
            | Error::Tessellate(curvetess::tessellate::TessellateError::OutOfMemory { .. })
            | Error::Gpu(curvetess::gpu::GpuError::OutOfHostMemory { .. })
    );
    if out_of_memory {
        PyMemoryError::new_err(message)
    } else if e.is_input() {
        PyValueError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

fn precision_of(name: Option<&str>) -> PyResult<Option<Precision>> {
    match name {
        None => Ok(None),
        Some("f32") => Ok(Some(Precision::F32)),
        Some("f64") => Ok(Some(Precision::F64)),
        Some(other) => Err(PyValueError::new_err(format!(
            "precision {other:?}: expected \"f32\", \"f64\" or None"
        ))),
    }
}

/// The job's samples: the curve's own, then `samples` (one count, or one per curve),
/// then the scene's, then 64.
fn samples_of(scene: &Scene, samples: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<u32>> {
    let Some(samples) = samples.filter(|s| !s.is_none()) else {
        return Ok(scene.sample_counts(None));
    };
    let count = |v: &Bound<'_, PyAny>, what: String| -> PyResult<u32> {
        match v.extract::<i64>() {
            Ok(n) if (2..=u32::MAX as i64).contains(&n) => Ok(n as u32),
            Ok(n) => Err(PyValueError::new_err(format!(
                "{what} {n}: at least 2 samples are needed"
            ))),
            Err(_) => Err(PyValueError::new_err(format!(
                "{what}: expected an integer, not {}",
                type_name(v)
            ))),
        }
    };
    let Ok(iter) = samples.try_iter() else {
        // One count for every curve (a Python or numpy integer).
        return Ok(scene.sample_counts(Some(count(samples, "samples".into())?)));
    };
    let per_curve: Vec<Bound<'_, PyAny>> = iter.collect::<PyResult<_>>()?;
    if per_curve.len() != scene.curves.len() {
        return Err(PyValueError::new_err(format!(
            "samples: {} counts given for {} curves",
            per_curve.len(),
            scene.curves.len()
        )));
    }
    // A curve's own samples still come first, as for a single count.
    per_curve
        .iter()
        .zip(&scene.curves)
        .enumerate()
        .map(|(i, (v, curve))| match curve.samples {
            Some(own) => Ok(own),
            None => count(v, format!("samples[{i}]")),
        })
        .collect()
}

fn tolerance_of(
    tolerance: Option<&Bound<'_, PyAny>>,
    curves: usize,
) -> PyResult<Option<Tolerance>> {
    let Some(tolerance) = tolerance.filter(|t| !t.is_none()) else {
        return Ok(None);
    };
    if let Ok(t) = tolerance.extract::<f64>() {
        return Ok(Some(Tolerance::Uniform(t)));
    }
    let per_curve: Vec<f64> = tolerance
        .call_method0("__iter__")
        .and_then(|it| {
            it.try_iter()?
                .map(|v| v.and_then(|v| v.extract::<f64>()))
                .collect()
        })
        .map_err(|_| {
            PyValueError::new_err(format!(
                "tolerance: expected a number or one per curve, not {}",
                type_name(tolerance)
            ))
        })?;
    if per_curve.len() != curves {
        return Err(PyValueError::new_err(format!(
            "tolerance: {} tolerances given for {curves} curves",
            per_curve.len()
        )));
    }
    Ok(Some(Tolerance::PerCurve(per_curve)))
}

/// The result's arrays, as in the `.npz` output: `params` (V), `points`, `d1`, `d2`
/// (V, 3), `curve_first`, `curve_count`, `curve_dim` (N, int64); reals in `dtype`.
fn arrays<'py>(py: Python<'py>, tess: Tessellation, float32: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = tess.params.len();
    let reals = |values: Vec<f64>, shape: &[usize]| -> PyResult<Bound<'py, PyAny>> {
        Ok(if float32 {
            let narrow: Vec<f32> = values.iter().map(|&x| x as f32).collect();
            PyArray1::from_vec(py, narrow).reshape(shape)?.into_any()
        } else {
            PyArray1::from_vec(py, values).reshape(shape)?.into_any()
        })
    };
    // A DVec3 is three f64 without padding: the vectors become the array's buffer as
    // they are.
    let flat = |points: Vec<curvetess::glam::DVec3>| -> Vec<f64> { bytemuck::cast_vec(points) };
    d.set_item("params", reals(tess.params, &[v])?)?;
    d.set_item("points", reals(flat(tess.points), &[v, 3])?)?;
    if !tess.d1.is_empty() {
        d.set_item("d1", reals(flat(tess.d1), &[v, 3])?)?;
    }
    if !tess.d2.is_empty() {
        d.set_item("d2", reals(flat(tess.d2), &[v, 3])?)?;
    }
    let ints = |x: Vec<i64>| PyArray1::from_vec(py, x);
    d.set_item(
        "curve_first",
        ints(tess.first.iter().map(|&x| x as i64).collect()),
    )?;
    d.set_item(
        "curve_count",
        ints(tess.count.iter().map(|&x| x as i64).collect()),
    )?;
    d.set_item(
        "curve_dim",
        ints(tess.dims.iter().map(|&x| x as i64).collect()),
    )?;
    Ok(d)
}

/// Keeps a backend, and for the gpu its device and compiled kernels, across calls.
#[pyclass(module = "curvetess._native")]
struct Tessellator {
    engine: Mutex<Engine>,
    backend: Backend,
    device: Option<String>,
}

#[pymethods]
impl Tessellator {
    #[new]
    #[pyo3(signature = (backend = "auto", device = None))]
    fn new(backend: &str, device: Option<String>) -> PyResult<Self> {
        let parsed = Backend::from_name(backend).ok_or_else(|| {
            PyValueError::new_err(format!(
                "backend {backend:?}: expected \"auto\", \"gpu\", \"cpu\" or \"cpu-parallel\""
            ))
        })?;
        if device.is_some() && !matches!(parsed, Backend::Auto | Backend::Gpu) {
            return Err(PyValueError::new_err(format!(
                "device {:?}: only the gpu backend has a device, not {backend:?}",
                device.as_deref().unwrap_or_default()
            )));
        }
        Ok(Tessellator {
            engine: Mutex::new(Engine::new(parsed, device.clone())),
            backend: parsed,
            device,
        })
    }

    /// The backend asked for.
    #[getter]
    fn backend(&self) -> &'static str {
        self.backend.name()
    }

    /// The device asked for, if one was.
    #[getter]
    fn device(&self) -> Option<String> {
        self.device.clone()
    }

    /// Returns `(arrays, info)`: the result's arrays and where it ran.
    // One argument per keyword of the Python call.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (curves, samples = None, tolerance = None, derivatives = 0, precision = None, dtype = None))]
    fn tessellate<'py>(
        &self,
        py: Python<'py>,
        curves: &Bound<'py, PyAny>,
        samples: Option<&Bound<'py, PyAny>>,
        tolerance: Option<&Bound<'py, PyAny>>,
        derivatives: i64,
        precision: Option<&str>,
        dtype: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        if !(0..=2).contains(&derivatives) {
            return Err(PyValueError::new_err(format!(
                "derivatives {derivatives}: expected 0, 1 or 2"
            )));
        }
        let float32 = match dtype.filter(|d| !d.is_none()) {
            None => false,
            Some(d) => {
                // Whatever numpy calls float32 or float64 ("f4", np.float32, …).
                let name: String = py
                    .import("numpy")?
                    .call_method1("dtype", (d,))?
                    .getattr("name")?
                    .extract()?;
                match name.as_str() {
                    "float32" => true,
                    "float64" => false,
                    other => {
                        return Err(PyValueError::new_err(format!(
                            "dtype {other}: expected float32 or float64"
                        )));
                    }
                }
            }
        };
        let scene = scene_of(curves)?;
        let job = Job {
            samples: samples_of(&scene, samples)?,
            derivatives: derivatives as u8,
            tolerance: tolerance_of(tolerance, scene.curves.len())?,
            precision: precision_of(precision)?,
            ..Default::default()
        };
        let list = scene.into_curve_list();
        let engine = &self.engine;
        let outcome: Result<Outcome, Error> = py.detach(|| {
            let mut engine = engine.lock().unwrap_or_else(|poison| poison.into_inner());
            engine.run(&list, &job)
        });
        let outcome = outcome.map_err(py_error)?;
        let info = PyDict::new(py);
        info.set_item("notes", outcome.notes())?;
        let plan = &outcome.plan;
        info.set_item("backend", plan.backend.name())?;
        info.set_item("precision", plan.precision.name())?;
        info.set_item("why", plan.why)?;
        info.set_item("device", plan.device.clone())?;
        Ok((arrays(py, outcome.tessellation, float32)?, info))
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Tessellator>()?;
    m.add("DEFAULT_SAMPLES", curvetess::scene::DEFAULT_SAMPLES)?;
    m.add("DEFAULT_SCENE_JSON", curvetess::scene::DEFAULT_SCENE_JSON)?;
    Ok(())
}
