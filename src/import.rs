//! `placer import`: rooms of other formats as placer-scene/1 (the work is
//! in `crates/placer-import`).

use anyhow::{Result, bail};

use crate::args::ImportArgs;

pub fn import(args: ImportArgs) -> Result<()> {
    bail!(
        "import {:?} {}: not built yet",
        args.format,
        args.input.display()
    )
}
