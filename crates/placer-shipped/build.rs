//! Embeds the shipped model (`models/default/` at the repository's root; its
//! classifier, its voters, its templates and its synthesis files too, when
//! there) when it is present.

use std::path::Path;

/// `include_bytes!(path)` of each of the files when all are present, else
/// `None`; a file marked `true` is embedded as text (`include_str!`).
fn included(dir: &Path, files: &[(&str, bool)]) -> Option<Vec<String>> {
    if !files.iter().all(|(f, _)| dir.join(f).exists()) {
        return None;
    }
    Some(
        files
            .iter()
            .map(|(f, text)| {
                let macro_name = if *text {
                    "include_str"
                } else {
                    "include_bytes"
                };
                format!("{macro_name}!({:?})", dir.join(f).display())
            })
            .collect(),
    )
}

/// `Some(wrap(included files))` when all are present, else `None`, as code.
fn embedded_files(
    dir: &Path,
    files: &[(&str, bool)],
    wrap: impl Fn(&[String]) -> String,
) -> String {
    included(dir, files).map_or("None".to_string(), |p| format!("Some({})", wrap(&p)))
}

/// `Some((include_str!(vote.json), &[(config, weights), ...]))` of a voting
/// model: `voters/1/`, `voters/2/`, … up to the first one missing.
fn embedded_vote(dir: &Path) -> String {
    println!("cargo:rerun-if-changed={}", dir.join("vote.json").display());
    let files = [("config.json", false), ("model.bpk", false)];
    let mut voters = Vec::new();
    for i in 1.. {
        let voter = dir.join("voters").join(i.to_string());
        println!("cargo:rerun-if-changed={}", voter.display());
        for (f, _) in &files {
            println!("cargo:rerun-if-changed={}", voter.join(f).display());
        }
        match included(&voter, &files) {
            Some(p) => voters.push(format!("({}, {})", p[0], p[1])),
            None => break,
        }
    }
    embedded_files(dir, &[("vote.json", true)], |p| {
        format!("({}, &[{}])", p[0], voters.join(", "))
    })
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default");
    println!("cargo:rerun-if-changed={}", dir.display());
    // A binary judges with `classifier/` alone: a shipped folder of several
    // judges would answer otherwise than `--model` on the same folder.
    assert!(
        !dir.join("judges").exists(),
        "models/default/judges/: further judges are not embedded; ship classifier/ alone"
    );
    let generator = [
        ("generator/config.json", false),
        ("generator/model.bpk", false),
        ("categories.json", true),
    ];
    let classifier = [
        ("classifier/config.json", false),
        ("classifier/model.bpk", false),
    ];
    let synth = [
        ("next-category/config.json", false),
        ("next-category/model.bpk", false),
        ("sizes.json", true),
    ];
    for (f, _) in generator.iter().chain(&classifier).chain(&synth) {
        println!("cargo:rerun-if-changed={}", dir.join(f).display());
    }
    // A model folder without a classifier ships without search, and one
    // without the synthesis files cannot furnish rooms.
    let classifier = embedded_files(&dir, &classifier, |p| format!("({}, {})", p[0], p[1]));
    let synth = embedded_files(&dir, &synth, |p| {
        format!(
            "EmbeddedSynth {{ config: {}, weights: {}, sizes: {} }}",
            p[0], p[1], p[2]
        )
    });
    let vote = embedded_vote(&dir);
    println!(
        "cargo:rerun-if-changed={}",
        dir.join("templates.json").display()
    );
    let templates = embedded_files(&dir, &[("templates.json", true)], |p| p[0].clone());
    let model = embedded_files(&dir, &generator, |p| {
        format!(
            "EmbeddedModel {{ config: {}, weights: {}, categories: {}, classifier: {classifier}, synth: {synth}, vote: {vote}, templates: {templates} }}",
            p[0], p[1], p[2]
        )
    });
    let code = format!(
        "/// The shipped model, when the build found one (a `static`: a `const`\n/// would put a copy of its bytes into every crate that names it).\npub static EMBEDDED_MODEL: Option<EmbeddedModel> = {model};\n"
    );
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("embedded_model.rs");
    std::fs::write(out, code).unwrap();
}
