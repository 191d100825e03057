//! The object-placement classifier (paper §6 and appendix): the §5 object encoder, a learned
//! vector added to the query (placed) object's encoding, a transformer encoder (edge attention
//! per config), masked mean pooling concatenated with the query state, and an MLP giving the
//! logit of "real". Optionally a convolutional branch over a top-down raster around the
//! placed object (the appendix's CNN classifier, [`RasterNet`]) adds its features to the
//! head's input.

use burn::module::Param;
use burn::prelude::*;
use burn::tensor::Distribution;
use serde::{Deserialize, Serialize};

use crate::batch::*;
use crate::encoder::{EncoderConfig, flat_or_nested};
use crate::features::SceneInput;
use crate::nn::{Encoder, Mlp, ObjectEncoder, RasterConfig, RasterNet};

/// Architecture of the classifier (saved as JSON beside the weights, the
/// encoder settings flat among the others: [`crate::encoder`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassifierConfig {
    /// Number of category ids.
    pub num_categories: usize,
    /// The object encoder and the transformer encoder.
    #[serde(flatten, deserialize_with = "flat_or_nested")]
    pub encoder: EncoderConfig,
    /// The raster branch. Absent (and in older configs): none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raster: Option<RasterConfig>,
}

impl ClassifierConfig {
    /// The shipped architecture for `num_categories` ids.
    pub fn new(num_categories: usize) -> Self {
        Self {
            num_categories,
            encoder: EncoderConfig::new(),
            raster: None,
        }
    }

    /// With these encoder settings.
    pub fn with_encoder(self, encoder: EncoderConfig) -> Self {
        Self { encoder, ..self }
    }
}

/// The classifier's parameters.
#[derive(Module, Debug)]
pub struct ClassifierModel {
    objects: ObjectEncoder,
    query_embedding: Param<Tensor<1>>,
    encoder: Encoder,
    raster: Option<RasterNet>,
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
        let e = &c.encoder;
        let d = e.d_model;
        Self {
            objects: e.objects(c.num_categories, device),
            query_embedding: Param::from_tensor(Tensor::random(
                [d],
                Distribution::Normal(0.0, 0.02),
                device,
            )),
            encoder: e.stack(device),
            raster: (c.raster.as_ref())
                .map(|r| RasterNet::new(r, c.num_categories, e.activation, device)),
            head: Mlp::new(
                2 * d + c.raster.as_ref().map_or(0, |r| r.out),
                d,
                1,
                e.activation,
                device,
            ),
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
        let batch = scene_batch(scenes, c.encoder.frame, device);
        let (b, t, d) = (batch.b, batch.t, c.encoder.d_model);
        let pad = object_padding(&batch);
        let bias = key_bias(&pad, b, t, device);
        let x = self.objects.forward(batch.categories, batch.features)
            + query_indicator(scenes, t, device) * self.query_embedding.val().reshape([1, 1, d]);
        let edges = c.encoder.edges(scenes, t, false, device);
        let h = self
            .encoder
            .forward(x, Some(bias), edges, c.encoder.edge_form);
        let mut pooled = pooled_with_query(h, &pad, &batch.lens, scenes, device);
        if let Some(raster) = &self.raster {
            pooled = Tensor::cat(vec![pooled, raster.forward(scenes, device)], 1);
        }
        Ok(self.head.forward(pooled).reshape([b]))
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
