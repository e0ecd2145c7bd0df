//! The vector registers' upper state after faer.
//!
//! faer's matrix products run AVX-512 kernels that return with the upper
//! halves of the vector registers "dirty" (no `vzeroupper`). Until something
//! clears them, every legacy-SSE instruction, which is all of this crate's
//! own floating-point code (built for baseline x86-64), pays a penalty: on
//! the AMD EPYC (Zen 5) of the benches, the flutter search's 40×40
//! Hessenberg–QR took 367 µs after a faer product and 89 µs after a
//! `vzeroupper`. [`settle`] issues that instruction (a cycle), and the hot
//! scalar kernels (`small_eigen`, the band solves and products) call it on
//! entry, wherever the faer call that preceded them was.

/// Clears the upper halves of the vector registers (`vzeroupper`) where the
/// CPU has AVX; nothing elsewhere.
#[inline]
pub fn settle() {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked above), which is all that
            // `zero_upper`'s target feature requires. Code compiled without
            // AVX, as the callers are, keeps no values in the upper halves.
            unsafe { zero_upper() }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}
