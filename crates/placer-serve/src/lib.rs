//! `placer serve`: a local web app to see a room, ask for and edit the
//! program that places an object, annotate where it may go, and furnish a
//! room one piece at a time; and the JSON API it runs on (`docs/serve.md`).
//!
//! The routes ([`api::handle`]) are plain functions of a request; this file
//! only moves requests between them and the socket (`http`, which caps
//! every line, head and body it reads), and refuses what a server on a
//! user's machine should refuse before any work is done: bodies over
//! [`MAX_BODY_BYTES`], requests naming another host (DNS rebinding) and
//! posts that are not JSON (cross-site forms).

pub mod annotate;
pub mod api;
pub mod app;
mod assets;
pub mod furnish;
mod http;
pub mod place;
pub mod wire;

use std::net::{SocketAddr, TcpListener};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

pub use api::{Refusal, Reply, handle};
pub use app::{App, Listed};
pub use http::{MAX_HEAD_BYTES, MAX_LINE_BYTES, READ_TIMEOUT, REQUEST_DEADLINE};

use http::{Head, Incoming, Slot};

/// The largest request body read; a larger one gets 413 unread.
pub const MAX_BODY_BYTES: usize = 5 * 1024 * 1024;

/// A bound server, not yet answering.
pub struct Server {
    listener: TcpListener,
    addr: SocketAddr,
}

impl Server {
    /// Binds `host:port` (port 0: any free port).
    pub fn bind(host: &str, port: u16) -> Result<Server, String> {
        let listener = TcpListener::bind((host, port))
            .map_err(|e| format!("cannot listen on {host}:{port}: {e}"))?;
        let addr = listener
            .local_addr()
            .map_err(|e| format!("{host}:{port}: {e}"))?;
        Ok(Server { listener, addr })
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Answers requests until the process ends (or the listener fails):
    /// connections are read on their own threads, and the requests read
    /// are answered here, one at a time.
    pub fn run(&self, app: &App) -> Result<(), String> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Incoming>(http::MAX_CONNECTIONS);
        let open = Arc::new(AtomicUsize::new(0));
        let addr = self.addr;
        std::thread::scope(|scope| {
            let accepting = scope.spawn(move || -> Result<(), String> {
                for stream in self.listener.incoming() {
                    let stream = stream.map_err(|e| format!("accepting a request: {e}"))?;
                    let Some(slot) = Slot::take(&open) else {
                        http::refuse_busy(stream);
                        continue;
                    };
                    let tx = tx.clone();
                    std::thread::spawn(move || {
                        let admit = |head: &Head| admit(addr, head);
                        if let Some(incoming) = http::read_request(stream, slot, admit) {
                            let _ = tx.send(incoming);
                        }
                    });
                }
                Ok(())
            });
            for incoming in rx {
                let reply = answer(app, &incoming);
                incoming.answer(reply);
            }
            accepting
                .join()
                .unwrap_or_else(|_| Err("the accepting thread failed".into()))
        })
    }
}

/// The reply to an admitted request. A panic is a bug, but one request's
/// bug must not end the server for every other.
fn answer(app: &App, incoming: &Incoming) -> Reply {
    catch_unwind(AssertUnwindSafe(|| {
        handle(app, &incoming.method, &incoming.url, &incoming.body)
    }))
    .unwrap_or_else(|_| Refusal::new(500, "internal error (a bug: please report it)").into())
}

/// Checks a request's head before its body is read: the host (on a
/// loopback address, loopback names only), a post's content type, and the
/// body's declared length, which is returned.
fn admit(addr: SocketAddr, head: &Head) -> Result<usize, Refusal> {
    if addr.ip().is_loopback() {
        let host = head.header("Host").unwrap_or_default();
        if !is_loopback_host(host) {
            return Err(Refusal::new(
                403,
                format!("Host {host:?}: this server answers loopback names only"),
            ));
        }
    }
    if head.method == "POST" {
        let content_type = head.header("Content-Type").unwrap_or_default();
        if !content_type.starts_with("application/json") {
            return Err(Refusal::new(
                415,
                format!("Content-Type {content_type:?}: post application/json"),
            ));
        }
    }
    if head.header("Transfer-Encoding").is_some() {
        return Err(Refusal::new(
            411,
            "Transfer-Encoding is not accepted: send a Content-Length",
        ));
    }
    let length = match head.header("Content-Length") {
        None => 0,
        Some(text) => text
            .parse::<u64>()
            .map_err(|_| Refusal::bad(format!("Content-Length {text:?}: not a byte count")))?,
    };
    if length > MAX_BODY_BYTES as u64 {
        return Err(too_large());
    }
    Ok(length as usize)
}

fn too_large() -> Refusal {
    Refusal::new(
        413,
        format!("request body over {MAX_BODY_BYTES} bytes (5 MB)"),
    )
}

/// `localhost`, `127.0.0.1`, `[::1]`, with or without a port.
fn is_loopback_host(host: &str) -> bool {
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or(""),
        None => host.rsplit_once(':').map_or(host, |(name, _)| name),
    };
    name.eq_ignore_ascii_case("localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}
