//! Embeds the shipped model (`models/default/`, written by `placer
//! bootstrap` and copied there) when it is present, so `placer suggest`
//! works from the binary alone; a build without it still works and says so
//! when a model is needed.

use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/default");
    println!("cargo:rerun-if-changed={}", dir.display());
    let files = [
        "generator/config.json",
        "generator/model.bpk",
        "categories.json",
    ];
    let present = files.iter().all(|f| dir.join(f).exists());
    let code = if present {
        for f in files {
            println!("cargo:rerun-if-changed={}", dir.join(f).display());
        }
        format!(
            "pub const EMBEDDED_MODEL: Option<EmbeddedModel> = Some(EmbeddedModel {{ config: include_bytes!({:?}), weights: include_bytes!({:?}), categories: include_str!({:?}) }});\n",
            dir.join(files[0]).display(),
            dir.join(files[1]).display(),
            dir.join(files[2]).display()
        )
    } else {
        "pub const EMBEDDED_MODEL: Option<EmbeddedModel> = None;\n".to_string()
    };
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("embedded_model.rs");
    std::fs::write(out, code).unwrap();
}
