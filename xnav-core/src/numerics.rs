//! The floating-point mode of every thread xnav computes on.
//!
//! Trained networks make subnormal floats (attention weights of far-off keys, Adam's second
//! moments of tiny gradients), and x86 cores take a slow microcode path for each one: student
//! training slowed from ~1 300 to ~300 samples/s as its weights trained (docs/performance.md).
//! xnav therefore flushes subnormal results to zero and reads subnormal inputs as zero on every
//! thread that computes, so all threads round alike and results stay independent of which
//! thread did what.

/// Flush-to-zero and denormals-are-zero on the calling thread (MXCSR on x86-64, FPCR.FZ on
/// aarch64; nothing elsewhere). Idempotent.
#[allow(unsafe_code)]
pub fn flush_subnormals() {
    #[cfg(target_arch = "x86_64")]
    #[allow(deprecated)] // `_mm_setcsr` is deprecated in favour of inline assembly, and still exact.
    // SAFETY: sets only the FTZ (bit 15) and DAZ (bit 6) bits of this thread's MXCSR; no
    // memory is touched and every other mode bit is kept.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
    #[cfg(target_arch = "aarch64")]
    // SAFETY: sets only FPCR.FZ (bit 24) of this thread.
    unsafe {
        let mut fpcr: u64;
        std::arch::asm!("mrs {}, fpcr", out(reg) fpcr);
        fpcr |= 1 << 24;
        std::arch::asm!("msr fpcr, {}", in(reg) fpcr);
    }
}

/// A rayon pool of `threads` threads, each flushing subnormals.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).start_handler(|_| flush_subnormals()).build()
}

/// The calling thread and rayon's global pool (which burn's CPU backend computes on) flush
/// subnormals. Call first thing in `main`; a global pool built before is left as it is.
pub fn flush_subnormals_everywhere() {
    flush_subnormals();
    let _ = rayon::ThreadPoolBuilder::new().start_handler(|_| flush_subnormals()).build_global();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn halve(x: f32) -> f32 {
        std::hint::black_box(x) * std::hint::black_box(0.5)
    }

    #[test]
    fn subnormal_results_become_zero_on_a_flushing_thread_only() {
        let smallest_normal = f32::MIN_POSITIVE;
        let kept = std::thread::spawn(move || halve(smallest_normal)).join().unwrap();
        assert!(kept > 0.0 && !kept.is_normal(), "a default thread keeps subnormals: {kept:e}");
        let flushed = std::thread::spawn(move || {
            flush_subnormals();
            halve(smallest_normal)
        })
        .join()
        .unwrap();
        assert_eq!(flushed, 0.0);
        let pool = thread_pool(2).unwrap();
        let in_pool: Vec<f32> = pool.broadcast(|_| halve(smallest_normal));
        assert_eq!(in_pool, vec![0.0, 0.0]);
    }
}
