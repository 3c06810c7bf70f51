//! Heap settings for the dense solvers.
//!
//! Every time step allocates a few dense matrices of a few MB (H, its LU, K_f, and per
//! Newton iteration the condensed S, Y and S's LU). glibc serves blocks that large with
//! fresh `mmap`s (its threshold adapts only up to the largest block freed so far, and it
//! trims the heap top back to the system), so each one is faulted in page by page and
//! zeroed by the kernel again. Keeping them on the heap measured 8–20% off the paper
//! swimmer's wall time (six periods: 17.6–18.9 s against 16.1–16.7 s back to back).

/// Serves blocks up to 32 MB from the heap and keeps up to 128 MB of freed heap top (glibc's
/// `mallopt`); does nothing on other C libraries. Called once by the binary at start-up.
pub fn keep_large_blocks_on_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const M_TRIM_THRESHOLD: i32 = -1;
        const M_TOP_PAD: i32 = -2;
        const M_MMAP_THRESHOLD: i32 = -3;
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        // SAFETY: mallopt only changes allocator parameters; it is called before any
        // thread is started, and a refused setting (return 0) leaves the defaults.
        unsafe {
            mallopt(M_MMAP_THRESHOLD, 32 << 20);
            mallopt(M_TRIM_THRESHOLD, 128 << 20);
            mallopt(M_TOP_PAD, 64 << 20);
        }
    }
}
