//! Scene files: JSON with a list of curves and optional sample counts, and a list of
//! filled and stroked shapes (format in the README). Loading validates every curve and
//! shape; errors name the path into the file.

use crate::error::{CurveError, CurveKind};
use crate::model::{Curve, CurveSpec};
use crate::path::{Clip, Group, Mask, Shape, ShapeError, ShapeScene, Transform};
use crate::validate;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

mod shapes;

pub use shapes::ListedError;

/// Samples per curve when neither the curve, the caller nor the scene says otherwise.
pub const DEFAULT_SAMPLES: u32 = 64;

/// The scene embedded in the binary: one curve of every kind.
pub const DEFAULT_SCENE_JSON: &str = include_str!("../scenes/default.json");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    samples: Option<f64>,
    curves: Option<Vec<ObjectOnly<CurveSpec>>>,
    shapes: Option<Vec<ObjectOnly<shapes::RawShape>>>,
    clips: Option<Vec<ObjectOnly<shapes::RawClip>>>,
    groups: Option<Vec<ObjectOnly<shapes::RawGroup>>>,
    masks: Option<Vec<ObjectOnly<shapes::RawMask>>>,
    view_box: Option<[f64; 4]>,
}

/// What a JSON object stands for, for error messages.
trait Described {
    const EXPECTING: &'static str;
}

impl Described for RawScene {
    const EXPECTING: &'static str = "a scene object such as {\"curves\": [...]}";
}

impl Described for CurveSpec {
    const EXPECTING: &'static str =
        "a curve object such as {\"kind\": \"bezier\", \"points\": [[0, 0], [1, 1]]}";
}

/// Accepts `T` only when written as a JSON object (serde would also take a list of the
/// fields in order, which no one writes on purpose).
struct ObjectOnly<T>(T);

impl<'de, T: Deserialize<'de> + Described> Deserialize<'de> for ObjectOnly<T> {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct Object<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Described> serde::de::Visitor<'de> for Object<T> {
            type Value = T;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(T::EXPECTING)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
                T::deserialize(serde::de::value::MapAccessDeserializer::new(map))
            }
        }
        de.deserialize_map(Object(std::marker::PhantomData))
            .map(ObjectOnly)
    }
}

/// The most characters of user text a message quotes.
pub const QUOTE_CHARS: usize = 60;

/// User text as a message quotes it: control characters escaped (`\0`, `\n`, `\u{1b}`),
/// and at most [`QUOTE_CHARS`] characters of it, the rest elided with "…".
///
/// ```
/// use curvetess::scene::quote_user;
/// assert_eq!(quote_user("a\0b"), "a\\0b");
/// assert_eq!(quote_user(&"x".repeat(100)).chars().count(), 61);
/// ```
pub fn quote_user(text: &str) -> String {
    match text.char_indices().nth(QUOTE_CHARS) {
        Some((cut, _)) => escape_controls(&text[..cut]) + "…",
        None => escape_controls(text),
    }
}

/// `text` with its control characters escaped.
fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

/// A parser message with every `quoted` stretch (user text: a kind, a field name) shortened
/// and escaped by [`quote_user`], and control characters escaped elsewhere.
fn quote_message(message: &str) -> String {
    message
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            if i % 2 == 1 {
                quote_user(part)
            } else {
                escape_controls(part)
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

/// serde_path_to_error's path, with its placeholders for "not known yet" dropped.
fn readable_path(path: String) -> String {
    let path = path
        .split('.')
        .map(quote_user)
        .collect::<Vec<_>>()
        .join(".");
    let mut p = path.as_str();
    while let Some(stripped) = p.strip_suffix(".?") {
        p = stripped;
    }
    if p.is_empty() || p == "." || p == "?" {
        "scene".into()
    } else {
        p.into()
    }
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scene-wide sample count, if the file gives one.
    pub samples: Option<u32>,
    /// The curves in file order (none when the scene has only shapes).
    pub curves: Vec<SceneCurve>,
    /// The filled and stroked shapes in painting order, validated by
    /// [`crate::path::validate_shapes`]'s rules.
    pub shapes: Vec<Shape>,
    /// The region of the shapes' plane that a picture shows, `[x, y, width, height]`, if
    /// the file gives one (see [`Scene::shape_scene`]).
    pub view_box: Option<[f64; 4]>,
}

/// One validated curve with its own sample count, if the file gives one.
#[derive(Clone, Debug)]
pub struct SceneCurve {
    /// The curve.
    pub curve: Curve,
    /// Its `samples` field.
    pub samples: Option<u32>,
}

/// Why a scene could not be loaded.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid JSON, or not of the scene's shape (wrong type, unknown field or kind,
    /// a number that overflows f64). `path` is like `curves[2].knots[4]`.
    #[error("{path}: {message}")]
    Json {
        /// Where the error is, like `curves[2].knots[4]` (`scene` for the file as a whole).
        path: String,
        /// The parser's message.
        message: String,
    },
    /// `curves` and `shapes` are both absent or empty.
    #[error("curves: the scene has no curves and no shapes")]
    NoCurves,
    /// Tessellating shapes that have no segment and no curves besides.
    #[error("shapes: no shape has a segment to tessellate")]
    NoSegments,
    /// The top-level `samples` is invalid.
    #[error("{0}")]
    Samples(CurveError),
    /// A shape breaks a validation rule (the error names the shape, subpath and segment).
    #[error("{0}")]
    Shape(ShapeError),
    /// A clip, group or mask breaks a validation rule (the error names it, and the part,
    /// shape, subpath and segment inside it).
    #[error("{0}")]
    Listed(ListedError),
    /// The `view_box` is not a box.
    #[error("{0}")]
    ViewBox(String),
    /// A curve breaks a validation rule.
    #[error("curves[{index}]{}: {source}", kind.map(|k| format!(" ({k})")).unwrap_or_default())]
    Curve {
        /// Index of the curve in the file (`curves[index]`).
        index: usize,
        /// The curve's kind, if it has one.
        kind: Option<CurveKind>,
        /// The rule it breaks.
        source: CurveError,
    },
}

impl SceneError {
    /// True for errors in the input itself (as opposed to I/O): the CLI exits with 2.
    pub fn is_invalid_input(&self) -> bool {
        !matches!(self, SceneError::Io { .. })
    }
}

/// Shapes mapped onto the page, with their clips and their groups' masks: those that
/// shared a clip or a group share its mapped copy.
struct OntoPage {
    to_page: Transform,
    clips: Vec<(Arc<Clip>, Arc<Clip>)>,
    groups: Vec<(Arc<Group>, Arc<Group>)>,
}

impl OntoPage {
    fn shape(&mut self, shape: &Shape) -> Shape {
        Shape {
            transform: self.to_page.then_after(&shape.transform),
            clip: shape.clip.as_ref().map(|clip| self.clip(clip)),
            group: shape.group.as_ref().map(|group| self.group(group)),
            ..shape.clone()
        }
    }

    fn clip(&mut self, clip: &Arc<Clip>) -> Arc<Clip> {
        if let Some((_, copy)) = self.clips.iter().find(|(c, _)| Arc::ptr_eq(c, clip)) {
            return copy.clone();
        }
        let copy = Arc::new(clip.mapped(&self.to_page));
        self.clips.push((clip.clone(), copy.clone()));
        copy
    }

    fn group(&mut self, group: &Arc<Group>) -> Arc<Group> {
        if let Some((_, copy)) = self.groups.iter().find(|(g, _)| Arc::ptr_eq(g, group)) {
            return copy.clone();
        }
        let copy = Arc::new(Group {
            opacity: group.opacity,
            within: group.within.as_ref().map(|w| self.group(w)),
            mask: group.mask.as_ref().map(|m| self.mask(m)),
        });
        self.groups.push((group.clone(), copy.clone()));
        copy
    }

    fn mask(&mut self, mask: &Mask) -> Arc<Mask> {
        Arc::new(Mask {
            shapes: mask.shapes.iter().map(|s| self.shape(s)).collect(),
            kind: mask.kind,
            within: mask.within.as_ref().map(|w| self.mask(w)),
        })
    }
}

impl Scene {
    /// Parses and validates a scene.
    ///
    /// ```
    /// let s = curvetess::Scene::from_json(r#"{"curves": [{"kind": "bezier", "points": [[0,0],[1,1]]}]}"#).unwrap();
    /// assert_eq!(s.curves.len(), 1);
    /// let e = curvetess::Scene::from_json(r#"{"curves": [{"kind": "bezier", "points": [[0,0],[1,1,2]]}]}"#).unwrap_err();
    /// assert!(e.to_string().starts_with("curves[0] (bezier): points[1] has 3 coordinates"));
    /// ```
    pub fn from_json(text: &str) -> Result<Scene, SceneError> {
        let json_error = |path: String, e: serde_json::Error| SceneError::Json {
            path: readable_path(path),
            message: quote_message(&e.to_string()),
        };
        // A UTF-8 byte-order mark, as some editors write, is not part of the JSON.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut de = serde_json::Deserializer::from_str(text);
        let ObjectOnly(raw): ObjectOnly<RawScene> = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| {
                let path = e.path().to_string();
                json_error(path, e.into_inner())
            })?;
        // Nothing but white space may follow the scene.
        de.end().map_err(|e| json_error(String::new(), e))?;
        Scene::from_raw(raw)
    }

    /// Validates a scene given as a JSON value (built by a program rather than parsed from
    /// text: the Python package's dicts and lists), with the errors of
    /// [`Scene::from_json`].
    ///
    /// ```
    /// let v = serde_json::json!({"curves": [{"kind": "bezier", "points": [[0, 0], [1, "a"]]}]});
    /// let e = curvetess::Scene::from_value(v).unwrap_err();
    /// assert_eq!(e.to_string(), r#"curves[0].points[1][1]: invalid type: string "a", expected f64"#);
    /// ```
    pub fn from_value(value: serde_json::Value) -> Result<Scene, SceneError> {
        let ObjectOnly(raw): ObjectOnly<RawScene> = serde_path_to_error::deserialize(value)
            .map_err(|e| SceneError::Json {
                path: readable_path(e.path().to_string()),
                message: quote_message(&e.into_inner().to_string()),
            })?;
        Scene::from_raw(raw)
    }

    /// Validates a scene read into its raw form: the curves, then the shapes.
    fn from_raw(raw: RawScene) -> Result<Scene, SceneError> {
        let specs = raw.curves.unwrap_or_default();
        let (samples, curves) =
            Scene::checked_curves(raw.samples, specs.into_iter().map(|ObjectOnly(spec)| spec))?;
        let clips = shapes::clips(raw.clips.unwrap_or_default()).map_err(SceneError::Listed)?;
        let masks =
            shapes::masks(raw.masks.unwrap_or_default(), &clips).map_err(SceneError::Listed)?;
        let groups =
            shapes::groups(raw.groups.unwrap_or_default(), &masks).map_err(SceneError::Listed)?;
        let listed = shapes::Listed {
            clips: &clips,
            groups: &groups,
        };
        let shapes =
            shapes::shapes(raw.shapes.unwrap_or_default(), listed).map_err(SceneError::Shape)?;
        let view_box = raw
            .view_box
            .map(shapes::view_box)
            .transpose()
            .map_err(SceneError::ViewBox)?;
        if curves.is_empty() && shapes.is_empty() {
            return Err(SceneError::NoCurves);
        }
        Ok(Scene {
            samples,
            curves,
            shapes,
            view_box,
        })
    }

    /// Validates a scene given as its fields, already read (the scene-wide `samples` and
    /// the curves' specs), with the errors of [`Scene::from_json`].
    ///
    /// ```
    /// use curvetess::{CurveSpec, CurveKind, Scene};
    /// let spec = CurveSpec { kind: Some(CurveKind::Bezier), points: Some(vec![vec![0.0, 0.0]]), ..Default::default() };
    /// let e = Scene::from_specs(None, [spec]).unwrap_err();
    /// assert!(e.to_string().starts_with("curves[0] (bezier): "), "{e}");
    /// ```
    pub fn from_specs(
        samples: Option<f64>,
        specs: impl IntoIterator<Item = CurveSpec>,
    ) -> Result<Scene, SceneError> {
        let (samples, curves) = Scene::checked_curves(samples, specs)?;
        if curves.is_empty() {
            return Err(SceneError::NoCurves);
        }
        Ok(Scene {
            samples,
            curves,
            shapes: Vec::new(),
            view_box: None,
        })
    }

    /// The scene-wide sample count and the curves, each validated.
    fn checked_curves(
        samples: Option<f64>,
        specs: impl IntoIterator<Item = CurveSpec>,
    ) -> Result<(Option<u32>, Vec<SceneCurve>), SceneError> {
        let samples = samples
            .map(validate::samples)
            .transpose()
            .map_err(SceneError::Samples)?;
        // Each curve on its own, on every core; the first refusal in scene order wins.
        use rayon::prelude::*;
        let specs: Vec<CurveSpec> = specs.into_iter().collect();
        let checked: Vec<Result<SceneCurve, SceneError>> = specs
            .par_iter()
            .with_min_len(256)
            .enumerate()
            .map(|(index, spec)| {
                let err = |source| SceneError::Curve {
                    index,
                    kind: spec.kind,
                    source,
                };
                let curve = Curve::new(spec).map_err(err)?;
                let samples = spec
                    .samples
                    .map(validate::samples)
                    .transpose()
                    .map_err(err)?;
                Ok(SceneCurve { curve, samples })
            })
            .collect();
        let curves = checked
            .into_iter()
            .collect::<Result<Vec<_>, SceneError>>()?;
        Ok((samples, curves))
    }

    /// The view box of the shapes: the file's `view_box`, else the bounds of every
    /// shape with room for its stroke.
    pub fn shape_view_box(&self) -> [f64; 4] {
        self.view_box
            .unwrap_or_else(|| shapes::bounding_view_box(&self.shapes))
    }

    /// The shapes on a page that is their view box ([`Scene::shape_view_box`]), its
    /// corner at the origin, as the renderer draws them (`None` without shapes). Like an
    /// SVG whose viewBox has no `width` and `height`, the page is as many pixels as the
    /// box has units unless a picture size is asked for; [`ShapeScene::fit`] fits it.
    ///
    /// ```
    /// let s = curvetess::Scene::from_json(r##"{"view_box": [-1, -1, 2, 2], "shapes": [
    ///     {"fill": {"paint": "#ff0000"}, "subpaths": [{"start": [-1, 0], "segments": [
    ///         {"kind": "arc", "radii": [1, 1], "to": [1, 0]},
    ///         {"kind": "arc", "radii": [1, 1], "to": [-1, 0]}], "closed": true}]}]}"##).unwrap();
    /// let page = s.shape_scene().unwrap();
    /// assert_eq!(page.size, [2.0, 2.0]);
    /// // The file's (-1, 0) is the page's (0, 1).
    /// assert_eq!(page.shapes[0].transform.apply([-1.0, 0.0]), [0.0, 1.0]);
    /// ```
    pub fn shape_scene(&self) -> Option<ShapeScene> {
        if self.shapes.is_empty() {
            return None;
        }
        let [x, y, width, height] = self.shape_view_box();
        let to_page = Transform::scale_translate(1.0, 1.0, -x, -y);
        let mut onto_page = OntoPage {
            to_page,
            clips: Vec::new(),
            groups: Vec::new(),
        };
        let shapes = self
            .shapes
            .iter()
            .map(|shape| onto_page.shape(shape))
            .collect();
        Some(ShapeScene {
            shapes,
            size: [width, height],
            skipped: Vec::new(),
        })
    }

    /// The curves, then one curve per shape segment (in the file's coordinates, each
    /// shape's transform applied, closed subpaths with their closing line): what
    /// `curvetess tessellate` samples for a scene with shapes. The shape curves take the
    /// scene's sample count.
    pub fn with_shape_curves(mut self) -> Result<Scene, SceneError> {
        if self.shapes.is_empty() {
            return Ok(self);
        }
        let segments = crate::path::shape_curves(&self.shapes).map_err(SceneError::Shape)?;
        self.shapes.clear();
        self.curves.extend(segments);
        self.view_box = None;
        if self.curves.is_empty() {
            return Err(SceneError::NoSegments);
        }
        Ok(self)
    }

    /// Reads and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Scene::from_json(&text)
    }

    /// The embedded default scene ([`DEFAULT_SCENE_JSON`]).
    pub fn default_scene() -> Scene {
        Scene::from_json(DEFAULT_SCENE_JSON)
            .expect("the embedded default scene is valid (checked by a test)")
    }

    /// Sample count of every curve. Precedence: the curve's own `samples`, then
    /// `override_samples` (the CLI's `--samples`), then the scene's `samples`, then
    /// [`DEFAULT_SAMPLES`].
    pub fn sample_counts(&self, override_samples: Option<u32>) -> Vec<u32> {
        let fallback = override_samples.or(self.samples).unwrap_or(DEFAULT_SAMPLES);
        self.curves
            .iter()
            .map(|c| c.samples.unwrap_or(fallback))
            .collect()
    }

    /// The curves without their sample counts.
    pub fn curve_list(&self) -> Vec<Curve> {
        self.curves.iter().map(|c| c.curve.clone()).collect()
    }

    /// The curves without their sample counts, moved out of the scene.
    pub fn into_curve_list(self) -> Vec<Curve> {
        self.curves.into_iter().map(|c| c.curve).collect()
    }
}
