//! Process-wide allocator settings for runs of many small jobs.
//!
//! A job allocates and frees about a megabyte of band matrices (16 of 80 KB
//! at 160 elements) and, for dense paths, matrices of several MB. glibc's
//! malloc gives freed memory at the top of the heap back to the OS once it
//! exceeds `M_TRIM_THRESHOLD` (128 KiB, adapting upwards), and serves blocks
//! from `M_MMAP_THRESHOLD` up by fresh `mmap`s: so every job page-faults
//! its zeroed matrices in again. Keeping freed memory in the process removes
//! that (measured: building the seed shell's 160-element system 0.51 → 0.33
//! ms, the 20-mode Lanczos basis 2.0 → 1.7 ms). Other allocators and
//! platforms are left as they are.

/// Raises glibc's trim and mmap thresholds (once; later calls do nothing).
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            // SAFETY: mallopt only sets malloc parameters; it takes the arena
            // locks itself and is safe to call while other threads allocate.
            unsafe {
                libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
                libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
            }
        });
    }
}
