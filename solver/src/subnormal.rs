//! Subnormal numbers flushed to zero for the length of a computation ([`FlushSubnormals`]).
//!
//! A state that decays without bound (a resonator whose drive is switched off, a vehicle
//! coming to rest) passes through the subnormal range below `f64::MIN_POSITIVE`, where
//! every arithmetic operation on x86-64 takes about a hundred times as long (an envelope
//! step of 0.54 s with the drive off: 6.2 s of processor time for 470 000 evaluations, 13 µs
//! each instead of 0.05 µs). Values there are some 290 orders of magnitude below any
//! tolerance of these models, so treating them as zero changes nothing a user can see and
//! keeps the cost of an evaluation, and so a work budget's bound on time, what it is.
//!
//! On x86-64 the guard sets the SSE control register's flush-to-zero and
//! denormals-are-zero bits, on AArch64 the FPCR's flush-to-zero bit, and restores the
//! caller's value when dropped (also on unwinding), so the importing thread's floating-point
//! environment is untouched. Elsewhere it does nothing.

// The crate's only unsafe code: the instructions that read and write that register.
#![allow(unsafe_code)]

/// While alive, subnormal results and operands are zero (see the module docs).
#[derive(Debug)]
pub struct FlushSubnormals {
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    saved: u64,
}

#[cfg(target_arch = "x86_64")]
mod arch {
    /// MXCSR's flush-to-zero (bit 15) and denormals-are-zero (bit 6).
    const FLUSH: u32 = (1 << 15) | (1 << 6);

    pub(super) fn enter() -> u64 {
        let mut csr: u32 = 0;
        // SAFETY: stores MXCSR into a local; no other effect.
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        let flushed = csr | FLUSH;
        // SAFETY: loads a valid MXCSR value (the current one with two mode bits set).
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &flushed, options(nostack)) };
        u64::from(csr)
    }

    pub(super) fn leave(saved: u64) {
        let csr = saved as u32;
        // SAFETY: restores the MXCSR value read by `enter`.
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack)) };
    }
}

#[cfg(target_arch = "aarch64")]
mod arch {
    /// FPCR's flush-to-zero bit.
    const FZ: u64 = 1 << 24;

    pub(super) fn enter() -> u64 {
        let fpcr: u64;
        // SAFETY: reads FPCR; no other effect.
        unsafe { std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack)) };
        // SAFETY: writes a valid FPCR value (the current one with one mode bit set).
        unsafe { std::arch::asm!("msr fpcr, {}", in(reg) fpcr | FZ, options(nomem, nostack)) };
        fpcr
    }

    pub(super) fn leave(saved: u64) {
        // SAFETY: restores the FPCR value read by `enter`.
        unsafe { std::arch::asm!("msr fpcr, {}", in(reg) saved, options(nomem, nostack)) };
    }
}

impl FlushSubnormals {
    /// Flush subnormals until the guard is dropped.
    #[inline]
    #[allow(clippy::new_without_default)] // a guard with an effect, not a value
    pub fn new() -> Self {
        FlushSubnormals {
            #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
            saved: arch::enter(),
        }
    }
}

impl Drop for FlushSubnormals {
    #[inline]
    fn drop(&mut self) {
        #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
        arch::leave(self.saved);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inside the guard a product that would be subnormal is zero; after it, the caller's
    /// environment is back (the same product subnormal again).
    #[test]
    fn subnormals_are_zero_inside_and_back_after() {
        let tiny: f64 = std::hint::black_box(1e-300);
        let small: f64 = std::hint::black_box(1e-15);
        assert!((tiny * small).is_subnormal());
        {
            let _guard = FlushSubnormals::new();
            let p = std::hint::black_box(tiny) * std::hint::black_box(small);
            if cfg!(any(target_arch = "x86_64", target_arch = "aarch64")) {
                assert_eq!(p, 0.0);
            }
        }
        assert!((std::hint::black_box(tiny) * small).is_subnormal());
    }
}
