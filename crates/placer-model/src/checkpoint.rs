//! Checkpoint directories: `config.json` (format version, model kind, the `#[derive(Config)]`
//! model config and the training config), `model.bpk` (Burn burnpack weights, in single or,
//! for a shipped model, half precision: they load either way),
//! `optimizer.bpk` (Adam state, training checkpoints only) and `progress.json` (epochs done and
//! per-epoch reports, for resuming). Every failure is a [`ModelError`], never a panic.

use std::path::Path;

use burn::module::{Module, ModuleMapper, Param};
use burn::prelude::Device;
use burn::store::ModuleRecord;
use burn::tensor::{DType, Tensor};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use placer_scene::{io_at, temp_sibling};

use crate::error::{ModelError, Result};

/// Version of the checkpoint layout this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Config file name inside a checkpoint directory.
pub const CONFIG_FILE: &str = "config.json";
/// Weight file name inside a checkpoint directory.
pub const MODEL_FILE: &str = "model.bpk";
/// Optimizer state file name.
pub const OPTIMIZER_FILE: &str = "optimizer.bpk";
/// Training progress file name.
pub const PROGRESS_FILE: &str = "progress.json";
/// Weights of the epoch with the best validation loss (early stopping).
pub const BEST_MODEL_FILE: &str = "best.bpk";

#[derive(Serialize, Deserialize)]
struct Envelope<C> {
    format_version: u32,
    kind: String,
    model: C,
    #[serde(default)]
    train: Option<serde_json::Value>,
}

/// Writes `config.json` atomically (temp file + rename) so a crash never leaves half a config.
pub(crate) fn write_config<C: Serialize>(
    dir: &Path,
    kind: &str,
    model: &C,
    train: Option<serde_json::Value>,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    let env = Envelope {
        format_version: FORMAT_VERSION,
        kind: kind.to_string(),
        model,
        train,
    };
    let text = serde_json::to_string_pretty(&env).expect("configs serialise");
    write_atomic(&dir.join(CONFIG_FILE), text.as_bytes())
}

pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(placer_scene::write_atomically(path, bytes)?)
}

/// Has `save` write a file Burn's way to a temporary sibling of `path`, then renames it into
/// place, so a crash mid-save never leaves a truncated checkpoint file.
pub(crate) fn save_via_temp<E: std::fmt::Debug>(
    path: &Path,
    save: impl FnOnce(&Path) -> std::result::Result<(), E>,
) -> Result<()> {
    let tmp = temp_sibling(path);
    let saved = save(&tmp)
        .map_err(|e| ModelError::Weights {
            path: path.to_path_buf(),
            message: format!("{e:?}"),
        })
        .and_then(|()| Ok(std::fs::rename(&tmp, path).map_err(io_at(path))?));
    if saved.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    saved
}

/// Reads and checks `config.json`: presence, JSON, version, kind.
pub(crate) fn read_config<C: DeserializeOwned>(
    dir: &Path,
    kind: &str,
) -> Result<(C, Option<serde_json::Value>)> {
    let path = dir.join(CONFIG_FILE);
    if !path.exists() {
        return Err(ModelError::MissingFile { path });
    }
    let text = placer_scene::read_document(&path)?;
    parse_config(&text, &path, kind)
}

/// The `kind` a checkpoint's `config.json` names.
pub(crate) fn checkpoint_kind(dir: &Path) -> Result<String> {
    let path = dir.join(CONFIG_FILE);
    if !path.exists() {
        return Err(ModelError::MissingFile { path });
    }
    let text = placer_scene::read_document(&path)?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| ModelError::BadConfig {
            path: path.clone(),
            message: e.to_string(),
        })?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some(kind) => Ok(kind.to_string()),
        None => Err(ModelError::BadConfig {
            path,
            message: "no \"kind\"".into(),
        }),
    }
}

/// Checks the text of a `config.json` (read from `path`, or embedded and named by it):
/// JSON, version, kind.
pub(crate) fn parse_config<C: DeserializeOwned>(
    text: &str,
    path: &Path,
    kind: &str,
) -> Result<(C, Option<serde_json::Value>)> {
    let bad = |message: String| ModelError::BadConfig {
        path: path.to_path_buf(),
        message,
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    let found = value
        .get("format_version")
        .and_then(|v| v.as_u64())
        .ok_or_else(|| bad("no format_version".into()))?;
    let dir = path.parent().unwrap_or(path).to_path_buf();
    if found != FORMAT_VERSION as u64 {
        return Err(ModelError::WrongVersion {
            path: dir,
            found: found as u32,
            expected: FORMAT_VERSION,
        });
    }
    let found_kind = value
        .get("kind")
        .and_then(|v| v.as_str())
        .unwrap_or("unknown");
    if found_kind != kind {
        return Err(ModelError::WrongKind {
            path: dir,
            found: found_kind.into(),
            expected: kind.into(),
        });
    }
    if let Some(model) = value.get("model") {
        check_model_fields(model).map_err(bad)?;
    }
    let env: Envelope<C> = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
    Ok((env.model, env.train))
}

/// The ranges of a model config's sizes, checked before a model is built
/// from them: a size past its range (`d_model: 2^40`) would ask for more
/// memory than any machine has, and heads that do not divide the width
/// would stop the attention layers. Far above every model this project
/// trains (widths of 64 to 128).
const MODEL_FIELD_RANGES: &[(&str, u64, u64)] = &[
    ("num_categories", 1, 4096),
    ("num_room_types", 1, 256),
    ("num_classes", 1, 4096),
    ("d_model", 1, 1024),
    ("n_heads", 1, 64),
    ("d_ff", 1, 8192),
    ("encoder_layers", 1, 16),
    ("decoder_layers", 1, 16),
    ("category_dim", 1, 1024),
    ("max_structure_len", 1, 255),
];

/// Checks the sizes of a config's `model` object against
/// [`MODEL_FIELD_RANGES`], and that `n_heads` divides `d_model`; the
/// encoder's sizes may be flat or nested under `encoder`
/// ([`crate::encoder::flat_or_nested`]).
fn check_model_fields(model: &serde_json::Value) -> std::result::Result<(), String> {
    let field = |name: &str| match model.get(name) {
        Some(v) => Some((v, format!("model.{name}"))),
        None => model
            .get("encoder")
            .and_then(|e| e.get(name))
            .map(|v| (v, format!("model.encoder.{name}"))),
    };
    for &(name, low, high) in MODEL_FIELD_RANGES {
        let Some((v, at)) = field(name) else { continue };
        match v.as_u64() {
            Some(n) if (low..=high).contains(&n) => {}
            _ => return Err(format!("{at}: must be {low} to {high}, got {v}")),
        }
    }
    let size = |name: &str| field(name).and_then(|(v, at)| Some((v.as_u64()?, at)));
    if let (Some((d, d_at)), Some((h, h_at))) = (size("d_model"), size("n_heads"))
        && d % h != 0
    {
        return Err(format!("{h_at}: {h} does not divide {d_at} {d}"));
    }
    Ok(())
}

/// Saves weights atomically.
pub(crate) fn save_weights<M: Module>(dir: &Path, model: &M) -> Result<()> {
    save_weights_as(dir, MODEL_FILE, model)
}

/// Saves weights atomically as `file` in `dir`.
pub(crate) fn save_weights_as<M: Module>(dir: &Path, file: &str, model: &M) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    save_via_temp(&dir.join(file), |tmp| model.clone().save_file(tmp))
}

/// Saves weights atomically with every float parameter stored in half
/// precision (half the file; the model computes in single precision
/// again once loaded).
pub(crate) fn save_weights_half<M: Module>(dir: &Path, model: &M) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    let half = model.clone().map(&mut CastFloats(DType::F16));
    save_via_temp(&dir.join(MODEL_FILE), |tmp| half.save_file(tmp))
}

/// Casts every float parameter of a module to one dtype.
struct CastFloats(DType);

impl ModuleMapper for CastFloats {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let dtype = self.0;
        param.map(|t| t.cast(dtype))
    }
}

/// Loads weights into `model` (freshly initialised from the saved config).
pub(crate) fn load_weights<M: Module>(dir: &Path, model: M, device: &Device) -> Result<M> {
    load_weights_from(dir, MODEL_FILE, model, device)
}

/// Loads the weights saved as `file` in `dir` into `model`.
pub(crate) fn load_weights_from<M: Module>(
    dir: &Path,
    file: &str,
    model: M,
    _device: &Device,
) -> Result<M> {
    let path = dir.join(file);
    if !path.exists() {
        return Err(ModelError::MissingFile { path });
    }
    let bytes = std::fs::read(&path).map_err(io_at(&path))?;
    load_weights_bytes(&bytes, &path, model)
}

/// Loads burnpack `bytes` (named `origin` in errors) into `model`.
pub(crate) fn load_weights_bytes<M: Module>(bytes: &[u8], origin: &Path, model: M) -> Result<M> {
    let weights = |message: String| ModelError::Weights {
        path: origin.to_path_buf(),
        message,
    };
    let record = single_precision(bytes)
        .map_err(|e| weights(e.to_string()))
        .and_then(|b| ModuleRecord::from_bytes(b).map_err(|e| weights(format!("{e:?}"))))?;
    model
        .try_load_record(record)
        .map_err(|e| weights(format!("{e:?}")))
}

/// The burnpack `bytes` repacked into a fresh buffer, every half-precision
/// tensor (a shipped model's) widened to single precision a slice at a
/// time. A record read from the bytes as they come (a model embedded in
/// the binary) loaded far more slowly than this, and Burn's own cast on
/// load goes one number at a time.
fn single_precision(bytes: &[u8]) -> std::result::Result<burn::tensor::Bytes, burn_pack::Error> {
    use half::slice::HalfFloatSliceExt;
    let reader = burn_pack::Reader::from_bytes(burn_pack::Bytes::from_bytes_vec(bytes.to_vec()))?;
    let mut tensors = Vec::new();
    for t in reader.into_tensors()? {
        let (name, dtype, shape, id, data) = t.into_parts()?;
        let t = if dtype == DType::F16 {
            let half: Vec<half::f16> = data
                .chunks_exact(2)
                .map(|b| half::f16::from_le_bytes([b[0], b[1]]))
                .collect();
            let mut wide = vec![0f32; half.len()];
            half.convert_to_f32_slice(&mut wide);
            let raw: Vec<u8> = wide.iter().flat_map(|v| v.to_le_bytes()).collect();
            burn_pack::Tensor::new(
                name,
                DType::F32,
                shape,
                id,
                burn_pack::Bytes::from_bytes_vec(raw),
            )
        } else {
            burn_pack::Tensor::new(name, dtype, shape, id, data)
        };
        tensors.push(t);
    }
    burn_pack::Writer::new(tensors).into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::GeneratorConfig;

    fn generator_config(edit: impl FnOnce(&mut serde_json::Value)) -> Result<GeneratorConfig> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default/generator");
        let text = std::fs::read_to_string(dir.join(CONFIG_FILE)).unwrap();
        let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
        edit(&mut value["model"]);
        parse_config::<GeneratorConfig>(&value.to_string(), &dir.join(CONFIG_FILE), "generator")
            .map(|(c, _)| c)
    }

    #[test]
    fn model_sizes_out_of_range_are_refused_at_load() {
        assert!(generator_config(|_| {}).is_ok());
        for (field, value, needle) in [
            ("d_model", serde_json::json!(1u64 << 40), "model.d_model"),
            ("n_heads", serde_json::json!(3), "does not divide"),
            ("n_heads", serde_json::json!(0), "model.n_heads"),
            ("d_ff", serde_json::json!(-1), "model.d_ff"),
            (
                "encoder_layers",
                serde_json::json!(100000),
                "model.encoder_layers",
            ),
            (
                "max_structure_len",
                serde_json::json!(1.5),
                "model.max_structure_len",
            ),
        ] {
            let e = generator_config(|m| m[field] = value)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle) && !e.contains('\n'), "{field}: {e}");
        }
    }

    #[test]
    fn nested_encoder_sizes_are_checked_too() {
        let nest = |m: &mut serde_json::Value| {
            let d_model = m.as_object_mut().unwrap().remove("d_model").unwrap();
            let n_heads = m.as_object_mut().unwrap().remove("n_heads").unwrap();
            m["encoder"] = serde_json::json!({"d_model": d_model, "n_heads": n_heads});
        };
        let e = generator_config(|m| {
            nest(m);
            m["encoder"]["d_model"] = serde_json::json!(1u64 << 40);
        })
        .unwrap_err();
        assert!(e.to_string().contains("model.encoder.d_model"), "{e}");
        let e = generator_config(|m| {
            nest(m);
            m["encoder"]["n_heads"] = serde_json::json!(3);
        })
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("model.encoder.n_heads: 3 does not divide model.encoder.d_model"),
            "{e}"
        );
    }

    #[test]
    fn the_activation_is_read_and_defaults_to_gelu_for_older_checkpoints() {
        use crate::nn::Activation;
        let old = generator_config(|_| {}).unwrap();
        assert_eq!(old.encoder.activation, Activation::Gelu);
        let relu = generator_config(|m| m["activation"] = serde_json::json!("Relu")).unwrap();
        assert_eq!(relu.encoder.activation, Activation::Relu);
        let e = generator_config(|m| m["activation"] = serde_json::json!("Tanh")).unwrap_err();
        assert!(e.to_string().contains("Tanh"), "{e}");
    }
}
