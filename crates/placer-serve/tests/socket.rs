//! What only a socket shows about `placer serve`'s HTTP: declared lengths
//! no body has, header lines without end, and clients that send half a
//! request and wait. None may stop the server or hold up another client.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::{serve, shipped_model};
use placer_serve::App;

fn connect(addr: SocketAddr) -> TcpStream {
    let s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    s
}

/// The status code of the answer on `stream`, read to its end.
fn status(mut stream: TcpStream) -> u16 {
    let mut answer = Vec::new();
    let _ = stream.read_to_end(&mut answer);
    String::from_utf8_lossy(&answer)
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

fn send(addr: SocketAddr, request: &[u8]) -> u16 {
    let mut s = connect(addr);
    s.write_all(request).unwrap();
    status(s)
}

fn info(addr: SocketAddr) -> u16 {
    send(
        addr,
        b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n",
    )
}

fn post_head(length: &str, extra: &str) -> Vec<u8> {
    format!(
        "POST /api/exec HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {length}\r\n{extra}\r\n"
    )
    .into_bytes()
}

#[test]
fn a_huge_declared_length_is_refused_and_the_server_lives_on() {
    let addr = serve();
    assert_eq!(info(addr), 200);
    for (length, want) in [
        ("9000000000000000000", 413),
        ("18446744073709551615", 413),
        ("18446744073709551616", 400),
        ("-1", 400),
    ] {
        let mut s = connect(addr);
        s.write_all(&post_head(length, "")).unwrap();
        // Some of the body the client claimed, which the server never drains.
        let _ = s.write_all(&[b'x'; 4096]);
        assert_eq!(status(s), want, "Content-Length {length}");
        assert_eq!(info(addr), 200, "after Content-Length {length}");
    }
}

#[test]
fn an_endless_header_line_is_refused_without_buffering_it() {
    let addr = serve();
    let mut s = connect(addr);
    s.write_all(b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Long: ")
        .unwrap();
    // A line that never ends: the answer comes after a few KiB of it.
    let start = Instant::now();
    let chunk = vec![b'a'; 64 * 1024];
    for _ in 0..16 {
        if s.write_all(&chunk).is_err() {
            break;
        }
    }
    assert_eq!(status(s), 431);
    assert!(start.elapsed() < Duration::from_secs(10));
    let many: String = (0..200).map(|k| format!("X-{k}: 1\r\n")).collect();
    let request = format!("GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\n{many}\r\n");
    assert_eq!(send(addr, request.as_bytes()), 431);
    assert_eq!(info(addr), 200);
}

#[test]
fn a_client_holding_its_body_holds_up_nobody() {
    let addr = serve();
    let mut held = Vec::new();
    for extra in ["", "Connection: upgrade\r\nUpgrade: websocket\r\n"] {
        let mut s = connect(addr);
        s.write_all(&post_head("2000", extra)).unwrap();
        s.write_all(b"{\"scene\":").unwrap();
        held.push(s);
    }
    let mut big = connect(addr);
    big.write_all(&post_head("5000000", "")).unwrap();
    held.push(big);
    let start = Instant::now();
    assert_eq!(info(addr), 200);
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    drop(held);
    assert_eq!(info(addr), 200);
}

#[test]
fn place_is_bounded_on_the_grid_it_computes_on() {
    let app = App::new(Vec::new(), shipped_model(), "test".into(), None).0;
    // 1 m cells pass the cell limit; synthesis's 0.05 m cells do not.
    let body = serde_json::json!({
        "scene": {"format": "placer-scene/1", "room_type": "bedroom",
                  "floor": [[0, 0], [200, 0], [200, 150], [0, 150]], "objects": []},
        "object": "double_bed", "resolution": 1.0,
    });
    let start = Instant::now();
    let reply = placer_serve::handle(&app, "POST", "/api/place", body.to_string().as_bytes());
    assert_eq!(
        reply.status,
        400,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    assert!(String::from_utf8_lossy(&reply.body).contains("0.05"));
    assert!(start.elapsed() < Duration::from_secs(5));
}

#[test]
fn a_saved_pair_whose_mask_is_a_fifo_or_a_crafted_shape_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let val = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/default/pairs/val");
    let mut pair: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(val.join("bedroom-val-0000.json")).unwrap())
            .unwrap();
    for (id, crafted) in [("fifo", false), ("crafted", true)] {
        pair["id"] = id.into();
        pair["mask"] = format!("{id}.npy").into();
        std::fs::write(dir.join(format!("{id}.json")), pair.to_string()).unwrap();
        let npy = dir.join(format!("{id}.npy"));
        if crafted {
            let header = "{'descr': '|u1', 'fortran_order': False, 'shape': (4, 4294967296, 1073741824), }\n";
            let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
            bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
            bytes.extend_from_slice(header.as_bytes());
            std::fs::write(&npy, bytes).unwrap();
        } else {
            let made = std::process::Command::new("mkfifo")
                .arg(&npy)
                .status()
                .unwrap();
            assert!(made.success());
        }
    }
    let app = App::new(
        Vec::new(),
        shipped_model(),
        "test".into(),
        Some(dir.to_path_buf()),
    )
    .0;
    for (id, needle) in [("fifo", "not a regular file"), ("crafted", "grid limits")] {
        let reply = placer_serve::handle(&app, "GET", &format!("/api/annotations/{id}"), b"");
        let text = String::from_utf8_lossy(&reply.body).to_string();
        assert_eq!(reply.status, 400, "{text}");
        assert!(text.contains(needle), "{text}");
    }
}

#[test]
fn fit_is_bounded_by_cells_times_references() {
    let app = App::new(Vec::new(), shipped_model(), "test".into(), None).0;
    // 950 x 950 cells (under the API's cell limit) and 14 references.
    let objects: Vec<serde_json::Value> = (0..10)
        .map(|k| {
            serde_json::json!({"category": "chair", "size": [0.4, 0.4],
                                    "position": [1.0 + 2.0 * k as f64, 3.0], "heading": 45.0})
        })
        .collect();
    let scene = serde_json::json!({"format": "placer-scene/1", "room_type": "bedroom",
        "floor": [[0, 0], [47.5, 0], [47.5, 47.5], [0, 47.5]], "objects": objects});
    let call = |path: &str, body: &serde_json::Value| {
        let r = placer_serve::handle(&app, "POST", path, body.to_string().as_bytes());
        let v: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
        (r.status, v)
    };
    let (status, exec) = call(
        "/api/exec",
        &serde_json::json!({"scene": scene, "object": "nightstand", "program": "attach(wall0,up)"}),
    );
    assert_eq!(status, 200, "{exec}");
    let start = Instant::now();
    let (status, fit) = call(
        "/api/fit",
        &serde_json::json!({"scene": scene, "object": "nightstand", "mask": exec["mask"]}),
    );
    assert_eq!(status, 400, "{fit}");
    assert!(
        fit["error"]
            .as_str()
            .unwrap()
            .contains("coarser resolution"),
        "{fit}"
    );
    assert!(start.elapsed() < Duration::from_secs(5));
}
