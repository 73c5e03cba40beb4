//! The hot per-sample loops (the controller's observer update and move, the plant's ZOH
//! step) compiled twice: for any x86-64 (SSE2, two f64 per vector instruction) and for
//! processors with AVX (four), chosen at run time: the processor is asked once per process.
//! Setting the environment variable `PRC_FMU_PORTABLE` (any value) before the FMU is
//! loaded forces the portable variant, e.g. to check the bit-identity claimed below.
//!
//! The wide variant performs exactly the same floating-point operations in the same order:
//! one multiply and one add per term, no fused multiply-add (FMA is not enabled) and no
//! reassociation (Rust never reassociates floats), so results are bit-identical on every
//! processor; the FMU binaries stay runnable on any x86-64. Measured on the default hour
//! (callgrind, docs/performance.md): ~1 300 fewer instructions per step, a quarter of the
//! two FMUs' step kernels.

/// Runs `f` compiled for AVX where the processor has it, else as compiled for any
/// processor. Give the closure `#[inline(always)]` (and what it calls, down to the loops):
/// only what is inlined into the variant gets the wide registers.
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if avx_in_use() {
        // The one unsafe call of this crate: a `target_feature` function may only run on
        // a processor that has the feature.
        #[allow(unsafe_code)]
        // SAFETY: `avx_in_use` is true only where the processor has AVX.
        return unsafe { avx(f) };
    }
    f()
}

/// `f()` compiled with AVX enabled.
///
/// # Safety
/// The processor must support AVX.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// Whether [`wide`] runs the AVX variant: the processor has AVX and `PRC_FMU_PORTABLE` is
/// unset (both read once per process).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx_in_use() -> bool {
    static IN_USE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *IN_USE.get_or_init(|| {
        std::env::var_os("PRC_FMU_PORTABLE").is_none() && std::arch::is_x86_feature_detected!("avx")
    })
}
