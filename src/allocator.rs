//! The binary's allocator: mimalloc, holding freed memory for a while.
//!
//! Training allocates and frees the same large tensors every step. glibc's
//! malloc returns them to the kernel and faults them back in; mimalloc keeps
//! them, but by default only for a second after they are freed (and purges
//! part of them sooner), so a step of a few seconds still faults most of its
//! tensors back in page by page, and the kernel zeroes every page. Ten
//! seconds covers a step; memory a long-running `placer serve` frees still
//! goes back to the system soon after.

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in the `mi_option_e` enum of mimalloc v3
/// (`include/mimalloc.h` of libmimalloc-sys 0.1.49, pinned), which the
/// Rust binding does not name.
const PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

/// mimalloc's own default for it, in milliseconds: what the option holds
/// when `PURGE_DELAY` names it and the environment did not set it.
const DEFAULT_PURGE_DELAY_MS: std::ffi::c_long = 1000;

/// How long freed memory stays mapped, in milliseconds.
const PURGE_DELAY_MS: std::ffi::c_long = 10_000;

/// Sets the purge delay, unless `MIMALLOC_PURGE_DELAY` chose one, and only
/// when the option still holds mimalloc's default (so a different mimalloc
/// whose enum moved is left as it is).
#[allow(unsafe_code)]
pub fn hold_freed_memory() {
    if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
        return;
    }
    // SAFETY: both functions read or write one integer in mimalloc's table
    // of options; they take no pointers, and an out-of-range option index
    // is ignored by them.
    unsafe {
        if libmimalloc_sys::mi_option_get(PURGE_DELAY) == DEFAULT_PURGE_DELAY_MS {
            libmimalloc_sys::mi_option_set(PURGE_DELAY, PURGE_DELAY_MS);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[allow(unsafe_code)]
    fn the_purge_delay_is_held_for_ten_seconds() {
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_some() {
            return;
        }
        super::hold_freed_memory();
        // SAFETY: as in `hold_freed_memory`.
        let now = unsafe { libmimalloc_sys::mi_option_get(super::PURGE_DELAY) };
        assert_eq!(now, super::PURGE_DELAY_MS);
    }
}
