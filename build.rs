//! Embeds the shipped model (`models/default/`, written by `placer
//! bootstrap` and copied there; its classifier too, when there) when it is
//! present, so `placer suggest`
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
    let classifier = ["classifier/config.json", "classifier/model.bpk"];
    let code = if present {
        for f in files.iter().chain(&classifier) {
            println!("cargo:rerun-if-changed={}", dir.join(f).display());
        }
        // A model folder without a classifier ships without search.
        let embedded_classifier = if classifier.iter().all(|f| dir.join(f).exists()) {
            format!(
                "Some((include_bytes!({:?}), include_bytes!({:?})))",
                dir.join(classifier[0]).display(),
                dir.join(classifier[1]).display()
            )
        } else {
            "None".to_string()
        };
        format!(
            "pub const EMBEDDED_MODEL: Option<EmbeddedModel> = Some(EmbeddedModel {{ config: include_bytes!({:?}), weights: include_bytes!({:?}), categories: include_str!({:?}), classifier: {embedded_classifier} }});\n",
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
