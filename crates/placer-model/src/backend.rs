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

/// Batches below this many scenes run on the calling thread's own
/// one-thread pool: their ops are too small to split, and handing each one to
/// the shared pool costs more than it computes.
pub const SMALL_BATCH: usize = 8;

/// Runs `f`, the work of a batch of `batch` scenes: inline in a one-thread
/// pool of the calling thread's own when the batch is small, else on the
/// shared pool. Each calling thread has its own pool, so callers on several
/// threads (a server, Python threads) still run side by side.
pub fn for_batch<R: Send>(batch: usize, f: impl FnOnce() -> R + Send) -> R {
    thread_local! {
        static POOL: Option<rayon::ThreadPool> =
            rayon::ThreadPoolBuilder::new().num_threads(1).build().ok();
    }
    if batch >= SMALL_BATCH || rayon::current_thread_index().is_some() {
        // Already on a pool's thread (a training worker, a parallel
        // search): its ops run where it is.
        return f();
    }
    POOL.with(|pool| match pool {
        Some(pool) => pool.install(f),
        None => f(),
    })
}
