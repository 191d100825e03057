//! The page's files, compiled into the binary: only these names are served,
//! so no request can reach a file of the machine through a path.

use crate::api::Reply;

const ASSETS: [(&str, &str, &str); 5] = [
    (
        "/",
        "text/html; charset=utf-8",
        include_str!("../assets/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/app.js"),
    ),
    (
        "/api.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/api.js"),
    ),
    (
        "/draw.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/draw.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_str!("../assets/style.css"),
    ),
];

/// The asset at `path` (`/index.html` is `/`).
pub fn find(path: &str) -> Option<Reply> {
    let path = if path == "/index.html" { "/" } else { path };
    ASSETS
        .iter()
        .find(|(name, _, _)| *name == path)
        .map(|(_, content_type, text)| Reply {
            status: 200,
            content_type,
            body: text.as_bytes().to_vec(),
        })
}
