//! The live instances of this shared library: a fixed, lock-free open-addressing table of
//! `fmi2Component` addresses. `fmi2Instantiate` inserts the address of each component it
//! returns, `fmi2FreeInstance` removes it, and every other call checks it here *before*
//! reading anything through the pointer, so a second `fmi2FreeInstance` or any call on
//! a freed (or never created) instance is refused without touching freed memory.
//!
//! # Why this design
//! The check runs on every call (one noiseless 1 ms `fmi2DoStep` of the envelope gyro on
//! its fast path is ~0.25 µs, and the layer's whole overhead budget is 5 % of that), and
//! instances may live on different threads, so a mutex per call is too much. Here a lookup
//! is a hash of the address and one or a few atomic *loads* (plain loads on x86-64 and
//! AArch64), with no write and no lock. Only instantiation and freeing write, with one
//! compare-and-swap each.
//!
//! * Slots hold `EMPTY` (never used), `TOMBSTONE` (a freed instance's slot) or an
//!   address. Addresses are aligned (a component is 8-aligned), so neither marker is one.
//! * A lookup probes linearly from the address's hash and stops at the address (live) or
//!   at `EMPTY` (not live). A slot never becomes `EMPTY` again, so a live address is
//!   always found, whatever is inserted or freed around it concurrently.
//! * An insertion takes the first `EMPTY` or `TOMBSTONE` slot of its probe sequence (a
//!   live address is never in the table twice: the allocator does not hand out a live
//!   block again). A removal swaps the address for `TOMBSTONE`; of two racing frees of
//!   one pointer exactly one wins, and only the winner drops the component.
//! * At most [`MAX_LIVE`] instances are live at once (half the slots, so a live address
//!   is at most a short cluster away from its hash); one more makes `fmi2Instantiate`
//!   return NULL with a message. The table costs 128 KiB of zero-initialized memory.
//!
//! What it cannot do: tell a freed pointer from a new instance that the allocator placed
//! at the same address (then the call acts on the new instance, which is live memory).
//! That is the caller's bug, and it never reads freed memory.

use std::sync::atomic::{AtomicUsize, Ordering};

const SLOTS_LOG2: u32 = 14;
const SLOTS: usize = 1 << SLOTS_LOG2;
const MASK: usize = SLOTS - 1;
const EMPTY: usize = 0;
const TOMBSTONE: usize = 1;

/// Most instances live at once in one process (per FMU shared library).
pub const MAX_LIVE: usize = SLOTS / 2;

struct Registry {
    slots: [AtomicUsize; SLOTS],
    live: AtomicUsize,
}

static REGISTRY: Registry = Registry {
    slots: [const { AtomicUsize::new(EMPTY) }; SLOTS],
    live: AtomicUsize::new(0),
};

/// The first slot of `addr`'s probe sequence (Fibonacci hashing of the address without
/// its always-zero alignment bits).
#[inline(always)]
fn home(addr: usize) -> usize {
    ((addr as u64 >> 3).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - SLOTS_LOG2)) as usize
}

/// Whether `addr` is a live instance. Loads only: the home slot inline (where a live
/// address almost always is), the rest of the probe sequence out of line.
#[inline(always)]
pub(super) fn contains(addr: usize) -> bool {
    if addr <= TOMBSTONE {
        return false;
    }
    let h = home(addr);
    match REGISTRY.slots[h & MASK].load(Ordering::Acquire) {
        x if x == addr => true,
        EMPTY => false,
        _ => probe(addr, h),
    }
}

/// [`contains`] past the home slot `h` of `addr`.
#[cold]
#[inline(never)]
fn probe(addr: usize, h: usize) -> bool {
    for i in 1..SLOTS {
        match REGISTRY.slots[(h + i) & MASK].load(Ordering::Acquire) {
            x if x == addr => return true,
            EMPTY => return false,
            _ => {}
        }
    }
    false
}

/// Record `addr` as live; `false` if [`MAX_LIVE`] instances are live already.
pub(super) fn insert(addr: usize) -> bool {
    debug_assert!(addr > TOMBSTONE);
    if REGISTRY.live.fetch_add(1, Ordering::AcqRel) >= MAX_LIVE {
        REGISTRY.live.fetch_sub(1, Ordering::AcqRel);
        return false;
    }
    let h = home(addr);
    let mut i = 0;
    // With fewer than half the slots live, a free slot is always found.
    while i < SLOTS {
        let slot = &REGISTRY.slots[(h + i) & MASK];
        let cur = slot.load(Ordering::Acquire);
        if cur == EMPTY || cur == TOMBSTONE {
            if slot
                .compare_exchange(cur, addr, Ordering::AcqRel, Ordering::Acquire)
                .is_ok()
            {
                return true;
            }
            // Taken meanwhile: look at the same slot again.
            continue;
        }
        i += 1;
    }
    REGISTRY.live.fetch_sub(1, Ordering::AcqRel);
    false
}

/// Forget `addr`; `true` for the one caller that removed it, `false` if it was not live.
pub(super) fn remove(addr: usize) -> bool {
    if addr <= TOMBSTONE {
        return false;
    }
    let h = home(addr);
    for i in 0..SLOTS {
        let slot = &REGISTRY.slots[(h + i) & MASK];
        match slot.load(Ordering::Acquire) {
            x if x == addr => {
                let won = slot
                    .compare_exchange(addr, TOMBSTONE, Ordering::AcqRel, Ordering::Acquire)
                    .is_ok();
                if won {
                    REGISTRY.live.fetch_sub(1, Ordering::AcqRel);
                }
                return won;
            }
            EMPTY => return false,
            _ => {}
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_lookup_remove_and_reuse_of_tombstones() {
        // Addresses that collide on purpose: the same home slot for all of them.
        // Far from where the allocator places the real components of the other tests.
        let base = 0x1000_0000_0000usize;
        let h = home(base);
        let colliding: Vec<usize> = (1..200_000usize)
            .map(|k| base + 8 * k)
            .filter(|&a| home(a) == h)
            .take(5)
            .collect();
        assert_eq!(colliding.len(), 5);
        let all: Vec<usize> = std::iter::once(base).chain(colliding).collect();
        for &a in &all {
            assert!(!contains(a));
            assert!(insert(a));
        }
        assert!(all.iter().all(|&a| contains(a)));
        // Removing one in the middle of the cluster keeps the later ones reachable.
        assert!(remove(all[2]));
        assert!(!remove(all[2]), "a second removal is refused");
        assert!(!contains(all[2]));
        assert!(all.iter().enumerate().all(|(i, &a)| i == 2 || contains(a)));
        // Its tombstone is reused.
        assert!(insert(all[2]));
        for &a in &all {
            assert!(remove(a));
        }
        assert!(all.iter().all(|&a| !contains(a)));
        assert!(!contains(0) && !contains(1) && !remove(0));
    }

    #[test]
    fn concurrent_inserts_and_removes_never_lose_a_live_address() {
        let threads: Vec<_> = (0..4usize)
            .map(|t| {
                std::thread::spawn(move || {
                    for round in 0..2000usize {
                        let a = 0x2000_0000_0000 + ((t * 1_000_003 + round * 64) << 3);
                        assert!(insert(a));
                        assert!(contains(a));
                        assert!(remove(a));
                        assert!(!contains(a));
                    }
                })
            })
            .collect();
        for t in threads {
            assert!(t.join().is_ok());
        }
    }
}
