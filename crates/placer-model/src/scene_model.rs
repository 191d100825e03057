//! A room-level classifier: a whole scene's tokens and its room type in,
//! logits over a fixed set of classes out. Scene synthesis asks it two
//! questions: which category comes next (or stop), and, in its checks,
//! whether a furnished room is real or synthesized.
//!
//! The architecture is the placement classifier's: the §5 object encoder,
//! a transformer encoder (edge attention per config), masked mean pooling
//! concatenated with one token's state, and an MLP. The token read out is
//! the scene's query slot (see [`SceneInput::query`]), which carries a
//! learned embedding of the room type: the slot asks the question.

use burn::nn::{Embedding, EmbeddingConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::api::Trained;
use crate::batch::*;
use crate::encoder::{EncoderConfig, flat_or_nested};
use crate::error::ModelError;
use crate::features::{SceneInput, Symmetry};
use crate::nn::{Encoder, Mlp, ObjectEncoder};
use crate::train::Task;

/// Architecture of a scene model (saved as JSON beside the weights, the
/// encoder settings flat among the others: [`crate::encoder`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneModelConfig {
    /// Number of category ids of the tokens.
    pub num_categories: usize,
    /// Number of room types the slot can carry.
    pub num_room_types: usize,
    /// Number of classes the head scores.
    pub num_classes: usize,
    /// The object encoder and the transformer encoder.
    #[serde(flatten, deserialize_with = "flat_or_nested")]
    pub encoder: EncoderConfig,
}

impl SceneModelConfig {
    /// The default architecture: narrower and shallower than the placement
    /// models' (a room-level question over few tokens).
    pub fn new(num_categories: usize, num_room_types: usize, num_classes: usize) -> Self {
        Self {
            num_categories,
            num_room_types,
            num_classes,
            encoder: EncoderConfig::new()
                .with_d_model(64)
                .with_d_ff(128)
                .with_encoder_layers(2),
        }
    }

    /// With these encoder settings.
    pub fn with_encoder(self, encoder: EncoderConfig) -> Self {
        Self { encoder, ..self }
    }
}

/// One training or scoring item: the scene (its query token is the slot),
/// its room type and, for training, the class.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneItem {
    pub scene: SceneInput,
    pub room_type: usize,
    pub class: usize,
}

/// The scene model's parameters.
#[derive(Module, Debug)]
pub struct SceneModelWeights {
    objects: ObjectEncoder,
    room_types: Embedding,
    encoder: Encoder,
    head: Mlp,
}

impl SceneModelConfig {
    /// Fresh parameters of this architecture on `device`.
    pub fn init(&self, device: &Device) -> SceneModelWeights {
        SceneModelWeights::new(self, device)
    }
}

impl SceneModelWeights {
    fn new(c: &SceneModelConfig, device: &Device) -> Self {
        let e = &c.encoder;
        let d = e.d_model;
        Self {
            objects: e.objects(c.num_categories, device),
            room_types: EmbeddingConfig::new(c.num_room_types, d).init(device),
            encoder: e.stack(device),
            head: Mlp::new(2 * d, d, c.num_classes, e.activation, device),
        }
    }

    /// Logits `[B, num_classes]`.
    fn logits(
        &self,
        c: &SceneModelConfig,
        items: &[&SceneItem],
        device: &Device,
    ) -> crate::error::Result<Tensor<2>> {
        for it in items {
            it.scene.validate(c.num_categories)?;
            if it.room_type >= c.num_room_types {
                return Err(ModelError::InvalidInput(format!(
                    "room type {} of {}",
                    it.room_type, c.num_room_types
                )));
            }
        }
        let scenes: Vec<&SceneInput> = items.iter().map(|i| &i.scene).collect();
        let batch = scene_batch(&scenes, c.encoder.frame, device);
        let (b, t) = (batch.b, batch.t);
        let pad = object_padding(&batch);
        let bias = key_bias(&pad, b, t, device);
        let rooms = int_tensor(
            items.iter().map(|i| i.room_type as i64).collect(),
            [b, 1],
            device,
        );
        let x = self.objects.forward(batch.categories, batch.features)
            + query_indicator(&scenes, t, device) * self.room_types.forward(rooms);
        let edges = c.encoder.edges(&scenes, t, true, device);
        let h = self
            .encoder
            .forward(x, Some(bias), edges, c.encoder.edge_form);
        Ok(self
            .head
            .forward(pooled_with_query(h, &pad, &batch.lens, &scenes, device)))
    }
}

/// The scene model's family ([`SceneModel`]).
#[derive(Debug, Clone, Copy)]
pub struct SceneTask;

/// The `kind` of a next-category model's `config.json`.
pub const SCENE_MODEL_KIND: &str = "scene-model";

impl Task for SceneTask {
    const KIND: &'static str = SCENE_MODEL_KIND;
    const RECORDS_SYMMETRIES: bool = false;
    type Config = SceneModelConfig;
    type Model = SceneModelWeights;
    type Item = SceneItem;
    fn init(config: &SceneModelConfig, device: &Device) -> SceneModelWeights {
        config.init(device)
    }
    type Counts = usize;
    fn counts(items: &[&SceneItem]) -> usize {
        items.len()
    }
    fn loss(
        model: &SceneModelWeights,
        config: &SceneModelConfig,
        items: &[&SceneItem],
        whole: Option<usize>,
        device: &Device,
        want_correct: bool,
    ) -> crate::error::Result<(Tensor<1>, usize)> {
        if let Some(it) = items.iter().find(|i| i.class >= config.num_classes) {
            return Err(ModelError::InvalidInput(format!(
                "class {} of {}",
                it.class, config.num_classes
            )));
        }
        let z = model.logits(config, items, device)?;
        let [b, v] = z.dims();
        let targets: Vec<usize> = items.iter().map(|i| i.class).collect();
        let mut correct = 0;
        if want_correct {
            let zs = to_host(z.clone())?;
            correct = argmax_rows(&zs, v)
                .iter()
                .zip(&targets)
                .filter(|(a, t)| a == t)
                .count();
        }
        let loss = cross_entropy(z.reshape([b, 1, v]), &targets, &vec![1.0; b], whole);
        Ok((loss, correct))
    }
    fn transformed(_: &SceneModelConfig, item: &SceneItem, s: Symmetry) -> SceneItem {
        // The slot has no pose of its own: it stays where it waits.
        SceneItem {
            scene: item.scene.transformed(s, false),
            ..item.clone()
        }
    }
}

/// A scene model.
pub type SceneModel = Trained<SceneTask>;

impl SceneModel {
    /// Per item, the probability of every class (items' `class` is ignored).
    pub fn probabilities(&self, items: &[SceneItem]) -> crate::error::Result<Vec<Vec<f32>>> {
        if items.is_empty() {
            return Ok(Vec::new());
        }
        let v = self.config.num_classes;
        let refs: Vec<&SceneItem> = items.iter().collect();
        let z = self.model.logits(&self.config, &refs, &self.device)?;
        let p = to_host(burn::tensor::activation::softmax(z, 1))?;
        Ok(p.chunks(v).map(<[f32]>::to_vec).collect())
    }
}
