//! The convolutional branch over a query-centred raster ([`crate::raster`]):
//! a category embedding per cell beside the float channels, four 3×3
//! convolutions each followed by the activation and a 2×2 max-pool, then
//! the flattened map through a linear layer. The flattening keeps where
//! things are (behind the query, beside it), which a global pool would
//! lose.

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::Activation;
use crate::batch::{float_tensor, int_tensor};
use crate::features::SceneInput;
use crate::raster::{RASTER_CHANNELS, RasterGrid};

/// Convolutions (each halves the raster).
const LAYERS: usize = 4;

/// The raster and the branch's sizes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RasterConfig {
    pub grid: RasterGrid,
    /// Width of the per-cell category embedding.
    pub category_dim: usize,
    /// Channels of the first convolution; each later one doubles it, up to
    /// four times as many.
    pub width: usize,
    /// Width of the branch's output.
    pub out: usize,
}

impl Default for RasterConfig {
    fn default() -> Self {
        RasterConfig {
            grid: RasterGrid::default(),
            category_dim: 8,
            width: 16,
            out: 128,
        }
    }
}

impl RasterConfig {
    /// An error naming what makes the raster unusable.
    pub fn check(&self) -> Result<(), String> {
        let step = 1 << LAYERS;
        if self.grid.cells == 0 || !self.grid.cells.is_multiple_of(step) || self.grid.cells > 256 {
            return Err(format!(
                "raster cells {} is not a multiple of {step} up to 256",
                self.grid.cells
            ));
        }
        if !(self.grid.resolution.is_finite() && self.grid.resolution > 0.0) {
            return Err(format!(
                "raster resolution {} is not positive",
                self.grid.resolution
            ));
        }
        if self.category_dim == 0 || self.width == 0 || self.out == 0 || self.width > 256 {
            return Err("raster category_dim, width and out must be positive (width ≤ 256)".into());
        }
        Ok(())
    }

    fn channels(&self, layer: usize) -> usize {
        self.width << layer.min(2)
    }
}

/// The branch's parameters.
#[derive(Module, Debug)]
pub struct RasterNet {
    category: Embedding,
    convs: Vec<Conv2d>,
    pool: MaxPool2d,
    flat: Linear,
    #[module(skip)]
    grid: RasterGrid,
    #[module(skip)]
    activation: Activation,
}

impl RasterNet {
    /// Fresh parameters for `num_categories` token ids.
    pub fn new(
        c: &RasterConfig,
        num_categories: usize,
        activation: Activation,
        device: &Device,
    ) -> Self {
        let mut c_in = c.category_dim + RASTER_CHANNELS;
        let convs = (0..LAYERS)
            .map(|l| {
                let c_out = c.channels(l);
                let conv = Conv2dConfig::new([c_in, c_out], [3, 3])
                    .with_padding(PaddingConfig2d::Same)
                    .init(device);
                c_in = c_out;
                conv
            })
            .collect();
        let side = c.grid.cells >> LAYERS;
        Self {
            category: EmbeddingConfig::new(num_categories + 1, c.category_dim).init(device),
            convs,
            pool: MaxPool2dConfig::new([2, 2]).init(),
            flat: LinearConfig::new(c_in * side * side, c.out).init(device),
            grid: c.grid,
            activation,
        }
    }

    /// `[B, out]` features of the scenes' rasters.
    pub fn forward(&self, scenes: &[&SceneInput], device: &Device) -> Tensor<2> {
        let (b, n) = (scenes.len(), self.grid.cells);
        let (mut ids, mut channels) = (Vec::with_capacity(b * n * n), Vec::new());
        channels.reserve(b * RASTER_CHANNELS * n * n);
        for s in scenes {
            let r = self.grid.draw(s);
            ids.extend(r.ids);
            channels.extend(r.channels);
        }
        let e = self
            .category
            .forward(int_tensor(ids, [b, n * n], device))
            .reshape([b as i32, n as i32, n as i32, -1])
            .permute([0, 3, 1, 2]);
        let mut x = Tensor::cat(
            vec![
                e,
                float_tensor(channels, [b, RASTER_CHANNELS, n, n], device),
            ],
            1,
        );
        for conv in &self.convs {
            x = self.pool.forward(self.activation.apply(conv.forward(x)));
        }
        let flat: Tensor<2> = x.flatten(1, 3);
        self.activation.apply(self.flat.forward(flat))
    }
}
