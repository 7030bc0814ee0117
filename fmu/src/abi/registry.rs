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
//!
//! # The last instance
//! In front of the table sits a one-entry cache, `is_live`: the address of one live
//! instance (the last one instantiated, or, when that one is freed, the next one a lookup
//! finds), so the usual importer, which drives one instance, is checked with one load and
//! one comparison and no hash. It is written only by `fmi2Instantiate`, by
//! `fmi2FreeInstance` and by a lookup that finds it empty, never on a hit, so threads
//! that each drive their own instance do not contend for its cache line.
//!
//! * Empty, it holds the address of `NO_INSTANCE`, a word of this library that is no
//!   instance's tag: a caller passing that address gets past the cache to the tag check
//!   (which reads a valid word and refuses it), so no address value means "empty".
//! * A free tombstones the address in the table first, then empties the cache if it holds
//!   the address. A writer of the cache stores the address, then looks it up in the table
//!   again, and empties the cache if it is not live any more. With a sequentially
//!   consistent fence between the two steps on both sides, one of them sees the other: a
//!   freed address never stays in the cache.
//! * As for the table itself, only a call that races with the free of its own instance
//!   (a caller's bug: an instance is used by one thread at a time, and the free is a call
//!   on it) can get past the check while the instance is being freed.
//! * The exports' inline paths look at the cache and the home slot only
//!   (`is_live_quick`, no call, so no refill); the general path does the rest.
//!
//! A generation counter bumped by every instantiation and free, stored next to the
//! cached address, would do the same but cannot be read together with the address in one
//! load; clearing the entry on free needs no second word.

use std::ptr;
use std::sync::atomic::{fence, AtomicPtr, AtomicUsize, Ordering};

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

/// What the cache of the last instance holds when it holds none: a readable word that is
/// no instance's tag (tags are hashes of a model identifier with a salt, never 0).
pub(super) static NO_INSTANCE: u64 = 0;

/// The address of one live instance, or of `NO_INSTANCE` (see the module docs). On a
/// cache line of its own: it is read by every call, written rarely.
#[repr(align(64))]
struct Last(AtomicPtr<u64>);

static LAST: Last = Last(AtomicPtr::new(ptr::addr_of!(NO_INSTANCE).cast_mut()));

#[inline(always)]
fn no_instance() -> *mut u64 {
    ptr::addr_of!(NO_INSTANCE).cast_mut()
}

/// Whether `addr` is a live instance, or the address of `NO_INSTANCE` (which the caller's
/// tag check refuses): the cache of the last instance (one load), then the table
/// ([`contains`]). Loads only, unless the cache is empty and the table has `addr`.
#[inline(always)]
pub(super) fn is_live(addr: usize) -> bool {
    let last = LAST.0.load(Ordering::Acquire);
    if addr == last as usize {
        return true;
    }
    if !contains(addr) {
        return false;
    }
    if last == no_instance() {
        refill(addr);
    }
    true
}

/// Whether `addr` is the cached last instance or in its home slot of the table (a live
/// instance, or the address of `NO_INSTANCE`, which the caller's tag check refuses),
/// with loads and comparisons only and no call: the check of the exports' inline paths,
/// whose callers then keep their arguments in registers. `false` says nothing; the
/// complete lookup (`is_live`, which also refills the empty cache) is the general
/// path's.
#[inline(always)]
pub(super) fn is_live_quick(addr: usize) -> bool {
    addr == LAST.0.load(Ordering::Acquire) as usize
        || (addr > TOMBSTONE && REGISTRY.slots[home(addr) & MASK].load(Ordering::Acquire) == addr)
}

/// Fill the empty cache with the live `addr` (unless another thread filled it first).
#[cold]
#[inline(never)]
fn refill(addr: usize) {
    if LAST
        .0
        .compare_exchange(
            no_instance(),
            addr as *mut u64,
            Ordering::SeqCst,
            Ordering::SeqCst,
        )
        .is_ok()
    {
        recheck(addr);
    }
}

/// After storing `addr` in the cache: look it up in the table again and take it out of
/// the cache if it was freed meanwhile (the other half of the fence pair in [`remove`]).
fn recheck(addr: usize) {
    fence(Ordering::SeqCst);
    if !contains(addr) {
        forget(addr);
    }
}

/// Put the live `addr` (just inserted) in the cache of the last instance.
pub(super) fn remember(addr: usize) {
    LAST.0.store(addr as *mut u64, Ordering::SeqCst);
    recheck(addr);
}

/// Empty the cache if it holds `addr`.
fn forget(addr: usize) {
    let _ = LAST.0.compare_exchange(
        addr as *mut u64,
        no_instance(),
        Ordering::SeqCst,
        Ordering::SeqCst,
    );
}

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
                    // Tombstoned first: a writer of the cache that stored `addr` before
                    // this fence is seen here, one that stores it after sees the tombstone.
                    fence(Ordering::SeqCst);
                    forget(addr);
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
    fn the_last_instance_is_live_until_freed_and_others_are_found_in_the_table() {
        // Far from the real components and from the addresses of the other tests.
        let (a, b) = (0x3000_0000_0000usize, 0x3000_0000_1000usize);
        assert!(!is_live(a) && !is_live(b));
        assert!(insert(a) && insert(b));
        remember(a);
        assert!(is_live(a));
        // A second instance, not the cached one, is found in the table.
        assert!(is_live(b));
        // Freeing the cached instance takes it out of the cache: refused at once.
        assert!(remove(a));
        assert!(!is_live(a) && !contains(a));
        assert!(is_live(b), "the other instance is still live");
        // Remembering an address that was freed meanwhile leaves it out of the cache.
        remember(a);
        assert!(!is_live(a));
        assert!(remove(b));
        assert!(!is_live(b));
    }

    #[test]
    fn the_quick_check_finds_the_cached_address_and_home_slots_only() {
        // Two addresses with one home slot: the first takes it, the second the next slot.
        let base = 0x5000_0000_0000usize;
        let h = home(base);
        let Some(other) = (1..200_000usize)
            .map(|k| base + 8 * k)
            .find(|&a| home(a) == h)
        else {
            panic!("a colliding address");
        };
        assert!(!is_live_quick(base) && !is_live_quick(other));
        assert!(insert(base) && insert(other));
        assert!(is_live_quick(base), "in its home slot");
        assert!(is_live(other), "live, one slot further");
        remember(other);
        assert!(is_live_quick(other), "cached");
        assert!(remove(other));
        assert!(!is_live_quick(other) && !is_live(other));
        assert!(remove(base));
        assert!(!is_live_quick(base));
        // NULL and the markers are never live (an empty slot holds 0, a freed one 1).
        assert!(!is_live_quick(0) && !is_live_quick(1));
    }

    #[test]
    fn a_freed_address_never_stays_live_while_others_come_and_go() {
        let threads: Vec<_> = (0..4usize)
            .map(|t| {
                std::thread::spawn(move || {
                    for round in 0..2000usize {
                        let a = 0x4000_0000_0000 + ((t * 1_000_003 + round * 64) << 3);
                        assert!(insert(a));
                        if round % 2 == 0 {
                            remember(a);
                        }
                        assert!(is_live(a));
                        assert!(remove(a));
                        assert!(!is_live(a), "freed, yet live");
                    }
                })
            })
            .collect();
        for t in threads {
            assert!(t.join().is_ok());
        }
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
