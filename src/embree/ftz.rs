//! Flush-to-zero and denormals-are-zero for the calling thread, as Embree recommends for speed
//! ("Embree API: performance recommendations": set FTZ and DAZ in MXCSR on every thread that
//! traces rays). Denormal results are flushed to zero instead of taking a slow microcode path.

/// MXCSR bit 15: flush denormal results to zero.
#[cfg(target_arch = "x86_64")]
const MXCSR_FTZ: u32 = 1 << 15;
/// MXCSR bit 6: treat denormal inputs as zero.
#[cfg(target_arch = "x86_64")]
const MXCSR_DAZ: u32 = 1 << 6;

/// Sets FTZ and DAZ on the calling thread (x86-64 only; a no-op elsewhere). Call it on every
/// thread that traces, e.g. from rayon's `start_handler`.
pub fn enable_flush_to_zero() {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr stores the 32-bit MXCSR register to the valid, aligned local `csr`.
        unsafe { core::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        csr |= MXCSR_FTZ | MXCSR_DAZ;
        // SAFETY: ldmxcsr loads MXCSR from `csr`, which holds the current value with only the
        // FTZ and DAZ bits added (no reserved bit is set, so no #GP is raised).
        unsafe { core::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly)) };
    }
}

/// Whether FTZ and DAZ are both set on the calling thread (always false off x86-64).
pub fn flush_to_zero_enabled() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: as above, stmxcsr writes 4 bytes into the local `csr`.
        unsafe { core::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        csr & (MXCSR_FTZ | MXCSR_DAZ) == MXCSR_FTZ | MXCSR_DAZ
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_ftz_and_daz_on_this_thread() {
        std::thread::spawn(|| {
            enable_flush_to_zero();
            assert!(flush_to_zero_enabled());
            // A denormal result is flushed to zero.
            let tiny = std::hint::black_box(f32::MIN_POSITIVE);
            assert_eq!(tiny * std::hint::black_box(0.5f32), 0.0);
        })
        .join()
        .unwrap();
    }
}
