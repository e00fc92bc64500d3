//! The process's malloc policy, set once at start (the binary's choice, not
//! the library's).
//!
//! glibc serves a block of at least its mmap threshold (128 KiB) by its own
//! mapping, returned to the system when freed, but by default it raises the
//! threshold each time such a block is freed (up to 32 MiB). A simulation
//! allocates and frees the same large per-frame buffers (grids on their way
//! to the cache, advection scratch, render tiles) every frame, so after the
//! first frames they all come from the heap and stay resident after they
//! are freed: resident memory wanders by ±10 MiB from frame to frame and
//! sits 15–20 MiB above what the run holds on a coarse shot. Fixing the
//! threshold at its default keeps resident memory with the run's own
//! memory, at the price of fresh page faults for those buffers (measured on
//! `compare.py`'s shot: peak resident memory 85 → 72 MB, system time
//! +0.08 s on 3.1 s of user time, user time unchanged).
//!
//! A `MALLOC_MMAP_THRESHOLD_` in the environment is the user's choice and
//! is left alone; other C libraries are left alone.
//!
//! ```ignore
//! // First thing in main, before any thread starts:
//! allocator::fix_mmap_threshold();
//! ```

/// The threshold fixed, bytes: glibc's own default.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: libc::c_int = 128 * 1024;

/// Fixes glibc's mmap threshold at [`MMAP_THRESHOLD`] unless the
/// environment sets one; nothing elsewhere.
pub fn fix_mmap_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_none() {
        // SAFETY: mallopt only changes the allocator's parameters; it is
        // called before any other thread exists.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        }
    }
}
