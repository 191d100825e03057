//! The one place that names a backend. Everything else in the crate takes a `burn::Device`
//! (Burn 0.22 dispatches on the device at run time, so model code carries no backend type).
//!
//! Default: the pure-Rust Flex CPU backend (`Device::flex()`), multi-threaded through rayon.
//! With the optional cargo features `wgpu` / `cuda` the GPU device is preferred when present.

use burn::prelude::Device;

/// The device inference runs on: the first GPU backend compiled in, otherwise Flex (CPU).
pub fn inference_device() -> Device {
    #[cfg(feature = "cuda")]
    {
        return Device::cuda(0);
    }
    #[cfg(all(feature = "wgpu", not(feature = "cuda")))]
    {
        return Device::wgpu(Default::default());
    }
    #[allow(unreachable_code)]
    Device::flex()
}

/// The device training runs on: the inference device with autodiff enabled.
pub fn training_device() -> Device {
    inference_device().autodiff()
}
