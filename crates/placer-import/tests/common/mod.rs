#![allow(dead_code)]
//! Helpers shared by the import tests.

use std::path::{Path, PathBuf};

use serde_json::Value;

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/import")
        .join(name)
}

pub fn fixture_text(name: &str) -> String {
    std::fs::read_to_string(fixture(name)).unwrap()
}

pub fn fixture_json(name: &str) -> Value {
    serde_json::from_str(&fixture_text(name)).unwrap()
}

/// A folder for one test, removed when the test ends, failed or not.
pub fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

pub fn scene<'a>(scenes: &'a [Value], id: &str) -> &'a Value {
    scenes
        .iter()
        .find(|s| s["id"] == id)
        .unwrap_or_else(|| panic!("no scene {id} in {scenes:?}"))
}

/// The objects of `scene` whose `orig` is `orig`.
pub fn by_orig<'a>(scene: &'a Value, orig: &str) -> Vec<&'a Value> {
    scene["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["orig"] == orig)
        .collect()
}

pub fn one<'a>(scene: &'a Value, orig: &str) -> &'a Value {
    let found = by_orig(scene, orig);
    assert_eq!(found.len(), 1, "{orig} in {scene}");
    found[0]
}

pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

pub fn pair(v: &Value) -> [f64; 2] {
    [num(&v[0]), num(&v[1])]
}

pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

pub fn heading_delta(a: f64, b: f64) -> f64 {
    (b - a).rem_euclid(360.0)
}

pub fn floor(scene: &Value) -> Vec<[f64; 2]> {
    scene["floor"]
        .as_array()
        .unwrap()
        .iter()
        .map(pair)
        .collect()
}

pub fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| v[i][0] * v[(i + 1) % n][1] - v[(i + 1) % n][0] * v[i][1])
        .sum::<f64>()
        / 2.0
}

/// Checks a door footprint: inside the floor, its back on a floor edge,
/// facing that edge's inward normal; returns the edge index.
pub fn check_door(scene: &Value, door: &Value) -> usize {
    assert_eq!(door["category"], "door");
    let f = floor(scene);
    let [x, y] = pair(&door["position"]);
    let [w, d] = pair(&door["size"]);
    let h = num(&door["heading"]).to_radians();
    let (fx, fy) = (h.sin(), h.cos());
    let back = [x - fx * d / 2.0, y - fy * d / 2.0];
    assert!(
        placer_scene::point_in_polygon(&f, x, y),
        "door centre outside: {door}"
    );
    let n = f.len();
    for i in 0..n {
        let (a, b) = (f[i], f[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let dist = ((back[0] - a[0]) * dy - (back[1] - a[1]) * dx).abs() / len;
        let t = ((back[0] - a[0]) * dx + (back[1] - a[1]) * dy) / (len * len);
        if dist < 1e-3 && (-1e-3..=1.0 + 1e-3).contains(&t) {
            // Faces the inward (left) normal of the edge.
            assert!(
                close(fx, -dy / len) && close(fy, dx / len),
                "{door} on edge {i}"
            );
            assert!(w <= len + 1e-9);
            return i;
        }
    }
    panic!("door {door} is not against a wall of {f:?}");
}
