//! The `curvetess` binary end to end, in temporary directories: output round trips
//! (.json, .npy, .npz, .svg) checked against the library's evaluation, and failures
//! (exit codes, the one-line message, no partial or temporary files left behind).

use curvetess::tessellate::uniform_param;
use curvetess::{CurveKind, Scene};
use glam::DVec3;
use serde_json::Value;
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_curvetess");
const SCENE_3D: &str = include_str!("data/every_kind_3d.json");

/// Runs the binary. `tessellate` runs on the f64 cpu reference unless the arguments name a
/// backend: these tests pin the reference's output to 1e-15; the gpu backend's CLI
/// behaviour has its own tests below.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    let mut args: Vec<&str> = args.to_vec();
    if args.first() == Some(&"tessellate") && !args.contains(&"--backend") {
        args.splice(1..1, ["--backend", "cpu"]);
    }
    Command::new(BIN)
        .args(&args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts success with nothing on stderr.
fn ok(dir: &Path, args: &[&str]) -> Output {
    let out = run_in(dir, args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?} failed: {}",
        stderr(&out)
    );
    assert!(out.stderr.is_empty(), "{args:?}: {}", stderr(&out));
    out
}

/// Asserts the exit code and exactly one stderr line starting with "error: "; returns it.
fn fails(dir: &Path, args: &[&str], code: i32) -> String {
    let out = run_in(dir, args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?} printed to stdout");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line on stderr: {err:?}");
    assert!(err.ends_with('\n'));
    assert!(lines[0].starts_with("error: "), "{args:?}: {err:?}");
    lines[0].to_string()
}

/// The names in a directory, sorted (hidden files included).
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn names(list: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = list.iter().map(|s| s.to_string()).collect();
    v.sort();
    v
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn write_scene(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("scene.json");
    fs::write(&path, text).unwrap();
    path
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&fs::read(path).unwrap()).unwrap()
}

/// `|a − b| ≤ rel · max(|a|, |b|)` in the max norm.
fn close(a: DVec3, b: DVec3, rel: f64) -> bool {
    (a - b).abs().max_element() <= rel * a.abs().max_element().max(b.abs().max_element())
}

fn vec_of(v: &Value, dim: usize) -> DVec3 {
    let a = v.as_array().expect("a point is a list");
    assert_eq!(a.len(), dim, "point {v} is not {dim}D");
    let c = |i: usize| a.get(i).map_or(0.0, |x| x.as_f64().unwrap());
    DVec3::new(c(0), c(1), c(2))
}

/// A tessellation as read back from the JSON output.
struct Curves {
    params: Vec<Vec<f64>>,
    points: Vec<Vec<DVec3>>,
    d1: Option<Vec<Vec<DVec3>>>,
    d2: Option<Vec<Vec<DVec3>>>,
}

/// Checks the JSON output against the scene loaded through the library: one entry per
/// curve in order, `counts[i]` uniform params on the curve's domain, points in the curve's
/// dimension equal to `Curve::eval` to 1e-15 relative, derivatives present as requested
/// and equal to `Curve::eval_derivs`.
fn check_json(json: &Value, scene: &Scene, counts: &[usize], derivatives: u8) -> Curves {
    let entries = json["curves"].as_array().expect("curves list");
    assert_eq!(
        json.as_object().unwrap().len(),
        1,
        "only `curves` at the top"
    );
    assert_eq!(entries.len(), scene.curves.len());
    assert_eq!(counts.len(), scene.curves.len());
    let mut out = Curves {
        params: vec![],
        points: vec![],
        d1: (derivatives >= 1).then(Vec::new),
        d2: (derivatives >= 2).then(Vec::new),
    };
    for (i, (entry, sc)) in entries.iter().zip(&scene.curves).enumerate() {
        let curve = &sc.curve;
        let dim = curve.dim();
        let obj = entry.as_object().unwrap();
        let expected_keys = 2 + usize::from(derivatives >= 1) + usize::from(derivatives >= 2);
        assert_eq!(obj.len(), expected_keys, "curve {i}: keys {:?}", obj.keys());
        assert_eq!(obj.contains_key("d1"), derivatives >= 1, "curve {i}");
        assert_eq!(obj.contains_key("d2"), derivatives >= 2, "curve {i}");
        let params: Vec<f64> = entry["params"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_f64().unwrap())
            .collect();
        let n = counts[i];
        assert_eq!(params.len(), n, "curve {i} ({})", curve.kind());
        let (a, b) = curve.domain();
        for (k, &t) in params.iter().enumerate() {
            assert_eq!(t, uniform_param(a, b, k, n), "curve {i} param {k}");
        }
        assert_eq!(params[0], a);
        assert_eq!(params[n - 1], b);
        let points: Vec<DVec3> = entry["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| vec_of(p, dim))
            .collect();
        assert_eq!(points.len(), n);
        for (k, (&t, &p)) in params.iter().zip(&points).enumerate() {
            let expected = curve.eval(t);
            assert!(
                close(p, expected, 1e-15),
                "curve {i} ({}) vertex {k} at t = {t}: {p} vs eval {expected}",
                curve.kind()
            );
            if dim == 2 {
                assert_eq!(expected.z, 0.0);
            }
        }
        let derivs = |key: &str| -> Vec<DVec3> {
            let list: Vec<DVec3> = entry[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| vec_of(p, dim))
                .collect();
            assert_eq!(list.len(), n, "curve {i} {key}");
            list
        };
        if derivatives >= 1 {
            let d1 = derivs("d1");
            for (&t, &d) in params.iter().zip(&d1) {
                let e = curve.eval_derivs(t).d1;
                assert!(close(d, e, 1e-12), "curve {i} d1 at {t}: {d} vs {e}");
            }
            out.d1.as_mut().unwrap().push(d1);
        }
        if derivatives >= 2 {
            let d2 = derivs("d2");
            for (&t, &d) in params.iter().zip(&d2) {
                let e = curve.eval_derivs(t).d2;
                assert!(close(d, e, 1e-12), "curve {i} d2 at {t}: {d} vs {e}");
            }
            out.d2.as_mut().unwrap().push(d2);
        }
        out.params.push(params);
        out.points.push(points);
    }
    out
}

// ---- .npy parsing -------------------------------------------------------------------

/// A parsed `.npy` array: dtype string, shape and raw little-endian data.
struct Npy {
    descr: String,
    shape: Vec<usize>,
    data: Vec<u8>,
}

impl Npy {
    fn parse(bytes: &[u8]) -> Npy {
        assert!(bytes.len() >= 10, "too short for .npy");
        assert_eq!(&bytes[..6], b"\x93NUMPY", "magic");
        let major = bytes[6];
        let (header_len, start) = match major {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 => (
                u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
                12,
            ),
            v => panic!("unknown .npy version {v}"),
        };
        let data_start = start + header_len;
        assert_eq!(data_start % 16, 0, "data is not aligned");
        let header = std::str::from_utf8(&bytes[start..data_start]).unwrap();
        assert!(header.ends_with('\n'), "header {header:?}");
        let header = header.trim_end();
        assert!(header.starts_with('{') && header.ends_with('}'), "{header}");
        assert!(header.contains("'fortran_order': False"), "{header}");
        let field = |key: &str| -> &str {
            let at = header
                .find(key)
                .unwrap_or_else(|| panic!("no {key}: {header}"));
            &header[at + key.len()..]
        };
        let descr = field("'descr': '");
        let descr = descr[..descr.find('\'').unwrap()].to_string();
        let shape = field("'shape': (");
        let shape: Vec<usize> = shape[..shape.find(')').unwrap()]
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        let data = bytes[data_start..].to_vec();
        Npy { descr, shape, data }
    }

    fn len(&self) -> usize {
        self.shape.iter().product()
    }

    fn f64s(&self) -> Vec<f64> {
        assert_eq!(self.descr, "<f8");
        assert_eq!(
            self.data.len(),
            8 * self.len(),
            "data size for {:?}",
            self.shape
        );
        self.data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    fn f32s(&self) -> Vec<f32> {
        assert_eq!(self.descr, "<f4");
        assert_eq!(self.data.len(), 4 * self.len(), "data size");
        self.data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    fn i64s(&self) -> Vec<i64> {
        assert_eq!(self.descr, "<i8");
        assert_eq!(
            self.data.len(),
            8 * self.len(),
            "data size for {:?}",
            self.shape
        );
        self.data
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
}

fn flatten(per_curve: &[Vec<DVec3>]) -> Vec<f64> {
    per_curve
        .iter()
        .flatten()
        .flat_map(|p| p.to_array())
        .collect()
}

// ---- round trips --------------------------------------------------------------------

#[test]
fn default_scene_is_printed_verbatim() {
    let dir = tempdir();
    let out = ok(dir.path(), &["default-scene"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, curvetess::scene::DEFAULT_SCENE_JSON);
    let scene = Scene::from_json(&text).unwrap();
    let kinds: Vec<CurveKind> = scene.curves.iter().map(|c| c.curve.kind()).collect();
    assert_eq!(kinds, CurveKind::ALL);
}

#[test]
fn default_scene_round_trips_through_json() {
    let dir = tempdir();
    let d = dir.path();
    let printed = ok(d, &["default-scene"]).stdout;
    fs::write(d.join("scene.json"), &printed).unwrap();
    ok(
        d,
        &[
            "tessellate",
            "scene.json",
            "-o",
            "out.json",
            "--derivatives",
            "2",
        ],
    );
    assert_eq!(listing(d), names(&["scene.json", "out.json"]));

    let scene = Scene::default_scene();
    assert!(scene.curves.iter().all(|c| c.curve.dim() == 2));
    // 64 from the scene's top-level samples, 129 from the nurbs curve's own.
    let counts: Vec<usize> = scene
        .curves
        .iter()
        .map(|c| {
            if c.curve.kind() == CurveKind::Nurbs {
                129
            } else {
                64
            }
        })
        .collect();
    check_json(&read_json(&d.join("out.json")), &scene, &counts, 2);

    // --default-scene gives the same bytes.
    ok(
        d,
        &[
            "tessellate",
            "--default-scene",
            "-o",
            "embedded.json",
            "--derivatives",
            "2",
        ],
    );
    assert_eq!(
        fs::read(d.join("out.json")).unwrap(),
        fs::read(d.join("embedded.json")).unwrap()
    );
    assert_eq!(
        listing(d),
        names(&["scene.json", "out.json", "embedded.json"])
    );
}

#[test]
fn every_kind_in_3d_round_trips() {
    let dir = tempdir();
    let d = dir.path();
    let path = write_scene(d, SCENE_3D);
    let scene = Scene::from_file(&path).unwrap();
    let kinds: Vec<CurveKind> = scene.curves.iter().map(|c| c.curve.kind()).collect();
    assert_eq!(kinds, CurveKind::ALL);
    assert!(scene.curves.iter().all(|c| c.curve.dim() == 3));
    // The nurbs curve has its own samples (9); the others take the scene's 17, or 5 with
    // --samples 5.
    let counts = |fallback: usize| -> Vec<usize> {
        scene
            .curves
            .iter()
            .map(|c| {
                if c.curve.kind() == CurveKind::Nurbs {
                    9
                } else {
                    fallback
                }
            })
            .collect()
    };

    for derivatives in ["0", "1", "2"] {
        let name = format!("d{derivatives}.json");
        ok(
            d,
            &[
                "tessellate",
                "scene.json",
                "-o",
                &name,
                "--derivatives",
                derivatives,
            ],
        );
        check_json(
            &read_json(&d.join(&name)),
            &scene,
            &counts(17),
            derivatives.parse().unwrap(),
        );
    }
    ok(
        d,
        &[
            "tessellate",
            "scene.json",
            "-o",
            "s5.json",
            "--samples",
            "5",
            "--derivatives",
            "1",
        ],
    );
    check_json(&read_json(&d.join("s5.json")), &scene, &counts(5), 1);
    assert_eq!(
        listing(d),
        names(&["scene.json", "d0.json", "d1.json", "d2.json", "s5.json"])
    );
}

/// The `.npy` matrix row by row against the JSON output of the same run settings.
fn check_npy_against_json(npy: &Npy, json: &Curves, dims: &[usize], derivatives: u8) {
    let cols = 5 + 3 * derivatives as usize;
    let vertices: usize = json.params.iter().map(Vec::len).sum();
    assert_eq!(npy.shape, vec![vertices, cols]);
    let values = npy.f64s();
    let mut rows = values.chunks_exact(cols);
    for (c, params) in json.params.iter().enumerate() {
        for (k, &t) in params.iter().enumerate() {
            let row = rows.next().unwrap();
            assert_eq!(row[0], c as f64, "curve column");
            assert_eq!(row[1], t, "curve {c} vertex {k}: t");
            let p = DVec3::from_slice(&row[2..5]);
            assert_eq!(p, json.points[c][k], "curve {c} vertex {k}: point");
            if dims[c] == 2 {
                assert_eq!(row[4], 0.0);
            }
            if let Some(d1) = &json.d1 {
                assert_eq!(DVec3::from_slice(&row[5..8]), d1[c][k], "curve {c} d1");
            }
            if let Some(d2) = &json.d2 {
                assert_eq!(DVec3::from_slice(&row[8..11]), d2[c][k], "curve {c} d2");
            }
        }
    }
    assert!(rows.next().is_none());
}

#[test]
fn npy_matches_json() {
    for (scene_text, derivatives) in [
        (curvetess::scene::DEFAULT_SCENE_JSON, "2"),
        (SCENE_3D, "1"),
        (SCENE_3D, "0"),
    ] {
        let dir = tempdir();
        let d = dir.path();
        let path = write_scene(d, scene_text);
        let scene = Scene::from_file(&path).unwrap();
        let args = |out: &'static str| {
            vec![
                "tessellate",
                "scene.json",
                "-o",
                out,
                "--derivatives",
                derivatives,
                "--samples",
                "7",
            ]
        };
        ok(d, &args("out.json"));
        ok(d, &args("out.npy"));
        assert_eq!(listing(d), names(&["scene.json", "out.json", "out.npy"]));
        let counts = scene.sample_counts(Some(7));
        let counts: Vec<usize> = counts.iter().map(|&c| c as usize).collect();
        let der: u8 = derivatives.parse().unwrap();
        let json = check_json(&read_json(&d.join("out.json")), &scene, &counts, der);
        let npy = Npy::parse(&fs::read(d.join("out.npy")).unwrap());
        let dims: Vec<usize> = scene.curves.iter().map(|c| c.curve.dim()).collect();
        check_npy_against_json(&npy, &json, &dims, der);
    }
}

fn npz_entry(archive: &mut zip::ZipArchive<fs::File>, name: &str) -> Npy {
    let mut entry = archive
        .by_name(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).unwrap();
    Npy::parse(&bytes)
}

#[test]
fn npz_matches_json() {
    for (scene_text, derivatives) in [
        (curvetess::scene::DEFAULT_SCENE_JSON, 2u8),
        (SCENE_3D, 0),
        (SCENE_3D, 1),
    ] {
        let dir = tempdir();
        let d = dir.path();
        let path = write_scene(d, scene_text);
        let scene = Scene::from_file(&path).unwrap();
        let der = derivatives.to_string();
        for out in ["out.json", "out.npz"] {
            ok(
                d,
                &["tessellate", "scene.json", "-o", out, "--derivatives", &der],
            );
        }
        assert_eq!(listing(d), names(&["scene.json", "out.json", "out.npz"]));
        let counts: Vec<usize> = scene
            .sample_counts(None)
            .iter()
            .map(|&c| c as usize)
            .collect();
        let json = check_json(
            &read_json(&d.join("out.json")),
            &scene,
            &counts,
            derivatives,
        );

        let mut archive = zip::ZipArchive::new(fs::File::open(d.join("out.npz")).unwrap()).unwrap();
        let mut entry_names: Vec<String> = archive
            .file_names()
            .map(|n| n.unwrap().into_owned())
            .collect();
        entry_names.sort();
        let mut expected = vec![
            "params.npy",
            "points.npy",
            "curve_first.npy",
            "curve_count.npy",
            "curve_dim.npy",
        ];
        if derivatives >= 1 {
            expected.push("d1.npy");
        }
        if derivatives >= 2 {
            expected.push("d2.npy");
        }
        assert_eq!(entry_names, names(&expected));

        let v: usize = counts.iter().sum();
        let c = counts.len();
        let params = npz_entry(&mut archive, "params.npy");
        assert_eq!(params.shape, vec![v]);
        assert_eq!(params.f64s(), json.params.concat());
        let points = npz_entry(&mut archive, "points.npy");
        assert_eq!(points.shape, vec![v, 3]);
        assert_eq!(points.f64s(), flatten(&json.points));
        if let Some(d1) = &json.d1 {
            let npy = npz_entry(&mut archive, "d1.npy");
            assert_eq!(npy.shape, vec![v, 3]);
            assert_eq!(npy.f64s(), flatten(d1));
        }
        if let Some(d2) = &json.d2 {
            let npy = npz_entry(&mut archive, "d2.npy");
            assert_eq!(npy.shape, vec![v, 3]);
            assert_eq!(npy.f64s(), flatten(d2));
        }
        let first = npz_entry(&mut archive, "curve_first.npy");
        let count = npz_entry(&mut archive, "curve_count.npy");
        let dim = npz_entry(&mut archive, "curve_dim.npy");
        for a in [&first, &count, &dim] {
            assert_eq!(a.shape, vec![c]);
        }
        let expected_first: Vec<i64> = counts
            .iter()
            .scan(0i64, |acc, &n| {
                let f = *acc;
                *acc += n as i64;
                Some(f)
            })
            .collect();
        assert_eq!(first.i64s(), expected_first);
        assert_eq!(
            count.i64s(),
            counts.iter().map(|&n| n as i64).collect::<Vec<_>>()
        );
        assert_eq!(
            dim.i64s(),
            scene
                .curves
                .iter()
                .map(|c| c.curve.dim() as i64)
                .collect::<Vec<_>>()
        );
    }
}

#[test]
fn svg_output() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(d, SCENE_3D);
    ok(d, &["tessellate", "--default-scene", "-o", "default.svg"]);
    ok(d, &["tessellate", "scene.json", "-o", "three_d.SVG"]);
    assert_eq!(
        listing(d),
        names(&["scene.json", "default.svg", "three_d.SVG"])
    );
    for (file, curves) in [("default.svg", 8), ("three_d.SVG", 8)] {
        let text = fs::read_to_string(d.join(file)).unwrap();
        assert!(text.starts_with("<svg"), "{file}: {}", &text[..40]);
        assert!(text.trim_end().ends_with("</svg>"), "{file}");
        assert_eq!(text.matches("<polyline").count(), curves, "{file}");
    }
}

// ---- failures -----------------------------------------------------------------------

const BEZIER: &str = r#"{"kind": "bezier", "points": [[0, 0], [1, 1]]}"#;

/// A malformed scene, and what its one-line message must contain.
struct Bad {
    name: &'static str,
    scene: String,
    contains: &'static [&'static str],
}

fn bad_scenes() -> Vec<Bad> {
    vec![
        Bad {
            name: "syntax error",
            scene: format!(
                "{{\"curves\": [\n  {BEZIER},\n  {{\"kind\": \"bezier\", \"points\": [[0, 0] [1, 1]]}}\n]}}\n"
            ),
            contains: &["curves[1]", "points", "line 3"],
        },
        Bad {
            name: "truncated file",
            scene: format!(
                "{{\"curves\": [\n  {BEZIER},\n  {{\"kind\": \"bspline\", \"knots\": [0, 0,"
            ),
            contains: &["curves[1]", "knots", "EOF"],
        },
        Bad {
            name: "decreasing knots",
            scene: format!(
                r#"{{"curves": [{BEZIER}, {{"kind": "bspline", "degree": 1, "knots": [0, 0, 0.7, 0.5, 1], "points": [[0, 0], [1, 1], [2, 0]]}}]}}"#
            ),
            contains: &["curves[1] (bspline)", "knots[3] = 0.5", "knots[2] = 0.7"],
        },
        Bad {
            name: "knot count",
            scene: format!(
                r#"{{"curves": [{BEZIER}, {{"kind": "nurbs", "degree": 1, "knots": [0, 0, 1], "points": [[0, 0], [1, 1]], "weights": [1, 1]}}]}}"#
            ),
            contains: &["curves[1] (nurbs)", "`knots` has 3 entries"],
        },
        Bad {
            name: "1e400",
            scene: format!(
                r#"{{"curves": [{BEZIER}, {{"kind": "bspline", "degree": 1, "knots": [0, 0, 0.5, 1, 1e400], "points": [[0, 0], [1, 1], [2, 0]]}}]}}"#
            ),
            contains: &["curves[1].knots[4]", "number out of range"],
        },
        Bad {
            name: "unknown kind",
            scene: format!(
                r#"{{"curves": [{BEZIER}, {{"kind": "spline", "points": [[0, 0], [1, 1]]}}]}}"#
            ),
            contains: &["curves[1].kind", "kind `spline` is unknown"],
        },
        Bad {
            name: "no curves",
            scene: "{}".into(),
            contains: &["curves", "no curves"],
        },
        Bad {
            // Valid input whose evaluation overflows: refused by the tessellator.
            name: "evaluation overflow",
            scene: format!(
                r#"{{"curves": [{BEZIER}, {{"kind": "lagrange", "params": [0, 1e-300], "points": [[0, 0], [1e150, 0]]}}]}}"#
            ),
            contains: &["curves[1]", "overflowed"],
        },
    ]
}

const EXTENSIONS: [&str; 4] = ["json", "npy", "npz", "svg"];

#[test]
fn malformed_scene_exits_2_and_writes_nothing() {
    for backend in ["cpu", "gpu", "cpu-parallel"] {
        for bad in bad_scenes() {
            for ext in EXTENSIONS {
                let dir = tempdir();
                let d = dir.path();
                write_scene(d, &bad.scene);
                let out = format!("out.{ext}");
                let line = fails(
                    d,
                    &["tessellate", "--backend", backend, "scene.json", "-o", &out],
                    2,
                );
                // The gpu refuses the overflow case earlier, when packing (its f32 parameters
                // collapse); the curve is named all the same.
                // So does cpu-parallel, which packs as the gpu does.
                let contains: &[&str] = if backend != "cpu" && bad.name == "evaluation overflow" {
                    &["curves[1]"]
                } else {
                    bad.contains
                };
                for needle in contains {
                    assert!(
                        line.contains(needle),
                        "{}: {line:?} lacks {needle:?}",
                        bad.name
                    );
                }
                assert_eq!(listing(d), names(&["scene.json"]), "{} .{ext}", bad.name);
            }
        }
    }
}

#[test]
fn malformed_scene_leaves_an_existing_output_untouched() {
    for bad in bad_scenes() {
        for ext in EXTENSIONS {
            let dir = tempdir();
            let d = dir.path();
            write_scene(d, &bad.scene);
            let out = format!("out.{ext}");
            let old = format!("old {ext} output of {}\n", bad.name);
            fs::write(d.join(&out), &old).unwrap();
            fails(d, &["tessellate", "scene.json", "-o", &out], 2);
            assert_eq!(fs::read_to_string(d.join(&out)).unwrap(), old);
            assert_eq!(
                listing(d),
                names(&["scene.json", &out]),
                "{} .{ext}",
                bad.name
            );
        }
    }
}

#[test]
fn output_into_another_directory_writes_nothing_on_failure() {
    let dir = tempdir();
    let d = dir.path();
    fs::create_dir(d.join("results")).unwrap();
    write_scene(
        d,
        r#"{"curves": [{"kind": "catmull_rom", "points": [[0, 0], [0, 0]]}]}"#,
    );
    let line = fails(d, &["tessellate", "scene.json", "-o", "results/out.npz"], 2);
    assert!(
        line.contains("curves[0] (catmull_rom)") && line.contains("coincide"),
        "{line}"
    );
    assert!(listing(&d.join("results")).is_empty());
    assert_eq!(listing(d), names(&["results", "scene.json"]));
}

#[test]
fn unknown_extension_exits_2_and_writes_nothing() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(d, SCENE_3D);
    for out in ["out.txt", "out", "out.json.bak"] {
        let line = fails(d, &["tessellate", "scene.json", "-o", out], 2);
        assert!(
            line.contains(out) && line.contains("unknown output format"),
            "{line}"
        );
        let line = fails(d, &["tessellate", "--default-scene", "-o", out], 2);
        assert!(line.contains("unknown output format"), "{line}");
    }
    assert_eq!(listing(d), names(&["scene.json"]));
}

#[test]
fn missing_scene_file_exits_1() {
    let dir = tempdir();
    let d = dir.path();
    let line = fails(d, &["tessellate", "nowhere.json", "-o", "out.json"], 1);
    assert!(line.contains("cannot read nowhere.json"), "{line}");
    assert!(listing(d).is_empty());
}

#[test]
fn missing_output_directory_exits_1() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(d, SCENE_3D);
    let line = fails(
        d,
        &["tessellate", "scene.json", "-o", "missing/out.json"],
        1,
    );
    assert!(line.contains("cannot write missing/out.json"), "{line}");
    assert_eq!(listing(d), names(&["scene.json"]));
}

#[test]
fn output_path_that_is_a_directory_exits_1_and_leaves_no_temporary_file() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(d, SCENE_3D);
    fs::create_dir(d.join("out.json")).unwrap();
    let line = fails(d, &["tessellate", "scene.json", "-o", "out.json"], 1);
    assert!(line.contains("cannot write out.json"), "{line}");
    assert_eq!(listing(d), names(&["out.json", "scene.json"]));
    assert!(listing(&d.join("out.json")).is_empty());
}

#[test]
fn auto_picks_cpu_parallel_and_says_so_and_needs_no_device() {
    let dir = tempdir();
    let d = dir.path();
    // No driver manifest: the Vulkan loader finds no device; auto does not need one.
    let no_device = |args: &[&str]| {
        Command::new(BIN)
            .current_dir(d)
            .env("VK_ICD_FILENAMES", d.join("none.json"))
            .env("VK_DRIVER_FILES", d.join("none.json"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = no_device(&[
        "tessellate",
        "--default-scene",
        "-o",
        "auto.json",
        "--verbose",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let said = stderr(&out);
    assert!(
        said.starts_with("backend: cpu-parallel on ") && said.contains(", f32 ("),
        "{said}"
    );
    assert_eq!(said.lines().count(), 1, "{said}");
    ok(
        d,
        &[
            "tessellate",
            "--backend",
            "cpu-parallel",
            "--default-scene",
            "-o",
            "chosen.json",
        ],
    );
    assert_eq!(
        read_json(&d.join("auto.json")),
        read_json(&d.join("chosen.json"))
    );
    // Adaptive: cpu-parallel in f64, silently without --verbose.
    let out = no_device(&[
        "tessellate",
        "--default-scene",
        "--tolerance",
        "1e-3",
        "-o",
        "a.json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
    // A named device that cannot be had is an error, never a fallback.
    let out = no_device(&[
        "tessellate",
        "--default-scene",
        "--device",
        "0",
        "-o",
        "n.json",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!d.join("n.json").exists());
}

/// Whether two JSON documents have the same shape and numbers within `rel` of each other.
fn close_json(a: &serde_json::Value, b: &serde_json::Value, rel: f64) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= rel * (1.0 + x.abs().max(y.abs()))
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| close_json(x, y, rel))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| close_json(v, w, rel)))
        }
        _ => a == b,
    }
}

#[test]
fn cpu_parallel_agrees_with_the_gpu_on_the_default_scene() {
    // Both evaluate the same packed batch with the same f32 operations (bit-identical on
    // lavapipe; a GPU that fuses multiply-adds may differ in the last bits).
    let dir = tempdir();
    let d = dir.path();
    for backend in ["gpu", "cpu-parallel"] {
        let out = format!("{backend}.json");
        ok(
            d,
            &[
                "tessellate",
                "--backend",
                backend,
                "--default-scene",
                "-o",
                &out,
                "--derivatives",
                "2",
            ],
        );
    }
    let (gpu, par) = (
        read_json(&d.join("gpu.json")),
        read_json(&d.join("cpu-parallel.json")),
    );
    assert!(close_json(&gpu, &par, 1e-5));
}

#[test]
fn precision_f32_exits_2() {
    let dir = tempdir();
    let d = dir.path();
    let line = fails(
        d,
        &[
            "tessellate",
            "--backend",
            "cpu",
            "--default-scene",
            "-o",
            "out.json",
            "--precision",
            "f32",
        ],
        2,
    );
    assert!(line.contains("--precision f32"), "{line}");
    assert!(listing(d).is_empty());
}

#[test]
fn samples_below_two_exit_2() {
    let dir = tempdir();
    let d = dir.path();
    for n in ["1", "0"] {
        let line = fails(
            d,
            &[
                "tessellate",
                "--default-scene",
                "-o",
                "out.json",
                "--samples",
                n,
            ],
            2,
        );
        assert!(line.contains(&format!("--samples {n}")), "{line}");
    }
    assert!(listing(d).is_empty());
}

#[test]
fn output_budget_exits_2_and_names_the_limit() {
    let dir = tempdir();
    let d = dir.path();
    let out_file = d.join("out.json");
    fs::write(&out_file, "old\n").unwrap();
    let line = fails(
        d,
        &[
            "tessellate",
            "--default-scene",
            "-o",
            "out.json",
            "--max-output-bytes",
            "100",
        ],
        2,
    );
    // 7 curves × 64 + 129 = 577 vertices of 32 bytes.
    assert_eq!(
        line,
        "error: the output would be 577 vertices (18464 bytes), more than the limit of 100 bytes"
    );
    assert_eq!(fs::read_to_string(&out_file).unwrap(), "old\n");
    assert_eq!(listing(d), names(&["out.json"]));
    // Exactly at the budget it succeeds.
    ok(
        d,
        &[
            "tessellate",
            "--default-scene",
            "-o",
            "out.json",
            "--max-output-bytes",
            "18464",
        ],
    );
    assert_ne!(fs::read_to_string(&out_file).unwrap(), "old\n");
    assert_eq!(listing(d), names(&["out.json"]));
}

#[test]
fn successful_run_replaces_an_existing_output() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(d, SCENE_3D);
    fs::write(d.join("out.json"), "old\n").unwrap();
    ok(d, &["tessellate", "scene.json", "-o", "out.json"]);
    let json = read_json(&d.join("out.json"));
    assert_eq!(json["curves"].as_array().unwrap().len(), 8);
    assert_eq!(listing(d), names(&["out.json", "scene.json"]));
}

#[cfg(unix)]
#[test]
fn output_files_get_the_permissions_of_any_new_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    // A file created the ordinary way shows what the umask allows.
    let reference = dir.path().join("reference");
    std::fs::write(&reference, b"").unwrap();
    let out = dir.path().join("a.json");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_curvetess"))
        .args(["tessellate", "--default-scene", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), mode(&reference));
}

#[test]
fn tolerance_gives_polylines_within_it_on_every_backend() {
    let scene = Scene::default_scene();
    for backend in ["cpu", "gpu", "cpu-parallel"] {
        let dir = tempdir();
        let d = dir.path();
        ok(
            d,
            &[
                "tessellate",
                "--backend",
                backend,
                "--default-scene",
                "--tolerance",
                "1e-3",
                "-o",
                "out.json",
            ],
        );
        let json = read_json(&d.join("out.json"));
        let curves = json["curves"].as_array().unwrap();
        assert_eq!(curves.len(), scene.curves.len());
        for (i, (entry, sc)) in curves.iter().zip(&scene.curves).enumerate() {
            let (params, points) = polyline(entry, 2);
            let dev = curvetess::adaptive::max_deviation(&sc.curve, &params, &points);
            assert!(dev <= 1e-3, "{backend} curves[{i}]: deviation {dev}");
            assert!(
                params.len() >= 2 && params.len() < 200,
                "{backend} curves[{i}]: {} vertices",
                params.len()
            );
        }
    }
}

/// The parameters and points of one curve's entry in a .json output.
fn polyline(entry: &Value, dim: usize) -> (Vec<f64>, Vec<DVec3>) {
    let params = entry["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let points = entry["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| vec_of(v, dim))
        .collect();
    (params, points)
}

/// Every segment of every curve of `json` within `px` pixels of the curve on the image of
/// `projection` (the curve sampled 65 times per segment).
fn check_pixel_deviation(
    json: &Value,
    curves: &[curvetess::Curve],
    projection: &curvetess::render::Projection,
    px: f64,
) {
    let entries = json["curves"].as_array().unwrap();
    assert_eq!(entries.len(), curves.len());
    let image = |p: DVec3| projection.to_pixels(p).unwrap().extend(0.0);
    for (i, (entry, c)) in entries.iter().zip(curves).enumerate() {
        let (params, points) = polyline(entry, c.dim());
        assert!(params.len() >= 2, "curves[{i}]");
        for j in 0..params.len() - 1 {
            let (a, b) = (image(points[j]), image(points[j + 1]));
            for k in 0..=64 {
                let t = params[j] + (params[j + 1] - params[j]) * k as f64 / 64.0;
                let d = curvetess::adaptive::distance_to_segment(image(c.eval(t)), a, b);
                assert!(d <= px * (1.0 + 1e-9), "curves[{i}] segment {j}: {d} px");
            }
        }
    }
}

/// `--tolerance-px` holds in pixels on the image: through the render command's camera for
/// a 3D scene of every kind, and through a `--view` whose aspect is far from the image's
/// (10× more pixels per unit in y than in x), where the tolerance must follow the larger
/// scale.
#[test]
fn pixel_tolerance_holds_on_the_image() {
    use curvetess::render::{Camera, Projection, ViewRect, scene_camera};
    let dir = tempdir();
    let d = dir.path();
    let path = write_scene(d, SCENE_3D);
    let curves = Scene::from_file(&path).unwrap().curve_list();
    let args = ["--tolerance-px", "0.5", "--image-size", "320x240"];
    let mut full = vec!["tessellate", "scene.json", "-o", "camera.json"];
    full.extend_from_slice(&args);
    ok(d, &full);
    let camera = scene_camera(&curves, &Camera::default(), 320, 240);
    check_pixel_deviation(&read_json(&d.join("camera.json")), &curves, &camera, 0.5);
    full.extend_from_slice(&["--camera", "150,-30"]);
    full[3] = "turned.json";
    ok(d, &full);
    let turned = Camera {
        azimuth_deg: 150.0,
        elevation_deg: -30.0,
        ..Camera::default()
    };
    let camera = scene_camera(&curves, &turned, 320, 240);
    check_pixel_deviation(&read_json(&d.join("turned.json")), &curves, &camera, 0.5);

    let default = Scene::default_scene().curve_list();
    ok(
        d,
        &[
            "tessellate",
            "--default-scene",
            "--tolerance-px",
            "0.5",
            "--view",
            "-20,-2,20,2",
            "--image-size",
            "100x100",
            "-o",
            "view.json",
        ],
    );
    let rect = ViewRect {
        xmin: -20.0,
        ymin: -2.0,
        xmax: 20.0,
        ymax: 2.0,
    };
    let view = Projection::view(&rect, 100, 100);
    check_pixel_deviation(&read_json(&d.join("view.json")), &default, &view, 0.5);
}

#[test]
fn bad_tolerances_exit_2_and_write_nothing() {
    for (args, needle) in [
        (&["--tolerance", "0"][..], "tolerance = 0"),
        (&["--tolerance=-1"][..], "tolerance = -1"),
        (
            &["--backend", "gpu", "--tolerance", "1e-12"][..],
            "the smallest that f32 guarantees at these coordinates",
        ),
        (
            &["--backend", "gpu", "--tolerance", "1e-12"][..],
            "(use --precision f64 or a larger tolerance)",
        ),
        // The f64 reference: advice that fits it.
        (
            &["--tolerance", "1e-30"][..],
            "the smallest that f64 guarantees",
        ),
        (&["--tolerance", "1e-30"][..], "(use a larger tolerance)"),
        (&["--tolerance-px", "1", "--view", "0,0,0,1"][..], "--view"),
        (&["--tolerance-px", "1"][..], "a 2D scene needs --view"),
        (
            &["--tolerance-px", "0", "--view", "0,0,1,1"][..],
            "--tolerance-px 0",
        ),
    ] {
        let dir = tempdir();
        let d = dir.path();
        let mut full = vec!["tessellate", "--default-scene", "-o", "out.json"];
        full.extend_from_slice(args);
        let line = fails(d, &full, 2);
        assert!(line.contains(needle), "{args:?}: {line}");
        assert!(listing(d).is_empty(), "{args:?}");
    }
}

/// A stroked curve whose corner lies on no grid of uniform samples is drawn with adaptive
/// samples, and `render` says so on stderr (exit 0).
#[test]
fn render_says_when_corners_made_it_sample_adaptively() {
    let dir = tempdir();
    let d = dir.path();
    write_scene(
        d,
        r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [0, 0, 0.371234567, 1, 1],
            "points": [[0, 0], [1, 1], [2, 0]]}]}"#,
    );
    let args = [
        "render",
        "scene.json",
        "--image-size",
        "120x80",
        "--join",
        "miter",
    ];
    let out = run_in(d, &[&args[..], &["--stroke", "8", "-o", "a.png"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("sampled adaptively") && stderr(&out).contains("curves[0]"),
        "{}",
        stderr(&out)
    );
    // Evenly spaced knots (and hairlines, which have no joins) sample uniformly, quietly.
    ok(d, &[&args[..], &["--stroke", "0", "-o", "b.png"]].concat());
    write_scene(
        d,
        r#"{"curves": [{"kind": "bspline", "degree": 1, "knots": [0, 0, 0.5, 1, 1],
            "points": [[0, 0], [1, 1], [2, 0]]}]}"#,
    );
    ok(d, &[&args[..], &["--stroke", "8", "-o", "c.png"]].concat());
}

/// `render --adaptive` draws the GPU's adaptive output (a PNG of the requested size);
/// bad tolerances and conflicting options exit 2 and write nothing.
#[test]
fn render_adaptive_writes_the_picture_and_refuses_bad_options() {
    let dir = tempdir();
    let d = dir.path();
    ok(
        d,
        &[
            "render",
            "--default-scene",
            "--adaptive",
            "--tolerance-px",
            "0.5",
            "--image-size",
            "200x150",
            "-o",
            "a.png",
        ],
    );
    let image = image::open(d.join("a.png")).expect("a PNG");
    assert_eq!((image.width(), image.height()), (200, 150));
    let rgb = image.to_rgb8();
    let ink = rgb
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 192))
        .count();
    assert!(ink > 500, "{ink} ink pixels");
    let render = ["render", "--default-scene", "--adaptive", "-o", "b.png"];
    let line = fails(d, &[&render[..], &["--tolerance-px", "0"]].concat(), 2);
    assert!(line.contains("tolerance 0"), "{line}");
    // A usage error (clap's, as one line).
    let out = run_in(d, &[&render[..], &["--samples", "8"]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("'--samples"), "{}", stderr(&out));
    assert_eq!(listing(d), names(&["a.png"]));
    // Far from the origin, a thousandth of a pixel is below what f32 can hold: refused,
    // naming the curve, as invalid input.
    write_scene(
        d,
        r#"{"curves": [{"kind": "bezier", "points": [[1e7, 0], [1e7, 1], [10000001, 1]]}]}"#,
    );
    let line = fails(
        d,
        &[
            "render",
            "scene.json",
            "--adaptive",
            "--tolerance-px",
            "0.001",
            "-o",
            "c.png",
        ],
        2,
    );
    assert!(line.contains("curves[0]"), "{line}");
    assert_eq!(listing(d), names(&["a.png", "scene.json"]));
}

#[test]
fn precision_advice_only_where_it_helps() {
    // A coordinate beyond f32: refused on the f32 gpu backend with the advice to use f64,
    // which then works; weights of 1e-300 (the same curve as weights of 1) work in f32.
    let dir = tempdir();
    let d = dir.path();
    write_scene(
        d,
        r#"{"curves": [{"kind": "bezier", "points": [[0, 0], [1e39, 0]]}]}"#,
    );
    let gpu = [
        "tessellate",
        "--backend",
        "gpu",
        "scene.json",
        "-o",
        "o.json",
    ];
    let line = fails(d, &gpu, 2);
    assert_eq!(
        line,
        "error: curves[0] (bezier): control point coordinate 1e39 does not fit in f32 (use --precision f64)"
    );
    ok(d, &[&gpu[..], &["--precision", "f64"]].concat());
    write_scene(
        d,
        r#"{"curves": [{"kind": "rational_bezier", "points": [[1, 0], [1, 1], [0, 1]], "weights": [1e-300, 7.0710678e-301, 1e-300]}]}"#,
    );
    ok(d, &gpu);
    let v = read_json(&d.join("o.json"));
    for p in v["curves"][0]["points"].as_array().unwrap() {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        assert!((x.hypot(y) - 1.0).abs() < 1e-5, "{p}");
    }
}

#[test]
fn a_named_device_that_is_not_there_is_an_error_not_a_fallback() {
    let dir = tempdir();
    let d = dir.path();
    // A device named on a machine that has lavapipe only: exit 1, the devices listed.
    let out = Command::new(BIN)
        .current_dir(d)
        .args([
            "tessellate",
            "--default-scene",
            "--device",
            "nvidia",
            "-o",
            "o.json",
        ])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("nvidia") && err.contains("llvmpipe"), "{err}");
    assert!(!d.join("o.json").exists());
    // No Vulkan driver at all, with a device named: exit 1, not the cpu-parallel note.
    let out = Command::new(BIN)
        .current_dir(d)
        .env("VK_ICD_FILENAMES", d.join("none.json"))
        .env("VK_DRIVER_FILES", d.join("none.json"))
        .env("CURVETESS_DEVICE", "0")
        .args(["tessellate", "--default-scene", "-o", "o.json"])
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("cpu-parallel"), "{err}");
    assert!(!d.join("o.json").exists());
}

#[test]
fn memory_the_machine_cannot_give_is_a_typed_error() {
    // Two curves of 2^32 − 1 samples under an unlimited budget: 68 GB of parameters and
    // points, more than this machine has. The allocation fails (Linux refuses it under its
    // default overcommit heuristic) and is reported, exit 1; nothing aborts, nothing is
    // written.
    let overcommit = fs::read_to_string("/proc/sys/vm/overcommit_memory").unwrap_or_default();
    assert_ne!(
        overcommit.trim(),
        "1",
        "this test needs an allocator that can say no"
    );
    let dir = tempdir();
    let d = dir.path();
    let curve = r#"{"kind": "bezier", "points": [[0, 0], [1, 1]], "samples": 4294967295}"#;
    write_scene(d, &format!(r#"{{"curves": [{curve}, {curve}]}}"#));
    let limit = "18446744073709551615";
    let line = fails(
        d,
        &[
            "tessellate",
            "scene.json",
            "--max-output-bytes",
            limit,
            "-o",
            "o.npy",
        ],
        1,
    );
    assert!(line.starts_with("error: out of memory: "), "{line}");
    write_scene(d, &format!(r#"{{"curves": [{curve}]}}"#));
    let line = fails(
        d,
        &[
            "tessellate",
            "scene.json",
            "--backend",
            "cpu-parallel",
            "--precision",
            "f64",
            "--max-output-bytes",
            limit,
            "-o",
            "o.npy",
        ],
        1,
    );
    assert!(line.starts_with("error: out of memory: "), "{line}");
    assert_eq!(listing(d), names(&["scene.json"]));
}

#[test]
fn render_sizes_the_device_cannot_allocate_are_refused_up_front() {
    // 16384² is within lavapipe's image limits, but its 4× multisampled target (4 GiB) is
    // more than one allocation may be (2 GiB): refused as invalid input with the largest
    // size that works, nothing written.
    let dir = tempdir();
    let d = dir.path();
    let line = fails(
        d,
        &[
            "render",
            "--default-scene",
            "--image-size",
            "16384x16384",
            "-o",
            "a.png",
        ],
        2,
    );
    assert!(
        line.contains("more than this device allocates at once"),
        "{line}"
    );
    // "…; N×N fits": a square whose target is within the limit.
    let n: u64 = line
        .rsplit("; ")
        .next()
        .and_then(|t| t.split('×').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no size in {line}"));
    assert!(
        (8192..16384).contains(&n) && n * n * 16 <= 1 << 31,
        "{line}"
    );
    assert!(listing(d).is_empty());
}

// ---- streams, element types, option values -------------------------------------------

/// Runs the binary with `input` on standard input.
fn run_with_stdin(dir: &Path, args: &[&str], input: &[u8]) -> Output {
    use std::io::Write;
    use std::process::Stdio;
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

/// `-` as the scene reads standard input; `-o -` with `--format` writes standard output,
/// the same bytes as the file for .json, .npy and .svg, and for .npz the same entries (in
/// zip's streaming form); nothing else is written.
#[test]
fn standard_input_and_output() {
    let dir = tempdir();
    let d = dir.path();
    let scene = curvetess::scene::DEFAULT_SCENE_JSON.as_bytes();
    for format in ["json", "npy", "npz", "svg"] {
        let file = format!("out.{format}");
        ok(d, &["tessellate", "--default-scene", "-o", &file]);
        let args = [
            "tessellate",
            "--backend",
            "cpu",
            "-",
            "-o",
            "-",
            "--format",
            format,
        ];
        let out = run_with_stdin(d, &args, scene);
        assert_eq!(out.status.code(), Some(0), "{format}: {}", stderr(&out));
        assert!(out.stderr.is_empty(), "{format}: {}", stderr(&out));
        let expected = fs::read(d.join(&file)).unwrap();
        if format == "npz" {
            let mut streamed = zip::ZipArchive::new(std::io::Cursor::new(out.stdout)).unwrap();
            let mut written = zip::ZipArchive::new(std::io::Cursor::new(expected)).unwrap();
            assert_eq!(streamed.len(), written.len());
            for i in 0..written.len() {
                let mut a = Vec::new();
                let mut b = Vec::new();
                let mut w = written.by_index(i).unwrap();
                let name = w.name().unwrap().to_string();
                w.read_to_end(&mut a).unwrap();
                drop(w);
                streamed
                    .by_name(&name)
                    .unwrap()
                    .read_to_end(&mut b)
                    .unwrap();
                assert_eq!(a, b, "{name}");
            }
        } else {
            assert_eq!(out.stdout, expected, "{format}");
        }
    }
    assert_eq!(
        listing(d),
        names(&["out.json", "out.npy", "out.npz", "out.svg"])
    );
    // Without --format, standard output has no extension to go by.
    let line = fails(d, &["tessellate", "--default-scene", "-o", "-"], 2);
    assert!(line.contains("--format"), "{line}");
    // A bad scene on standard input is refused like a file.
    let out = run_with_stdin(d, &["tessellate", "-", "-o", "x.json"], b"{\"curves\": []}");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).starts_with("error: curves:"),
        "{}",
        stderr(&out)
    );
    assert!(!d.join("x.json").exists());
}

/// `--dtype f32` writes float32 arrays of the same values (exact for f32 kernels' output);
/// it applies to .npy and .npz only.
#[test]
fn dtype_f32_halves_the_arrays() {
    let dir = tempdir();
    let d = dir.path();
    let common = [
        "tessellate",
        "--backend",
        "cpu-parallel",
        "--precision",
        "f32",
        "--default-scene",
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        common.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let run = |extra: &[&str]| {
        let args = with(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(d, &args);
    };
    run(&["-o", "wide.npy"]);
    run(&["-o", "narrow.npy", "--dtype", "f32"]);
    run(&["-o", "narrow.npz", "--dtype", "f32"]);
    let wide = Npy::parse(&fs::read(d.join("wide.npy")).unwrap()).f64s();
    let narrow = Npy::parse(&fs::read(d.join("narrow.npy")).unwrap());
    assert_eq!(narrow.shape.len(), 2);
    let narrow = narrow.f32s();
    assert_eq!(wide.len(), narrow.len());
    for (w, n) in wide.iter().zip(&narrow) {
        // The f32 kernels' values widen exactly, so nothing is lost.
        assert_eq!(*w, *n as f64);
    }
    let mut archive = zip::ZipArchive::new(fs::File::open(d.join("narrow.npz")).unwrap()).unwrap();
    let points = npz_entry(&mut archive, "points.npy").f32s();
    assert_eq!(points.len(), wide.len() / 5 * 3);
    assert_eq!(npz_entry(&mut archive, "curve_count.npy").i64s().len(), 8);
    for (file, format) in [("x.json", "json"), ("x.svg", "svg")] {
        let args = with(&["-o", file, "--dtype", "f32"]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let line = fails(d, &args, 2);
        assert!(line.contains(&format!("not .{format}")), "{line}");
    }
    assert_eq!(listing(d), names(&["wide.npy", "narrow.npy", "narrow.npz"]));
}

/// SVG numbers are the shortest decimals of the values (f32 kernels' output written as the
/// f32 it is), never `-0`.
#[test]
fn svg_numbers_are_shortest() {
    let dir = tempdir();
    let d = dir.path();
    ok(
        d,
        &[
            "tessellate",
            "--backend",
            "cpu-parallel",
            "--precision",
            "f32",
            "--default-scene",
            "-o",
            "f32.svg",
        ],
    );
    ok(d, &["tessellate", "--default-scene", "-o", "f64.svg"]);
    for file in ["f32.svg", "f64.svg"] {
        let text = fs::read_to_string(d.join(file)).unwrap();
        // The coordinates: every points="x,y x,y ..." attribute and the viewBox.
        let numbers: Vec<&str> = text
            .split(" points=\"")
            .skip(1)
            .chain(text.split(" viewBox=\"").skip(1))
            .flat_map(|rest| rest[..rest.find('"').unwrap()].split([' ', ',']))
            .filter(|t| !t.is_empty())
            .collect();
        assert!(numbers.len() > 1000, "{file}");
        for n in &numbers {
            assert!(*n != "-0" && !n.starts_with("-0e"), "{file}: {n}");
            let v: f64 = n.parse().unwrap_or_else(|_| panic!("{file}: {n}"));
            assert!(v.is_finite(), "{file}: {n}");
            if file == "f32.svg" {
                // At most 9 significant digits: an f32's shortest form (the widened f64
                // printed in full has 16 or 17).
                let digits = n.trim_start_matches('-').split('e').next().unwrap();
                let significant = digits.replace('.', "").trim_start_matches('0').len();
                assert!(significant <= 9, "{file}: {n}");
            }
        }
    }
}

/// Option values go through clap's parsers: every bad value is one line naming the
/// option (exit 2), and nothing is written; `render --camera` on a 2D scene is refused.
#[test]
fn bad_option_values_are_refused_alike() {
    let dir = tempdir();
    let d = dir.path();
    let render = ["render", "--default-scene", "-o", "x.png"];
    for (extra, option) in [
        (&["--join", "bevel"][..], "--join"),
        (&["--cap", "square"][..], "--cap"),
        (&["--view", "0,0,0,1"][..], "--view"),
        (&["--view", "a,b"][..], "--view"),
        (&["--camera", "10"][..], "--camera"),
        (&["--colors", "#12345"][..], "--colors"),
        (&["--camera", "10,20"][..], "--camera"),
    ] {
        let mut args = render.to_vec();
        args.extend_from_slice(extra);
        let line = fails(d, &args, 2);
        assert!(line.contains(option), "{extra:?}: {line}");
    }
    let tess = [
        "tessellate",
        "--default-scene",
        "-o",
        "x.json",
        "--tolerance-px",
        "1",
    ];
    for (extra, option) in [
        (
            &["--image-size", "10y5", "--view", "0,0,1,1"][..],
            "--image-size",
        ),
        (
            &["--image-size", "0x5", "--view", "0,0,1,1"][..],
            "--image-size",
        ),
        (&["--view", "1,1,0,0"][..], "--view"),
    ] {
        let mut args = tess.to_vec();
        args.extend_from_slice(extra);
        let line = fails(d, &args, 2);
        assert!(line.contains(option), "{extra:?}: {line}");
    }
    assert!(listing(d).is_empty());
}

/// One name, one unit, one default: the options `tessellate`, `render` and `bench` share
/// read the same in each `--help`, and the old per-command names are gone.
#[test]
fn shared_options_have_one_name_unit_and_default() {
    let dir = tempdir();
    let help = |command: &str| -> String {
        let out = run_in(dir.path(), &[command, "--help"]);
        assert_eq!(out.status.code(), Some(0));
        String::from_utf8(out.stdout).unwrap()
    };
    let (tessellate, render, bench) = (help("tessellate"), help("render"), help("bench"));
    // The line of `option` and the text up to the next option.
    let entry = |text: &str, option: &str| -> String {
        let at = text
            .find(&format!("{option} <"))
            .unwrap_or_else(|| panic!("{option} missing:\n{text}"));
        let rest = &text[at..];
        let end = rest[2..].find("\n  -").map_or(rest.len(), |e| e + 2);
        rest[..end].split_whitespace().collect::<Vec<_>>().join(" ")
    };
    for text in [&tessellate, &render] {
        assert!(
            entry(text, "--image-size").contains("[default: 1024x768]"),
            "{text}"
        );
        assert!(entry(text, "--tolerance-px").contains("pixels"), "{text}");
        assert!(entry(text, "--view").contains("XMIN,YMIN,XMAX,YMAX"));
        assert!(entry(text, "--camera").contains("AZIMUTH,ELEVATION in degrees"));
    }
    assert!(entry(&tessellate, "--tolerance").contains("model units"));
    assert!(entry(&bench, "--tolerance-rel").contains("fraction of each curve's size"));
    for (text, gone) in [
        (&render, "--width <"),
        (&render, "--height <"),
        (&render, "--tolerance <"),
        (&bench, "--tolerance <"),
    ] {
        assert!(!text.contains(gone), "{gone} is still there");
    }
}

/// Progress: `--progress` shows every phase from the start, as plain lines where stderr
/// is not a terminal (here), and says when it is done; a failure ends with the error line
/// alone after them; `--quiet` and the default (not a terminal) show none.
#[test]
fn progress_is_shown_when_asked_and_only_then() {
    let dir = tempdir();
    let d = dir.path();
    for command in [
        &[
            "tessellate",
            "--default-scene",
            "-o",
            "a.json",
            "--progress",
        ][..],
        &["render", "--default-scene", "-o", "a.png", "--progress"],
    ] {
        let out = run_in(d, command);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let err = stderr(&out);
        let lines: Vec<&str> = err.lines().collect();
        assert!(lines.len() >= 4, "{err}");
        assert!(lines.iter().all(|l| l.starts_with("progress: ")), "{err}");
        assert!(lines[0].contains("reading the scene"), "{err}");
        assert!(
            lines.last().unwrap().starts_with("progress: done (at "),
            "{err}"
        );
    }
    let out = run_in(
        d,
        &["tessellate", "--default-scene", "-o", "b.txt", "--progress"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.lines().last().unwrap().starts_with("error: "), "{err}");
    assert!(!err.contains("progress: done"), "{err}");
    ok(
        d,
        &["tessellate", "--default-scene", "-o", "c.json", "--quiet"],
    );
    ok(d, &["render", "--default-scene", "-o", "c.png", "-q"]);
    let line = fails(
        d,
        &[
            "tessellate",
            "--default-scene",
            "-o",
            "d.json",
            "--progress",
            "--quiet",
        ],
        2,
    );
    assert!(line.contains("--quiet"), "{line}");
}

/// SVG files and text: `render` draws them at their own size or `--image-size`, names
/// what it does not draw on stderr (`--strict`: exit 2), `tessellate` writes their
/// segments, and the shape benchmark runs.
#[test]
fn svg_files_and_text_render_tessellate_and_bench() {
    let dir = tempdir();
    let d = dir.path();
    let svg = d.join("icon.svg");
    fs::write(
        &svg,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="24" height="12">
             <path d="M2 2 H22 V10 H2 Z M6 4 V8 H18 V4 Z" fill="#c81e1e"/>
             <text id="label" x="2" y="10">hi</text>
           </svg>"##,
    )
    .unwrap();
    let out = run_in(d, &["render", "icon.svg", "-o", "icon.png"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        stderr(&out).trim(),
        "skipped: text on #label (not drawn: text is drawn only when converted to paths)"
    );
    let png = image::open(d.join("icon.png")).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (24, 12));
    assert_eq!(png.get_pixel(3, 6).0, [200, 30, 30, 255], "the frame");
    assert_eq!(png.get_pixel(12, 6).0[3], 0, "the hole");
    assert_eq!(png.get_pixel(0, 0).0[3], 0, "transparent background");
    run_in(
        d,
        &[
            "render",
            "icon.svg",
            "-o",
            "big.png",
            "--image-size",
            "96x96",
            "--background",
            "#ffffff",
        ],
    );
    let big = image::open(d.join("big.png")).unwrap().to_rgba8();
    assert_eq!(big.dimensions(), (96, 96));
    assert_eq!(
        big.get_pixel(48, 5).0,
        [255, 255, 255, 255],
        "fitted, centred: blank above"
    );
    let out = run_in(d, &["render", "icon.svg", "-o", "strict.png", "--strict"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.starts_with("skipped: text on #label") && err.contains("error: --strict"),
        "{err}"
    );
    assert!(!d.join("strict.png").exists());
    // The segments as curves: 8 lines in document units.
    let out = run_in(
        d,
        &[
            "tessellate",
            "icon.svg",
            "-o",
            "icon.json",
            "--samples",
            "2",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("icon.json")).unwrap()).unwrap();
    assert_eq!(json["curves"].as_array().map(Vec::len), Some(8), "{json}");
    // Text in a font, and refusals.
    let font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
    ok(
        d,
        &[
            "render", "--text", "Hi", "--font", font, "--size", "32", "-o", "text.png",
        ],
    );
    let text = image::open(d.join("text.png")).unwrap().to_rgba8();
    assert!(text.pixels().any(|p| p.0[3] == 255), "ink");
    let line = fails(
        d,
        &[
            "render", "--text", "Hi", "--font", "icon.svg", "-o", "t.png",
        ],
        2,
    );
    assert!(line.contains("not a font"), "{line}");
    fails(
        d,
        &["render", "--default-scene", "-o", "c.png", "--strict"],
        2,
    );
    // The shape benchmark, a smoke run.
    let out = ok(
        d,
        &[
            "bench",
            "--workload",
            "svg",
            "--dir",
            ".",
            "--size",
            "64",
            "--runs",
            "1",
            "--json",
        ],
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["backend"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["parse", "tessellate", "render", "lyon", "resvg"]);
    fails(
        d,
        &["bench", "--workload", "glyphs", "--dir", ".", "--runs", "1"],
        2,
    );
    // The stroke page: every row, the paths strokes of their own.
    let out = ok(
        d,
        &[
            "bench",
            "--workload",
            "strokes",
            "--size",
            "128",
            "--runs",
            "1",
            "--json",
        ],
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["backend"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["parse", "tessellate", "render", "lyon", "resvg"]);
    assert_eq!(rows[0]["output"], 1500, "1,500 paths");
    let line = fails(
        d,
        &[
            "bench",
            "--workload",
            "strokes",
            "--dir",
            ".",
            "--runs",
            "1",
        ],
        2,
    );
    assert!(line.contains("neither --dir nor --font"), "{line}");
}

/// A scene file of shapes renders at its view box's size (or the one asked for) and
/// tessellates as one curve per segment; a scene of curves and shapes tessellates both,
/// and `render` refuses it with the reason.
#[test]
fn scene_files_with_shapes_render_and_tessellate() {
    let dir = tempdir();
    let d = dir.path();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/shapes_scene.json");
    let scene = scene.to_str().unwrap();
    ok(d, &["render", scene, "-o", "shapes.png"]);
    let png = image::open(d.join("shapes.png")).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (64, 64), "the view box's size");
    assert_eq!(png.get_pixel(0, 0).0[3], 0, "transparent background");
    assert_eq!(png.get_pixel(48, 15).0[3], 0, "the even-odd hole");
    assert!(png.get_pixel(10, 12).0[3] > 250, "the disc");
    assert_eq!(png.get_pixel(10, 22).0[3], 0, "the disc's clip");
    ok(
        d,
        &[
            "render",
            scene,
            "-o",
            "big.png",
            "--image-size",
            "128x96",
            "--background",
            "#ffffff",
        ],
    );
    let big = image::open(d.join("big.png")).unwrap().to_rgba8();
    assert_eq!(big.dimensions(), (128, 96));
    assert_eq!(
        big.get_pixel(5, 48).0,
        [255, 255, 255, 255],
        "fitted, centred"
    );
    // 4 + 3 + 1 + 1 + 2 written segments; the arcs give 2 conics each (≤ 180°) or 3
    // (the large one), and the closed subpaths end in a closing line where they do not
    // end at their start.
    let out = run_in(
        d,
        &["tessellate", scene, "-o", "shapes.json", "--samples", "3"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: Value =
        serde_json::from_str(&fs::read_to_string(d.join("shapes.json")).unwrap()).unwrap();
    let curves = json["curves"].as_array().unwrap();
    let from_library = Scene::from_file(Path::new(scene))
        .unwrap()
        .with_shape_curves()
        .unwrap();
    assert_eq!(curves.len(), from_library.curves.len());
    assert!(curves.len() >= 12, "{}", curves.len());
    // The options of curve scenes are refused, not ignored.
    let line = fails(d, &["render", scene, "-o", "s.png", "--stroke", "3"], 2);
    assert!(
        line.starts_with("error: --stroke applies to curve scenes"),
        "{line}"
    );
    assert!(!d.join("s.png").exists());
    // Tessellated in the file's coordinates, whatever the view box.
    fs::write(
        d.join("offset.json"),
        r##"{"view_box": [100, 50, 10, 10], "shapes": [{"stroke": {}, "subpaths": [
             {"start": [101, 51], "segments": [{"kind": "line", "to": [105, 51]}]}]}]}"##,
    )
    .unwrap();
    ok(
        d,
        &[
            "tessellate",
            "offset.json",
            "-o",
            "offset.out.json",
            "--samples",
            "2",
        ],
    );
    let json: Value =
        serde_json::from_str(&fs::read_to_string(d.join("offset.out.json")).unwrap()).unwrap();
    let points = &json["curves"][0]["points"];
    assert_eq!(points[0][0].as_f64(), Some(101.0), "{json}");
    assert_eq!(points[0][1].as_f64(), Some(51.0), "{json}");
    assert_eq!(points[1][0].as_f64(), Some(105.0), "{json}");
    // Shapes without a segment give nothing to tessellate: said so, not "no curves".
    fs::write(
        d.join("empty.json"),
        r##"{"shapes": [{"fill": {}, "subpaths": [{"start": [1, 1]}]}]}"##,
    )
    .unwrap();
    let line = fails(d, &["tessellate", "empty.json", "-o", "e.json"], 2);
    assert_eq!(line, "error: shapes: no shape has a segment to tessellate");
    // Both kinds in one scene.
    fs::write(
        d.join("both.json"),
        r##"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}],
             "shapes": [{"fill": {"paint": "#ff0000"}, "subpaths": [{"start": [0, 0], "segments": [
                 {"kind": "line", "to": [1, 0]}, {"kind": "line", "to": [0, 1]}], "closed": true}]}]}"##,
    )
    .unwrap();
    let out = run_in(
        d,
        &[
            "tessellate",
            "both.json",
            "-o",
            "both.json.out.json",
            "--format",
            "json",
            "--samples",
            "2",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: Value =
        serde_json::from_str(&fs::read_to_string(d.join("both.json.out.json")).unwrap()).unwrap();
    assert_eq!(json["curves"].as_array().map(Vec::len), Some(4), "{json}");
    let line = fails(d, &["render", "both.json", "-o", "both.png"], 2);
    assert!(line.contains("1 curves and 1 shapes"), "{line}");
    assert!(!d.join("both.png").exists());
    // A bad shape: the place, exit 2, no picture.
    fs::write(
        d.join("bad.json"),
        r#"{"shapes": [{"id": "x", "fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "quad", "to": [1, 0]}]}]}]}"#,
    )
    .unwrap();
    let line = fails(d, &["render", "bad.json", "-o", "bad.png"], 2);
    assert_eq!(
        line,
        "error: shapes[0] (#x): subpaths[0].segments[0]: a quad segment needs ctrl"
    );
}
