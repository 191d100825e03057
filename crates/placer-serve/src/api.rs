//! The routes: one request (method, path, body) in, one reply out, with no
//! sockets involved, so that every endpoint and refusal is tested directly.

use placer_scene::scene_to_json;
use placer_synth::ROOM_TYPES;
use serde_json::{Value, json};

use crate::app::App;
use crate::{annotate, assets, furnish, place};

/// What goes back: a status, a content type and the bytes.
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(value: &Value) -> Reply {
        Reply {
            status: 200,
            content_type: "application/json",
            body: value.to_string().into_bytes(),
        }
    }
}

/// A request refused: its status and the one line that says why.
#[derive(Debug)]
pub struct Refusal {
    pub status: u16,
    pub message: String,
}

impl Refusal {
    pub fn new(status: u16, message: impl Into<String>) -> Refusal {
        Refusal {
            status,
            message: message.into(),
        }
    }

    /// 400: what the request says is wrong.
    pub fn bad(message: impl Into<String>) -> Refusal {
        Refusal::new(400, message)
    }

    pub fn not_found(message: impl Into<String>) -> Refusal {
        Refusal::new(404, message)
    }
}

impl From<Refusal> for Reply {
    fn from(r: Refusal) -> Reply {
        // One line, as the command line prints its errors.
        let message = r.message.replace('\n', " ");
        Reply {
            status: r.status,
            content_type: "application/json",
            body: json!({ "error": message }).to_string().into_bytes(),
        }
    }
}

/// Answers one request. `path` may carry a query string (ignored).
pub fn handle(app: &App, method: &str, path: &str, body: &[u8]) -> Reply {
    let path = path.split(['?', '#']).next().unwrap_or("");
    match route(app, method, path, body) {
        Ok(reply) => reply,
        Err(refusal) => refusal.into(),
    }
}

fn route(app: &App, method: &str, path: &str, body: &[u8]) -> Result<Reply, Refusal> {
    if let Some(asset) = assets::find(path) {
        only(method, "GET")?;
        return Ok(asset);
    }
    let Some(rest) = path.strip_prefix("/api/") else {
        return Err(Refusal::not_found(format!("{path}: no such page")));
    };
    let (endpoint, id) = match rest.split_once('/') {
        Some((e, id)) => (e, Some(percent_decode(id)?)),
        None => (rest, None),
    };
    match (endpoint, id) {
        ("info", None) => only(method, "GET").map(|_| Reply::json(&info(app))),
        ("scenes", None) => only(method, "GET").map(|_| Reply::json(&scene_list(app))),
        ("scenes", Some(id)) => {
            only(method, "GET")?;
            let scene = app
                .scene(&id)
                .ok_or_else(|| Refusal::not_found(format!("scene {id:?}: no such scene")))?;
            Ok(Reply::json(&scene_to_json(scene)))
        }
        ("annotations", None) if method == "GET" => annotate::list(app).map(|v| Reply::json(&v)),
        ("annotations", None) => post(method, || annotate::save(app, body)),
        ("annotations", Some(id)) => {
            only(method, "GET")?;
            annotate::read(app, &id).map(|v| Reply::json(&v))
        }
        ("suggest", None) => post(method, || place::suggest(app, body)),
        ("exec", None) => post(method, || place::exec(app, body)),
        ("fit", None) => post(method, || place::fit(app, body)),
        ("next", None) => post(method, || furnish::next(app, body)),
        ("place", None) => post(method, || furnish::place(app, body)),
        _ => Err(Refusal::not_found(format!("{path}: no such endpoint"))),
    }
}

fn only(method: &str, allowed: &str) -> Result<(), Refusal> {
    if method == allowed {
        Ok(())
    } else {
        Err(Refusal::new(
            405,
            format!("method {method} not allowed here: use {allowed}"),
        ))
    }
}

fn post(method: &str, f: impl FnOnce() -> Result<Value, Refusal>) -> Result<Reply, Refusal> {
    only(method, "POST")?;
    f().map(|v| Reply::json(&v))
}

/// `%XX` escapes of a path segment decoded; a segment that does not decode
/// to UTF-8 is refused.
fn percent_decode(segment: &str) -> Result<String, Refusal> {
    let bytes = segment.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        match (
            bytes[i],
            bytes.get(i + 1).copied(),
            bytes.get(i + 2).copied(),
        ) {
            (b'%', Some(h), Some(l)) if hex(h).is_some() && hex(l).is_some() => {
                out.push((hex(h).unwrap_or(0) * 16 + hex(l).unwrap_or(0)) as u8);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).map_err(|_| Refusal::bad(format!("{segment}: not UTF-8 once decoded")))
}

fn info(app: &App) -> Value {
    let table = &app.model.placement().vocab.table;
    let categories: Vec<Value> = table
        .categories()
        .iter()
        .filter(|c| c.name != "door")
        .map(|c| json!({"name": c.name, "mean_size": c.mean_size, "room_types": c.room_types, "holds_humans": c.holds_humans}))
        .collect();
    json!({
        "version": env!("CARGO_PKG_VERSION"),
        "model": app.model_name,
        "synthesis": match app.model.synth() {
            Ok(_) => json!(true),
            Err(why) => json!({"missing": why.to_string()}),
        },
        "annotations": app.annotations.as_ref().map(|p| p.display().to_string()),
        "categories": categories,
        "room_types": ROOM_TYPES,
        "resolution": placer_scene::DEFAULT_RESOLUTION,
        "max_body_bytes": crate::MAX_BODY_BYTES,
    })
}

fn scene_list(app: &App) -> Value {
    let scenes: Vec<Value> = app
        .scenes()
        .iter()
        .map(|l| {
            json!({"id": l.scene.id, "room_type": l.scene.room_type, "objects": l.scene.objects.len(), "source": l.source})
        })
        .collect();
    json!({ "scenes": scenes })
}
