//! Runtime dispatch to the CPU's wider vector units: one binary that runs on any x86-64 and
//! compiles the per-pixel loops a second time for AVX2 (four doubles per instruction instead
//! of SSE2's two), used where the CPU has it.
//!
//! Rust never fuses a multiply and an add unless asked (`mul_add`), and the wider
//! instructions round every operation as the narrow ones do, so both versions give the same
//! frames to the bit.

use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the wide versions may be used (see [`allow_wide_vector_units`]).
static WIDE_ALLOWED: AtomicBool = AtomicBool::new(true);

/// Allows (the default) or forbids the AVX2 versions of the renderer's and the noise
/// model's loops, process-wide: to compare their speed, or to rule them out. Frames are the
/// same either way.
pub fn allow_wide_vector_units(allow: bool) {
    WIDE_ALLOWED.store(allow, Ordering::Relaxed);
}

/// Whether frames are computed with AVX2: the CPU has it (and FMA) and it is allowed.
#[inline]
pub fn wide_vector_units() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE_ALLOWED.load(Ordering::Relaxed)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs `f`, compiled for AVX2 and FMA where the CPU has them. What `f` calls is compiled
/// so only where it is inlined into `f`: the hot functions are `#[inline(always)]`.
#[inline(always)]
pub(crate) fn widest<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if wide_vector_units() {
        #[target_feature(enable = "avx2,fma")]
        fn wide<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        // SAFETY: the CPU has the features `wide` is compiled for.
        return unsafe { wide(f) };
    }
    f()
}
