//! Checkpoints of one architecture averaged weight by weight: a model
//! trained on with a constant learning rate moves from epoch to epoch
//! among nearby solutions, and their mean decodes as one model.

use std::path::Path;

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::prelude::*;

use crate::api::Trained;
use crate::checkpoint::{CONFIG_FILE, save_weights, write_atomic};
use crate::error::{ModelError, Result};
use crate::train::Task;
use crate::{ClsTask, GenTask, backend};

/// Every float parameter, flattened, in visiting order.
struct Collect(Vec<Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.push(param.val().flatten::<1>(0, D - 1));
    }
}

/// Puts the collected values back, each in its parameter's shape.
struct Replace(std::vec::IntoIter<Tensor<1>>);

impl ModuleMapper for Replace {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let next = self
            .0
            .next()
            .expect("the same parameters in the same order");
        param.map(|t| next.reshape(t.shape()))
    }
}

fn average<T: Task>(from: &[&Path], to: &Path) -> Result<()> {
    let device = backend::inference_device();
    let read = |p: &Path| {
        let c = p.join(CONFIG_FILE);
        let bytes = std::fs::read(&c).map_err(placer_scene::io_at(&c))?;
        let json: serde_json::Value =
            serde_json::from_slice(&bytes).map_err(|e| ModelError::BadConfig {
                path: c.clone(),
                message: e.to_string(),
            })?;
        Ok::<_, ModelError>((bytes, json))
    };
    // The first checkpoint's configuration is written; the others must
    // hold the same model (their training records may differ).
    let (text, json) = read(from[0])?;
    let config_of = |p: &Path| read(p).map(|(_, j)| (j["kind"].clone(), j["model"].clone()));
    let first_model = (json["kind"].clone(), json["model"].clone());
    let first = Trained::<T>::load_on(from[0], &device)?;
    let mut sum = Collect(Vec::new());
    first.model.visit(&mut sum);
    for p in &from[1..] {
        if config_of(p)? != first_model {
            return Err(ModelError::BadConfig {
                path: p.join(CONFIG_FILE),
                message: format!("not the configuration of {}", from[0].display()),
            });
        }
        let mut other = Collect(Vec::new());
        Trained::<T>::load_on(p, &device)?.model.visit(&mut other);
        for (s, o) in sum.0.iter_mut().zip(other.0) {
            *s = s.clone() + o;
        }
    }
    let n = from.len() as f64;
    let mean: Vec<Tensor<1>> = sum.0.into_iter().map(|s| s / n).collect();
    let model = first.model.map(&mut Replace(mean.into_iter()));
    std::fs::create_dir_all(to).map_err(placer_scene::io_at(to))?;
    write_atomic(&to.join(CONFIG_FILE), &text)?;
    save_weights(to, &model)
}

/// Writes to `to` the checkpoint whose every weight is the mean of that
/// weight in the checkpoints `from` (one kind, one configuration).
pub fn average_checkpoints(from: &[&Path], to: &Path) -> Result<()> {
    let Some(first) = from.first() else {
        return Err(ModelError::BadConfig {
            path: to.to_path_buf(),
            message: "no checkpoint to average".into(),
        });
    };
    match crate::checkpoint::checkpoint_kind(first)?.as_str() {
        k if k == GenTask::KIND => average::<GenTask>(from, to),
        k if k == ClsTask::KIND => average::<ClsTask>(from, to),
        other => Err(ModelError::BadConfig {
            path: first.join(CONFIG_FILE),
            message: format!("kind {other:?}: not a checkpoint this build averages"),
        }),
    }
}
