//! The HTTP/1.1 that `placer serve` speaks, read by hand so that no request
//! costs more than its limits: a request line or header line of at most
//! [`MAX_LINE_BYTES`], a head of at most [`MAX_HEAD_BYTES`], a body of at
//! most [`crate::MAX_BODY_BYTES`], each read within [`READ_TIMEOUT`]. One
//! request per connection (`Connection: close`): a body that is refused is
//! never drained by its declared length, the connection is closed instead.
//!
//! Each connection is read on its own thread, so a slow or silent client
//! holds up no other; the requests read are answered by the server's
//! workers ([`crate::WORKERS`]), in the order they arrived.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::api::{Refusal, Reply};

/// Longest request line or header line, in bytes.
pub const MAX_LINE_BYTES: usize = 8 * 1024;
/// Longest request head (request line and headers), in bytes.
pub const MAX_HEAD_BYTES: usize = 64 * 1024;
/// Most header lines of one request.
pub const MAX_HEADERS: usize = 100;
/// How long a client may take to send each part of its request, and to
/// take its answer.
pub const READ_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a whole request may take to arrive (a client that trickles it
/// a byte at a time is cut off here).
pub const REQUEST_DEADLINE: Duration = Duration::from_secs(30);
/// Connections read or waiting for an answer at once; one more gets 503.
pub const MAX_CONNECTIONS: usize = 64;

/// A request read whole and admitted, with its connection.
pub struct Incoming {
    pub method: String,
    pub url: String,
    pub body: Vec<u8>,
    stream: TcpStream,
    _slot: Slot,
}

impl Incoming {
    /// Sends `reply` and closes the connection.
    pub fn answer(self, reply: Reply) {
        send(&self.stream, &reply);
    }
}

/// One of [`MAX_CONNECTIONS`], given back when dropped.
pub struct Slot(Arc<AtomicUsize>);

impl Slot {
    /// A slot of `count`, if one is free.
    pub fn take(count: &Arc<AtomicUsize>) -> Option<Slot> {
        let before = count.fetch_add(1, Ordering::SeqCst);
        let slot = Slot(count.clone());
        (before < MAX_CONNECTIONS).then_some(slot)
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// What a request's head says.
pub struct Head {
    pub method: String,
    pub url: String,
    headers: Vec<(String, String)>,
}

impl Head {
    /// The first header named `name` (any case).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// Reads one request from `stream`; `admit` checks its head and returns
/// the body length it accepts. A refused or broken request is answered
/// here, on the reading thread; an admitted one is returned.
pub fn read_request(
    stream: TcpStream,
    slot: Slot,
    admit: impl FnOnce(&Head) -> Result<usize, Refusal>,
) -> Option<Incoming> {
    let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
    let _ = stream.set_write_timeout(Some(READ_TIMEOUT));
    let Ok(reading) = stream.try_clone() else {
        return None;
    };
    let mut reader = BufReader::new(Deadline {
        inner: reading,
        until: Instant::now() + REQUEST_DEADLINE,
    });
    let read = read_head(&mut reader).and_then(|head| {
        let length = admit(&head)?;
        if head
            .header("Expect")
            .is_some_and(|e| e.eq_ignore_ascii_case("100-continue"))
        {
            let _ = (&stream).write_all(b"HTTP/1.1 100 Continue\r\n\r\n");
        }
        let mut body = vec![0; length];
        reader.read_exact(&mut body).map_err(read_failure)?;
        Ok((head, body))
    });
    match read {
        Ok((head, body)) => Some(Incoming {
            method: head.method,
            url: head.url,
            body,
            stream,
            _slot: slot,
        }),
        Err(refusal) => {
            // An empty connection (a browser's spare one) needs no answer.
            if refusal.status != 0 {
                send(&stream, &refusal.into());
            }
            None
        }
    }
}

/// A reader that times out once `until` has passed.
struct Deadline<R> {
    inner: R,
    until: Instant,
}

impl<R: Read> Read for Deadline<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if Instant::now() >= self.until {
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        self.inner.read(buf)
    }
}

fn read_failure(e: std::io::Error) -> Refusal {
    use std::io::ErrorKind::{TimedOut, UnexpectedEof, WouldBlock};
    match e.kind() {
        WouldBlock | TimedOut => Refusal::new(
            408,
            format!(
                "the request was not received in time ({} s a read, {} s in all)",
                READ_TIMEOUT.as_secs(),
                REQUEST_DEADLINE.as_secs()
            ),
        ),
        UnexpectedEof => Refusal::bad("the connection closed before the request ended"),
        _ => Refusal::bad(format!("reading the request: {e}")),
    }
}

/// The request line and headers, each line capped.
fn read_head(reader: &mut impl BufRead) -> Result<Head, Refusal> {
    let mut budget = MAX_HEAD_BYTES;
    let first = match read_line(reader, &mut budget)? {
        Some(line) => line,
        // Closed before a byte was sent: nothing to answer.
        None => return Err(Refusal::new(0, "")),
    };
    let mut parts = first.split(' ');
    let (Some(method), Some(url), Some(version), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(Refusal::bad("malformed request line"));
    };
    if !version.starts_with("HTTP/1.") || method.is_empty() || !url.starts_with('/') {
        return Err(Refusal::bad("malformed request line"));
    }
    let mut headers = Vec::new();
    loop {
        let line = read_line(reader, &mut budget)?
            .ok_or_else(|| Refusal::bad("the connection closed before the request ended"))?;
        if line.is_empty() {
            break;
        }
        if headers.len() == MAX_HEADERS {
            return Err(Refusal::new(
                431,
                format!("more than {MAX_HEADERS} header lines"),
            ));
        }
        let (name, value) = line
            .split_once(':')
            .ok_or_else(|| Refusal::bad("malformed header line"))?;
        headers.push((name.trim().to_string(), value.trim().to_string()));
    }
    Ok(Head {
        method: method.to_string(),
        url: url.to_string(),
        headers,
    })
}

/// One line without its `\r\n`; `None` at a clean end of the stream. No
/// more than [`MAX_LINE_BYTES`] (and what is left of `budget`) is read.
fn read_line(reader: &mut impl BufRead, budget: &mut usize) -> Result<Option<String>, Refusal> {
    let cap = MAX_LINE_BYTES.min(*budget);
    let mut line = Vec::new();
    reader
        .by_ref()
        .take(cap as u64 + 1)
        .read_until(b'\n', &mut line)
        .map_err(read_failure)?;
    if line.is_empty() {
        return Ok(None);
    }
    if line.last() != Some(&b'\n') {
        if line.len() > cap {
            return Err(Refusal::new(
                431,
                format!(
                    "a request line or header line over {MAX_LINE_BYTES} bytes, or a head over {MAX_HEAD_BYTES}"
                ),
            ));
        }
        return Err(Refusal::bad(
            "the connection closed before the request ended",
        ));
    }
    *budget -= line.len();
    while matches!(line.last(), Some(b'\n' | b'\r')) {
        line.pop();
    }
    String::from_utf8(line)
        .map(Some)
        .map_err(|_| Refusal::bad("a request line or header that is not UTF-8"))
}

/// The headers every answer carries.
const SECURITY_HEADERS: &str = "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n\
     Content-Security-Policy: default-src 'self'; img-src 'self' data:\r\nConnection: close\r\n";

/// Writes `reply` and closes the connection. What the client still sends
/// is read for a moment into a small buffer and dropped (so the close does
/// not reset the answer away), never by the length it declared.
fn send(stream: &TcpStream, reply: &Reply) {
    let head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\n{SECURITY_HEADERS}\r\n",
        reply.status,
        reason(reply.status),
        reply.content_type,
        reply.body.len()
    );
    let mut out = stream;
    // The client may have gone; nothing to tell it then.
    if out.write_all(head.as_bytes()).is_err() || out.write_all(&reply.body).is_err() {
        return;
    }
    let _ = out.flush();
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
    let mut sink = [0u8; 16 * 1024];
    let (mut left, until) = (1usize << 20, Instant::now() + Duration::from_secs(1));
    while left > 0 && Instant::now() < until {
        match (&mut &*stream).read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(n) => left = left.saturating_sub(n),
        }
    }
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Content Too Large",
        415 => "Unsupported Media Type",
        422 => "Unprocessable Content",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "Status",
    }
}

/// Answers a connection that found no free slot, on the accepting thread
/// (briefly: the write times out fast).
pub fn refuse_busy(stream: TcpStream) {
    let _ = stream.set_write_timeout(Some(Duration::from_secs(1)));
    send(
        &stream,
        &Refusal::new(503, "too many connections at once; try again").into(),
    );
}
