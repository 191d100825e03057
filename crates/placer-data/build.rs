//! Lists the embedded default dataset's val pairs so `embedded.rs` can
//! include them (there is no directory listing in `include_bytes!`).

use std::fmt::Write;
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/default/pairs/val");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut ids: Vec<String> = std::fs::read_dir(&dir)
        .expect("data/default/pairs/val exists in the repository")
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_str()
                .and_then(|n| n.strip_suffix(".json"))
                .map(String::from)
        })
        .collect();
    ids.sort();
    let mut code = String::from("pub(crate) const EMBEDDED_PAIRS: &[(&str, &str, &[u8])] = &[\n");
    for id in ids {
        let json = dir.join(format!("{id}.json"));
        let npy = dir.join(format!("{id}.npy"));
        writeln!(
            code,
            "    ({id:?}, include_str!({:?}), include_bytes!({:?})),",
            json.display(),
            npy.display()
        )
        .unwrap();
    }
    code.push_str("];\n");
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("embedded_pairs.rs");
    std::fs::write(out, code).unwrap();
}
