//! The object-placement classifier (paper §6 and appendix): the §5 object encoder, a learned
//! vector added to the query (placed) object's encoding, a transformer encoder (edge attention
//! per config), masked mean pooling concatenated with the query state, and an MLP giving the
//! logit of "real".

use burn::module::Param;
use burn::prelude::*;
use burn::tensor::Distribution;

use crate::batch::*;

use crate::features::{Frame, SceneInput};
use crate::nn::{Activation, EdgeForm, Encoder, Mlp, ObjectEncoder};

/// Architecture of the classifier (saved as JSON beside the weights).
#[derive(Config, Debug, PartialEq)]
pub struct ClassifierConfig {
    /// Number of category ids.
    pub num_categories: usize,
    /// Model width.
    #[config(default = 128)]
    pub d_model: usize,
    /// Attention heads.
    #[config(default = 4)]
    pub n_heads: usize,
    /// Feed-forward hidden width.
    #[config(default = 256)]
    pub d_ff: usize,
    /// Encoder layers.
    #[config(default = 3)]
    pub encoder_layers: usize,
    /// Width of the category embedding.
    #[config(default = 32)]
    pub category_dim: usize,
    /// Edge attention in the encoder.
    #[config(default = true)]
    pub edge_attention: bool,
    /// Algebraic form of edge attention.
    #[config(default = "EdgeForm::Factored")]
    pub edge_form: EdgeForm,
    /// How token geometry enters the encoder; absent in older checkpoints,
    /// which used the room's frame.
    #[config(default = "Frame::Room")]
    pub frame: Frame,
    /// The perceptrons' hidden activation; absent in older checkpoints,
    /// which used GELU.
    #[config(default = "Activation::Gelu")]
    pub activation: Activation,
}

/// The classifier's parameters.
#[derive(Module, Debug)]
pub struct ClassifierModel {
    objects: ObjectEncoder,
    query_embedding: Param<Tensor<1>>,
    encoder: Encoder,
    head: Mlp,
}

impl ClassifierConfig {
    /// Fresh parameters of this architecture on `device`.
    pub fn init(&self, device: &Device) -> ClassifierModel {
        ClassifierModel::new(self, device)
    }
}

impl ClassifierModel {
    /// Fresh parameters for `c` on `device`.
    pub fn new(c: &ClassifierConfig, device: &Device) -> Self {
        let d = c.d_model;
        Self {
            objects: ObjectEncoder::new(c.num_categories, c.category_dim, d, c.activation, device),
            query_embedding: Param::from_tensor(Tensor::random(
                [d],
                Distribution::Normal(0.0, 0.02),
                device,
            )),
            encoder: Encoder::new(
                d,
                c.n_heads,
                c.d_ff,
                c.encoder_layers,
                c.edge_attention,
                c.activation,
                device,
            ),
            head: Mlp::new(2 * d, d, 1, c.activation, device),
        }
    }

    /// Logits of "real" `[B]`.
    pub fn logits(
        &self,
        c: &ClassifierConfig,
        scenes: &[&SceneInput],
        device: &Device,
    ) -> crate::error::Result<Tensor<1>> {
        for s in scenes {
            s.validate(c.num_categories)?;
        }
        let batch = scene_batch(scenes, c.frame, device);
        let (b, t, d) = (batch.b, batch.t, c.d_model);
        let pad = object_padding(&batch);
        let bias = key_bias(&pad, b, t, device);
        let x = self.objects.forward(batch.categories, batch.features)
            + query_indicator(scenes, t, device) * self.query_embedding.val().reshape([1, 1, d]);
        let edges = c
            .edge_attention
            .then(|| edge_tensor(scenes, t, c.frame, false, device));
        let h = self.encoder.forward(x, Some(bias), edges, c.edge_form);
        Ok(self
            .head
            .forward(pooled_with_query(h, &pad, &batch.lens, scenes, device))
            .reshape([b]))
    }

    /// Binary cross-entropy with logits (numerically stable form) and the count of correct
    /// predictions at threshold 0.5 (when asked).
    pub fn loss(
        &self,
        c: &ClassifierConfig,
        items: &[(&SceneInput, bool)],
        device: &Device,
        want_correct: bool,
    ) -> crate::error::Result<(Tensor<1>, usize)> {
        self.loss_share(c, items, None, device, want_correct)
    }

    /// [`loss`](Self::loss) of a part of a batch, summed and divided by the whole batch's
    /// size `whole` (`None`: this part's own), so that the parts' losses add up to the batch's.
    pub fn loss_share(
        &self,
        c: &ClassifierConfig,
        items: &[(&SceneInput, bool)],
        whole: Option<usize>,
        device: &Device,
        want_correct: bool,
    ) -> crate::error::Result<(Tensor<1>, usize)> {
        let scenes: Vec<&SceneInput> = items.iter().map(|i| i.0).collect();
        let z = self.logits(c, &scenes, device)?;
        let y = float_tensor(
            items.iter().map(|i| i.1 as u8 as f32).collect(),
            [items.len()],
            device,
        );
        // max(z,0) - z*y + log(1 + exp(-|z|))
        let n = whole.unwrap_or(items.len()).max(1) as f32;
        let loss = (z.clone().clamp_min(0.0) - z.clone() * y + z.clone().abs().neg().exp().log1p())
            .sum()
            .div_scalar(n);
        let mut correct = 0;
        if want_correct {
            let zs = to_host(z)?;
            correct = zs
                .iter()
                .zip(items)
                .filter(|(z, i)| (**z > 0.0) == i.1)
                .count();
        }
        Ok((loss, correct))
    }
}
