//! The one place that names a backend. Everything else in the crate takes a `burn::Device`
//! (Burn 0.22 dispatches on the device at run time, so model code carries no backend type).
//!
//! Default: the pure-Rust Flex CPU backend (`Device::flex()`), multi-threaded through rayon.
//! With the optional cargo features `wgpu` / `cuda` the GPU device is preferred when present.

use std::sync::atomic::{AtomicUsize, Ordering};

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

/// The CPU backends a build can train on, side by side in `placer bench
/// train --backend`: Flex, which ships, and Burn's ndarray backend, compiled
/// in only with the `ndarray` feature (both are pure Rust, so either keeps
/// `placer` a standalone binary).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CpuBackend {
    #[default]
    Flex,
    NdArray,
}

impl CpuBackend {
    /// The backend's device, or an error naming the feature this build lacks.
    pub fn device(self) -> crate::Result<Device> {
        match self {
            CpuBackend::Flex => Ok(Device::flex()),
            #[cfg(feature = "ndarray")]
            CpuBackend::NdArray => Ok(Device::ndarray()),
            #[cfg(not(feature = "ndarray"))]
            CpuBackend::NdArray => Err(crate::ModelError::InvalidInput(
                "this build has no ndarray backend (build with --features placer-model/ndarray)"
                    .into(),
            )),
        }
    }
}

/// The device training runs on: the inference device with autodiff enabled.
pub fn training_device() -> Device {
    inference_device().autodiff()
}

/// Runs `f`, one inference call, on one thread: on the calling thread's own
/// one-thread pool, or where it is when that is already a one-thread pool
/// (a training worker). Splitting the ops of these small models between
/// threads costs more in hand-offs than it gains, at batch 1 and at batch
/// 64 alike (`placer bench infer` with and without `RAYON_NUM_THREADS=1`);
/// the cores are used by running calls side by side instead (the decoding
/// and scoring chunks of a search, the Python threads of a server). Each
/// calling thread has its own pool, so such callers do not queue on one.
pub fn on_one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    thread_local! {
        static POOL: Option<rayon::ThreadPool> =
            rayon::ThreadPoolBuilder::new().num_threads(1).build().ok();
    }
    if rayon::current_num_threads() == 1 {
        return f();
    }
    POOL.with(|pool| match pool {
        Some(pool) => pool.install(f),
        None => f(),
    })
}

/// `f` over `items`, shared out between as many threads as the global rayon
/// pool has, each item run whole on one of them (`f` calls
/// [`on_one_thread`], which uses that thread's own pool); the results in
/// item order. A `par_iter` over such calls does not spread: a pool worker
/// waiting on another pool's `install` runs its own pool's queued items
/// meanwhile, so one worker hands every item to its one-thread pool while
/// the others stay idle.
pub fn side_by_side<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = rayon::current_num_threads().min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut out: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
    std::thread::scope(|s| {
        let run = || {
            let mut done = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else {
                    return done;
                };
                done.push((i, f(item)));
            }
        };
        let handles: Vec<_> = (0..threads).map(|_| s.spawn(run)).collect();
        for handle in handles {
            match handle.join() {
                Ok(done) => done.into_iter().for_each(|(i, r)| out[i] = Some(r)),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
    });
    out.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::side_by_side;

    /// Every item once, in order, on more than one thread when the pool
    /// has more.
    #[test]
    fn items_are_shared_out_and_come_back_in_order() {
        let items: Vec<usize> = (0..64).collect();
        let ran = side_by_side(&items, |&i| {
            std::thread::sleep(std::time::Duration::from_millis(2));
            (i * i, std::thread::current().id())
        });
        assert_eq!(
            ran.iter().map(|r| r.0).collect::<Vec<_>>(),
            (0..64).map(|i| i * i).collect::<Vec<_>>()
        );
        let mut threads: Vec<_> = ran.iter().map(|r| r.1).collect();
        threads.sort_by_key(|t| format!("{t:?}"));
        threads.dedup();
        assert_eq!(threads.len(), rayon::current_num_threads().min(64));
        assert!(side_by_side(&[] as &[usize], |&i| i).is_empty());
    }
}
