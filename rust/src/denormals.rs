//! Subnormal floats flushed to zero while a run or a step executes.
//!
//! A decaying state (an adaptive parameter that settles, a loop held at
//! r = 0) passes through subnormal magnitudes (< 2.2e-308), where x86 SSE
//! arithmetic takes a microcode assist per operation: a step then costs
//! 10–20× more. Flush-to-zero and denormals-are-zero round those values to 0
//! instead; results above 1e-300 are unchanged. The guard sets both bits of
//! the thread's MXCSR and restores the caller's on drop, so Python code in the
//! same thread keeps IEEE behaviour.

/// FTZ | DAZ bits of MXCSR.
#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = 0x8040;

/// Flushes subnormals to zero in this thread while alive.
pub struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[inline]
    #[allow(deprecated)] // _mm_getcsr/_mm_setcsr: deprecated for misuse, used as intended here
    pub fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: reading and writing MXCSR only changes how this thread
            // rounds subnormal results; the old value is restored on drop.
            let saved = unsafe { std::arch::x86_64::_mm_getcsr() };
            unsafe { std::arch::x86_64::_mm_setcsr(saved | FTZ_DAZ) };
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Default for FlushDenormals {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for FlushDenormals {
    #[inline]
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the MXCSR read in `new`.
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn subnormals_flush_inside_and_not_outside() {
        let tiny = std::hint::black_box(f64::MIN_POSITIVE);
        let half = std::hint::black_box(0.5);
        assert!((tiny * half).is_subnormal(), "IEEE outside the guard");
        {
            let _g = FlushDenormals::new();
            assert_eq!(tiny * half, 0.0, "flushed inside the guard");
            assert_eq!(
                std::hint::black_box(1e-300) * half,
                5e-301,
                "normal values unchanged"
            );
        }
        assert!((tiny * half).is_subnormal(), "restored after the guard");
    }
}
