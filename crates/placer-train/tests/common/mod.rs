//! What the bootstrap tests share: a run small enough for a test.

use placer_data::{Dataset, EvalPair, embedded_dataset, embedded_pairs};
use placer_train::bootstrap::{BootstrapConfig, EvalSets};

/// A bootstrap config of tiny models and few samples, seed 7.
pub fn tiny_config(num_categories: usize) -> BootstrapConfig {
    let mut c = BootstrapConfig::new(num_categories, 7, 1.0);
    let encoder = c
        .generator
        .encoder
        .clone()
        .with_d_model(16)
        .with_n_heads(2)
        .with_d_ff(32)
        .with_encoder_layers(1)
        .with_category_dim(8);
    c.generator = c
        .generator
        .with_encoder(encoder.clone())
        .with_decoder_layers(1);
    c.classifier = c.classifier.with_encoder(encoder);
    c.generator_epochs = 1;
    c.finetune_epochs = 1;
    c.classifier_epochs = 1;
    c.classifier_data.samples_per_scene = 1;
    c.searched_fraction = 0.5;
    c.search.samples = 1;
    c.search.relaxations = 1;
    c.search.accept.samples = 2;
    // Symmetries are drawn per epoch from the seed: resuming must redraw them.
    c.augment = true;
    c
}

/// The embedded dataset cut to 12 train and 4 val scenes, and the
/// embedded val pairs.
#[allow(dead_code)] // not every test file uses it
pub fn tiny_dataset() -> (Dataset, Vec<EvalPair>) {
    let mut d = embedded_dataset();
    d.train.truncate(12);
    d.val.truncate(4);
    (d, embedded_pairs().unwrap())
}

/// The first four pairs, scored after every iteration; nothing else.
#[allow(dead_code)]
pub fn four_pairs(pairs: &[EvalPair]) -> EvalSets<'_> {
    EvalSets {
        pairs: &pairs[..4],
        real: None,
        probe: None,
        templates: None,
    }
}
