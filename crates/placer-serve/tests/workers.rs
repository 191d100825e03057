//! `placer serve` answers several requests at once: a client whose request
//! takes seconds to compute holds up no other client (issue 27, class 11).

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

mod common;
use common::serve;
use serde_json::json;

/// Sends `request` and reads the answer to its end: its status, its text
/// and when it was complete.
fn exchange(addr: SocketAddr, request: &[u8]) -> (u16, String, Instant) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    s.write_all(request).unwrap();
    let mut answer = Vec::new();
    let _ = s.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer).to_string();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, text, Instant::now())
}

fn post(path: &str, body: &serde_json::Value) -> Vec<u8> {
    let body = body.to_string();
    format!(
        "POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// A 30 m square room at 0.05 m: 600 x 600 cells.
fn room() -> serde_json::Value {
    json!({"format": "placer-scene/1", "room_type": "bedroom",
           "floor": [[0, 0], [30, 0], [30, 30], [0, 30]], "objects": []})
}

/// An `/api/fit` of a wall's band on [`room`]: its search tries every
/// program over every cell, seconds of work (within fit's bound).
fn slow_fit(addr: SocketAddr) -> Vec<u8> {
    let exec = post(
        "/api/exec",
        &json!({"scene": room(), "object": "nightstand", "program": "attach(wall0,up)"}),
    );
    let (status, text, _) = exchange(addr, &exec);
    assert_eq!(status, 200, "{text}");
    let body = text.split("\r\n\r\n").nth(1).unwrap();
    let answer: serde_json::Value = serde_json::from_str(body).unwrap();
    post(
        "/api/fit",
        &json!({"scene": room(), "object": "nightstand", "mask": answer["mask"]}),
    )
}

#[test]
fn a_second_client_is_answered_while_a_first_computes() {
    let addr = serve();
    let fit = slow_fit(addr);
    let slow = std::thread::spawn(move || {
        let start = Instant::now();
        let (status, text, done) = exchange(addr, &fit);
        (status, text, done, start.elapsed())
    });
    // Long enough for the slow request to be read and under way.
    std::thread::sleep(Duration::from_millis(200));
    let asked = Instant::now();
    let (status, _, answered) = exchange(
        addr,
        b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(status, 200);
    let (slow_status, text, slow_done, took) = slow.join().unwrap();
    assert_eq!(slow_status, 200, "the slow request itself: {text}");
    assert!(
        answered < slow_done,
        "info took {:?}, waiting for the slow request ({took:?})",
        answered - asked
    );
}
