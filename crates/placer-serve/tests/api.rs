//! Every endpoint of `placer serve` with the shipped model, and the
//! refusals: through `handle` directly, and over a socket for what only a
//! socket shows (body limits, hosts, content types, garbage).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::sync::Mutex;

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use placer_data::load_pairs;
use placer_dsl::{ExecContext, Mask, ValidityConfig, parse_program};
use placer_scene::{CategoryTable, Query, scene_to_json};
use placer_serve::{App, Server, handle};
use placer_synth::collides;
use serde_json::{Value, json};

mod common;
use common::app;

/// The models draw from the backend's one random generator.
static SERIAL: Mutex<()> = Mutex::new(());

/// Folder `name` (not made yet: the app makes it) in a temporary folder
/// that the returned guard removes when the test ends, failed or not.
fn temp(name: &str) -> (tempfile::TempDir, PathBuf) {
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join(name);
    (root, d)
}

/// Status and JSON answer of a request.
fn call(app: &App, method: &str, path: &str, body: &Value) -> (u16, Value) {
    let bytes = if body.is_null() {
        Vec::new()
    } else {
        body.to_string().into_bytes()
    };
    let reply = handle(app, method, path, &bytes);
    let value = serde_json::from_slice(&reply.body).unwrap_or(Value::Null);
    (reply.status, value)
}

fn first_scene(app: &App) -> Value {
    let id = app.scenes()[0].scene.id.clone();
    call(app, "GET", &format!("/api/scenes/{id}"), &Value::Null).1
}

fn decode(mask: &Value) -> Vec<u8> {
    STANDARD.decode(mask["base64"].as_str().unwrap()).unwrap()
}

#[test]
fn scenes_info_and_assets_are_served_and_nothing_else() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let app = app(None);
    let (status, list) = call(&app, "GET", "/api/scenes", &Value::Null);
    assert_eq!(status, 200);
    let scenes = list["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), app.scenes().len());
    let id = scenes[0]["id"].as_str().unwrap();
    let (status, scene) = call(&app, "GET", &format!("/api/scenes/{id}"), &Value::Null);
    assert_eq!(status, 200);
    assert_eq!(scene, scene_to_json(&app.scenes()[0].scene));
    let (status, info) = call(&app, "GET", "/api/info", &Value::Null);
    assert_eq!(status, 200);
    assert!(info["categories"].as_array().unwrap().len() > 10);
    assert_eq!(info["synthesis"], json!(true));
    assert_eq!(info["annotations"], Value::Null);
    for (path, kind) in [
        ("/", "text/html"),
        ("/index.html", "text/html"),
        ("/app.js", "javascript"),
        ("/draw.js", "javascript"),
    ] {
        let r = handle(&app, "GET", path, b"");
        assert_eq!(r.status, 200, "{path}");
        assert!(r.content_type.contains(kind), "{path}");
    }
    for path in [
        "/api/scenes/no-such-scene",
        "/../Cargo.toml",
        "/%2e%2e/Cargo.toml",
        "/assets/app.js",
        "/api/nope",
        "/api/scenes/..%2F..%2FCargo.toml",
    ] {
        let (status, answer) = call(&app, "GET", path, &Value::Null);
        assert_eq!(status, 404, "{path}");
        assert!(answer["error"].as_str().is_some(), "{path}");
    }
    assert_eq!(call(&app, "POST", "/api/scenes", &json!({})).0, 405);
    assert_eq!(call(&app, "GET", "/api/suggest", &Value::Null).0, 405);
    assert_eq!(call(&app, "DELETE", "/", &Value::Null).0, 405);
}

#[test]
fn suggest_answers_the_fields_of_suggest_json_and_the_mask() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let app = app(None);
    let scene = first_scene(&app);
    let body = json!({"scene": scene, "object": "nightstand", "seed": 3});
    let (status, a) = call(&app, "POST", "/api/suggest", &body);
    assert_eq!(status, 200, "{a}");
    for field in [
        "program",
        "shape",
        "counts",
        "total",
        "placements",
        "mask",
        "grid",
        "leaves",
    ] {
        assert!(a.get(field).is_some(), "{field} missing: {a}");
    }
    let bytes = decode(&a["mask"]);
    let shape: Vec<usize> = serde_json::from_value(a["shape"].clone()).unwrap();
    assert_eq!(bytes.len(), shape.iter().product::<usize>());
    assert_eq!(
        bytes.iter().map(|&b| b as u64).sum::<u64>(),
        a["total"].as_u64().unwrap()
    );
    // The mask is the program's: executing its text gives the same bytes.
    let program = a["program"].as_str().unwrap();
    let e = call(
        &app,
        "POST",
        "/api/exec",
        &json!({"scene": scene, "object": "nightstand", "program": program}),
    )
    .1;
    assert_eq!(decode(&e["mask"]), bytes);
    assert_eq!(
        a["leaves"].as_array().unwrap().len(),
        parse_program(program).unwrap().num_leaves()
    );
    // Same seed, same answer.
    assert_eq!(call(&app, "POST", "/api/suggest", &body).1, a);
}

#[test]
fn exec_runs_the_executor_and_refuses_bad_input_on_one_line() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let app = app(None);
    let scene = first_scene(&app);
    let program = "or(attach(wall0,up),face(obj1))";
    let (status, a) = call(
        &app,
        "POST",
        "/api/exec",
        &json!({"scene": scene, "object": "armchair", "size": [0.8, 0.7], "program": program}),
    );
    assert_eq!(status, 200, "{a}");
    let s = &app.scenes()[0].scene;
    let ctx = ExecContext::new(
        s,
        &CategoryTable::embedded(),
        &Query::new("armchair", [0.8, 0.7]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap();
    let mask = ctx.execute(&parse_program(program).unwrap()).unwrap();
    assert_eq!(decode(&a["mask"]), mask.to_bytes());
    let refused = |body: &[u8], needle: &str| {
        let r = handle(&app, "POST", "/api/exec", body);
        let text = String::from_utf8(r.body).unwrap();
        assert_eq!(r.status, 400, "{text}");
        assert!(text.contains(needle), "{needle:?} not in {text}");
        assert!(!text.contains('\n'), "{text}");
    };
    let with = |object: &str, program: &str| {
        json!({"scene": scene, "object": object, "program": program})
            .to_string()
            .into_bytes()
    };
    refused(b"{not json", "request body");
    refused(&with("nightstand", "and(attach(wall0,up)"), "program");
    refused(&with("nightstand", "align(obj99)"), "obj99");
    refused(&with("spaceship", "align(obj1)"), "spaceship");
    refused(&with("door", "align(obj1)"), "door");
    refused(
        json!({"scene": {"floor": [[0, 0], [1, 0]]}, "object": "chair", "program": "align(wall0)"})
            .to_string()
            .as_bytes(),
        "scene",
    );
    refused(
        json!({"scene": scene, "object": "chair", "program": "align(obj1)", "resolution": 0.0001})
            .to_string()
            .as_bytes(),
        "resolution",
    );
    refused(
        json!({"scene": scene, "object": "chair", "program": "align(obj1)", "extra": 1})
            .to_string()
            .as_bytes(),
        "extra",
    );
}

/// A rectangle of cells in orientation `k` on the first scene's grid.
fn rectangle(w: usize, h: usize, k: usize) -> Mask {
    let mut m = Mask::empty(w, h);
    m.fill_rect(k, h / 3, h / 2, w / 4, w / 2);
    m
}

fn mask_body(m: &Mask) -> Value {
    json!({"shape": [4, m.height(), m.width()], "base64": STANDARD.encode(m.to_bytes())})
}

#[test]
fn annotations_are_saved_as_pairs_that_eval_reads() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (_root, dir) = temp("annotations");
    let app = app(Some(dir.clone()));
    let scene = first_scene(&app);
    let grid = placer_scene::Grid::for_floor(app.scenes()[0].scene.floor(), 0.05).unwrap();
    let drawn = rectangle(grid.width, grid.height, 2);
    let body =
        json!({"id": "mine-1", "scene": scene, "object": "nightstand", "mask": mask_body(&drawn)});
    let (status, a) = call(&app, "POST", "/api/annotations", &body);
    assert_eq!(status, 200, "{a}");
    assert_eq!(a["cells"].as_u64().unwrap() as usize, drawn.count());
    let pairs = load_pairs(&dir).unwrap();
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs[0].pair.id, "mine-1");
    assert_eq!(pairs[0].truth.to_bytes(), drawn.to_bytes());
    assert_eq!(pairs[0].pair.query.category, "nightstand");
    let listed = call(&app, "GET", "/api/annotations", &Value::Null).1;
    assert_eq!(listed["annotations"], json!(["mine-1"]));
    let back = call(&app, "GET", "/api/annotations/mine-1", &Value::Null).1;
    assert_eq!(decode(&back["mask"]), drawn.to_bytes());
    assert_eq!(back["scene"], scene);
    // Refusals write nothing.
    for (id, status) in [("../escape", 400), (".hidden", 400), ("a/b", 400)] {
        let mut b = body.clone();
        b["id"] = json!(id);
        assert_eq!(call(&app, "POST", "/api/annotations", &b).0, status, "{id}");
    }
    let mut empty = body.clone();
    empty["mask"] = mask_body(&Mask::empty(grid.width, grid.height));
    assert_eq!(call(&app, "POST", "/api/annotations", &empty).0, 400);
    let mut wrong = body.clone();
    wrong["mask"] = mask_body(&Mask::empty(grid.width + 1, grid.height));
    assert_eq!(call(&app, "POST", "/api/annotations", &wrong).0, 400);
    assert!(!dir.parent().unwrap().join("escape.json").exists());
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(names.len(), 2, "only mine-1.json and mine-1.npy");
    assert_eq!(
        call(&app, "GET", "/api/annotations/nope", &Value::Null).0,
        404
    );
    // Without --annotations, saving is off.
    let off = self::app(None);
    assert_eq!(call(&off, "POST", "/api/annotations", &body).0, 403);
}

#[test]
fn fit_finds_a_program_for_a_mask_the_dsl_can_say() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let app = app(None);
    let scene = first_scene(&app);
    let s = &app.scenes()[0].scene;
    let ctx = ExecContext::new(
        s,
        &CategoryTable::embedded(),
        &Query::new("nightstand", [0.5, 0.42]),
        0.05,
        ValidityConfig::default(),
    )
    .unwrap();
    let truth = ctx
        .execute(&parse_program("attach(wall0,up)").unwrap())
        .unwrap();
    assert!(!truth.is_empty());
    let (status, a) = call(
        &app,
        "POST",
        "/api/fit",
        &json!({"scene": scene, "object": "nightstand", "size": [0.5, 0.42], "mask": mask_body(&truth)}),
    );
    assert_eq!(status, 200, "{a}");
    assert!(a["f1"].as_f64().unwrap() > 0.99, "{a}");
    assert!(a["program"].as_str().unwrap().contains("wall0"), "{a}");
    let bad =
        json!({"scene": scene, "object": "nightstand", "mask": mask_body(&truth), "grammar": "v9"});
    assert_eq!(call(&app, "POST", "/api/fit", &bad).0, 400);
}

#[test]
fn next_and_place_furnish_one_step_without_collisions() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let app = app(None);
    let mut scene = app.scenes()[0].scene.clone();
    scene.objects.retain(|o| o.is_door());
    let floor = scene_to_json(&scene);
    let (status, next) = call(
        &app,
        "POST",
        "/api/next",
        &json!({"scene": floor, "seed": 1}),
    );
    assert_eq!(status, 200, "{next}");
    let category = next["category"].as_str().unwrap();
    assert!(CategoryTable::embedded().get(category).is_some());
    let (status, placed) = call(
        &app,
        "POST",
        "/api/place",
        &json!({"scene": floor, "object": category, "size": next["size"], "seed": 1}),
    );
    assert_eq!(status, 200, "{placed}");
    let room = placer_scene::scene_from_value(placed["scene"].clone(), "t").unwrap();
    assert_eq!(room.objects.len(), scene.objects.len() + 1);
    let table = CategoryTable::embedded();
    assert!(!collides(&room, room.objects.len() - 1, &table).unwrap());
    let bad = json!({"scene": floor, "room_type": "spaceship"});
    assert_eq!(call(&app, "POST", "/api/next", &bad).0, 400);
}

/// One raw HTTP exchange; returns the status line's code and the body.
fn raw(addr: std::net::SocketAddr, request: &[u8]) -> (u16, String) {
    let mut stream = TcpStream::connect(addr).unwrap();
    stream.write_all(request).unwrap();
    let mut answer = Vec::new();
    let _ = stream.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer).to_string();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let body = text.split("\r\n\r\n").nth(1).unwrap_or("").to_string();
    (status, body)
}

#[test]
fn the_socket_refuses_large_foreign_and_cross_site_requests() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let app = app(None);
        let server = Server::bind("127.0.0.1", 0).unwrap();
        tx.send(server.addr()).unwrap();
        let _ = server.run(&app);
    });
    let addr = rx.recv().unwrap();
    let post = |host: &str, kind: &str, body: &str, length: usize| {
        format!(
            "POST /api/exec HTTP/1.1\r\nHost: {host}\r\nContent-Type: {kind}\r\nContent-Length: {length}\r\nConnection: close\r\n\r\n{body}"
        )
        .into_bytes()
    };
    let local = format!("127.0.0.1:{}", addr.port());
    let (status, body) = raw(addr, &post(&local, "application/json", "", 6 << 20));
    assert_eq!(status, 413, "{body}");
    let (status, body) = raw(addr, &post(&local, "text/plain", "{}", 2));
    assert_eq!(status, 415, "{body}");
    let (status, body) = raw(addr, &post("evil.example:80", "application/json", "{}", 2));
    assert_eq!(status, 403, "{body}");
    let (status, body) = raw(addr, &post(&local, "application/json", "{oops", 5));
    assert_eq!(status, 400, "{body}");
    assert!(body.contains("request body"), "{body}");
    // Garbage, then a good request: the server is still there.
    let _ = raw(addr, b"\x00\xff garbage\r\n\r\n");
    let get = format!(
        "GET /api/info HTTP/1.1\r\nHost: localhost:{}\r\nConnection: close\r\n\r\n",
        addr.port()
    );
    let (status, body) = raw(addr, get.as_bytes());
    assert_eq!(status, 200, "{body}");
}

#[test]
fn hostile_bodies_get_one_line_refusals_not_panics() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (_root, dir) = temp("hostile");
    let app = app(Some(dir));
    let scene = first_scene(&app);
    let deep = format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000));
    let huge_floor = json!({"floor": [[0, 0], [1e9, 0], [1e9, 1e9]], "objects": []});
    let many: Vec<Value> = (0..300)
        .map(|_| json!({"category": "chair", "size": [0.5, 0.5], "position": [1, 1], "heading": 0}))
        .collect();
    let crowded = json!({"floor": [[0, 0], [4, 0], [4, 4], [0, 4]], "objects": many});
    let bodies: Vec<Vec<u8>> = vec![
        Vec::new(),
        b"null".to_vec(),
        b"[]".to_vec(),
        b"\xff\xfe".to_vec(),
        deep.into_bytes(),
        json!({"scene": huge_floor, "object": "chair", "program": "align(wall0)"})
            .to_string()
            .into_bytes(),
        json!({"scene": crowded, "object": "chair", "program": "align(wall0)"})
            .to_string()
            .into_bytes(),
        json!({"scene": scene, "object": "chair", "size": [-1, 0.5], "program": "align(wall0)"})
            .to_string()
            .into_bytes(),
        json!({"scene": scene, "object": "chair", "size": [1e300, 1], "program": "align(wall0)"})
            .to_string()
            .into_bytes(),
        json!({"scene": scene, "room_type": 7})
            .to_string()
            .into_bytes(),
    ];
    // Bodies only some endpoints read a field of: refused where read.
    let deep_program = json!({"scene": scene, "object": "chair", "program": "and(".repeat(10_000)});
    let bad_masks = [
        json!({"shape": [4, 1, 1], "base64": "!!"}),
        json!({"shape": [4, 0, 0], "base64": ""}),
        json!({"shape": [4, 80, 81], "base64": STANDARD.encode(vec![7u8; 4 * 80 * 81])}),
    ];
    let mut refused_where_read = vec![("/api/exec", deep_program)];
    for m in bad_masks {
        for endpoint in ["/api/fit", "/api/annotations"] {
            let body = json!({"scene": scene, "object": "chair", "id": "x", "mask": m});
            refused_where_read.push((endpoint, body));
        }
    }
    for (endpoint, body) in &refused_where_read {
        let r = handle(&app, "POST", endpoint, body.to_string().as_bytes());
        assert_eq!(
            r.status,
            400,
            "{endpoint}: {}",
            String::from_utf8_lossy(&r.body)
        );
    }
    for endpoint in [
        "/api/suggest",
        "/api/exec",
        "/api/fit",
        "/api/annotations",
        "/api/next",
        "/api/place",
    ] {
        for body in &bodies {
            let r = handle(&app, "POST", endpoint, body);
            let text = String::from_utf8(r.body).unwrap();
            assert!(
                (400..500).contains(&r.status),
                "{endpoint}: {} {text}",
                r.status
            );
            assert!(
                text.starts_with("{\"error\":") && !text.contains('\n'),
                "{text}"
            );
        }
    }
}
