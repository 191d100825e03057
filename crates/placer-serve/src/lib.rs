//! `placer serve`: a local web app to see a room, ask for and edit the
//! program that places an object, annotate where it may go, and furnish a
//! room one piece at a time; and the JSON API it runs on (`docs/serve.md`).
//!
//! The routes ([`api::handle`]) are plain functions of a request; this file
//! only moves requests between them and the socket, and refuses what a
//! server on a user's machine should refuse before any work is done: bodies
//! over [`MAX_BODY_BYTES`], requests naming another host (DNS rebinding)
//! and posts that are not JSON (cross-site forms).

pub mod annotate;
pub mod api;
pub mod app;
mod assets;
pub mod furnish;
pub mod place;
pub mod wire;

use std::io::Read;
use std::net::SocketAddr;
use std::panic::{AssertUnwindSafe, catch_unwind};

pub use api::{Refusal, Reply, handle};
pub use app::{App, Listed};

/// The largest request body read; a larger one gets 413 unread.
pub const MAX_BODY_BYTES: usize = 5 * 1024 * 1024;

/// A bound server, not yet answering.
pub struct Server {
    http: tiny_http::Server,
    addr: SocketAddr,
}

impl Server {
    /// Binds `host:port` (port 0: any free port).
    pub fn bind(host: &str, port: u16) -> Result<Server, String> {
        let http = tiny_http::Server::http((host, port))
            .map_err(|e| format!("cannot listen on {host}:{port}: {e}"))?;
        let addr = http
            .server_addr()
            .to_ip()
            .ok_or_else(|| format!("{host}:{port}: not an IP address"))?;
        Ok(Server { http, addr })
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Answers requests, one at a time, until the process ends (or the
    /// listener fails).
    pub fn run(&self, app: &App) -> Result<(), String> {
        loop {
            let request = self
                .http
                .recv()
                .map_err(|e| format!("accepting a request: {e}"))?;
            self.answer(app, request);
        }
    }

    fn answer(&self, app: &App, mut request: tiny_http::Request) {
        let method = request.method().as_str().to_string();
        let url = request.url().to_string();
        let reply = match self.admit(&mut request) {
            Err(refusal) => refusal.into(),
            // A panic is a bug, but one request's bug must not end the
            // server for every other.
            Ok(body) => catch_unwind(AssertUnwindSafe(|| handle(app, &method, &url, &body)))
                .unwrap_or_else(|_| {
                    Refusal::new(500, "internal error (a bug: please report it)").into()
                }),
        };
        let header = |name: &str, value: &str| {
            tiny_http::Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
        };
        let response = tiny_http::Response::from_data(reply.body)
            .with_status_code(reply.status)
            .with_header(header("Content-Type", reply.content_type))
            .with_header(header("Cache-Control", "no-store"))
            .with_header(header("X-Content-Type-Options", "nosniff"))
            .with_header(header(
                "Content-Security-Policy",
                "default-src 'self'; img-src 'self' data:",
            ));
        // The client may have gone; nothing to tell it then.
        let _ = request.respond(response);
    }

    /// The request's body, once its host, type and length are acceptable.
    fn admit(&self, request: &mut tiny_http::Request) -> Result<Vec<u8>, Refusal> {
        let header = |name: &'static str| {
            request
                .headers()
                .iter()
                .find(|h| h.field.equiv(name))
                .map(|h| h.value.as_str().to_string())
        };
        if self.addr.ip().is_loopback() {
            let host = header("Host").unwrap_or_default();
            if !is_loopback_host(&host) {
                return Err(Refusal::new(
                    403,
                    format!("Host {host:?}: this server answers loopback names only"),
                ));
            }
        }
        if *request.method() == tiny_http::Method::Post {
            let content_type = header("Content-Type").unwrap_or_default();
            if !content_type.starts_with("application/json") {
                return Err(Refusal::new(
                    415,
                    format!("Content-Type {content_type:?}: post application/json"),
                ));
            }
        }
        if request.body_length().is_some_and(|n| n > MAX_BODY_BYTES) {
            return Err(too_large());
        }
        let mut body = Vec::new();
        request
            .as_reader()
            .take(MAX_BODY_BYTES as u64 + 1)
            .read_to_end(&mut body)
            .map_err(|e| Refusal::bad(format!("reading the request body: {e}")))?;
        if body.len() > MAX_BODY_BYTES {
            return Err(too_large());
        }
        Ok(body)
    }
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
