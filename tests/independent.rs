//! Agreement with independent implementations: scipy and numpy evaluate the same curves at
//! the parameters curvetess wrote (see `tests/independent/compare.py`). Needs python3 with
//! numpy and scipy (`./dev.sh test` installs Debian's `python3-scipy`); without them the
//! test fails rather than skipping.

use curvetess::tessellate::{Request, tessellate};
use curvetess::{Scene, output};
use serde_json::{Value, json};
use std::path::Path;
use std::process::Command;

mod common;
use common::Lcg;

/// A scene with several curves of every kind, 2D and 3D, degrees 1 to 12, clamped and
/// unclamped knots with repeated interior knots, weights from 0.05 to 20, coordinates up to 1e3.
fn scene() -> Value {
    let mut r = Lcg(0x5eed);
    let mut curves = Vec::new();
    for case in 0..6 {
        let dim = 2 + case % 2;
        let scale = [1.0, 10.0, 1e3][case % 3];
        let deg = [1, 2, 3, 5, 8, 12][case];
        curves.push(json!({"kind": "bezier", "points": r.points(deg + 1, dim, scale)}));
        let w: Vec<f64> = (0..=deg).map(|_| r.range(0.05, 20.0)).collect();
        curves.push(json!({"kind": "rational_bezier", "points": r.points(deg + 1, dim, scale), "weights": w}));
        let p = [1, 2, 3, 3, 4, 5][case];
        let n = p + 1 + 2 + case;
        let start = r.range(-3.0, 3.0);
        let mut knots = r.increasing_by(n + p + 1, start, 0.1, 2.0);
        if case % 2 == 0 {
            // Clamped ends and a double interior knot.
            let (a, b) = (knots[p], knots[n]);
            knots.iter_mut().take(p).for_each(|k| *k = a);
            knots.iter_mut().skip(n + 1).for_each(|k| *k = b);
            if p >= 2 && n > p + 2 {
                knots[p + 2] = knots[p + 1];
            }
        }
        curves.push(json!({"kind": "bspline", "degree": p, "knots": knots, "points": r.points(n, dim, scale)}));
        let w: Vec<f64> = (0..n).map(|_| r.range(0.05, 20.0)).collect();
        curves.push(json!({"kind": "nurbs", "degree": p, "knots": knots, "points": r.points(n, dim, scale), "weights": w}));
        let m = 2 + case;
        let start = r.range(-2.0, 2.0);
        let params = r.increasing_by(m, start, 0.1, 2.0);
        curves.push(json!({"kind": "hermite", "params": params, "points": r.points(m, dim, scale), "tangents": r.points(m, dim, scale)}));
        curves.push(json!({"kind": "catmull_rom", "points": r.points(m + 1, dim, scale), "alpha": ([0.0, 0.5, 1.0][case % 3])}));
        curves.push(json!({"kind": "polynomial", "coefficients": r.points(deg + 1, dim, scale), "domain": [r.range(-2.0, -0.5), r.range(0.5, 2.0)]}));
        curves.push(json!({"kind": "lagrange", "params": r.increasing_by(m + 1, 0.0, 0.1, 2.0), "points": r.points(m + 1, dim, scale)}));
    }
    json!({"samples": 101, "curves": curves})
}

fn python_with_scipy() -> String {
    let candidates = [
        std::env::var("CURVETESS_PYTHON").ok(),
        Some("/usr/bin/python3".into()),
        Some("python3".into()),
    ];
    for py in candidates.into_iter().flatten() {
        let ok = Command::new(&py)
            .args(["-c", "import numpy, scipy"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
        if ok {
            return py;
        }
    }
    panic!(
        "no python3 with numpy and scipy found (./dev.sh test installs python3-scipy; or set CURVETESS_PYTHON)"
    );
}

#[test]
fn every_kind_agrees_with_scipy_and_numpy() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("scene.json");
    let out_path = dir.path().join("out.json");
    let scene_json = scene();
    std::fs::write(&scene_path, serde_json::to_string(&scene_json).unwrap()).unwrap();
    let scene = Scene::from_file(&scene_path).unwrap();
    let request = Request {
        samples: scene.sample_counts(None),
        derivatives: 2,
        ..Default::default()
    };
    output::write(
        &tessellate(&scene.curve_list(), &request).unwrap(),
        &out_path,
    )
    .unwrap();

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/independent/compare.py");
    let run = Command::new(python_with_scipy())
        .arg(script)
        .arg(&scene_path)
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "compare.py failed:\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: Vec<Value> = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report.len(), scene_json["curves"].as_array().unwrap().len());

    let mut worst = std::collections::BTreeMap::<String, [f64; 3]>::new();
    for (i, row) in report.iter().enumerate() {
        let kind = row["kind"].as_str().unwrap().to_string();
        let entry = worst.entry(kind.clone()).or_default();
        for (j, key) in ["points", "d1", "d2"].iter().enumerate() {
            if let Some(err) = row[key].as_f64() {
                entry[j] = entry[j].max(err);
                // Relative to the largest value of the quantity on the curve: f64 agreement
                // (measured: at most 2e-14, Lagrange; 1e-15 for the others).
                let bound = 1e-13;
                assert!(
                    err <= bound,
                    "curves[{i}] ({kind}) {key}: relative difference {err:e} > {bound:e}"
                );
            }
        }
    }
    for (kind, [p, d1, d2]) in &worst {
        println!("{kind:16} points {p:.1e}  d1 {d1:.1e}  d2 {d2:.1e}");
    }
}
