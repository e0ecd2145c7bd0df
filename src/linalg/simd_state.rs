//! The vector registers' upper state after faer.
//!
//! faer's matrix products (here its AVX-512 kernels) can return with the
//! upper halves of the vector registers "dirty", without a `vzeroupper`.
//! Until something clears them, every legacy-SSE instruction, which is all
//! of this crate's own floating-point code (built for baseline x86-64), pays
//! a penalty. Measured on the AMD EPYC (Zen 5) of the benches: the flutter
//! search's 40×40 Hessenberg–QR took 367 µs after a faer product and 89 µs
//! after a `vzeroupper`. [`settle`] issues that instruction (a cycle), and
//! the scalar kernels that follow faer calls in a job call it on entry: the
//! band factors, solves and products, Lanczos' Ritz check, the element
//! matrices, the flutter QR's baseline build and the stability proof. (Code
//! built with AVX, such as the QR's AVX2 build, is VEX-encoded and does not
//! pay.)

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
