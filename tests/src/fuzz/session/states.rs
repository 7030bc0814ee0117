//! The FMU-state calls: `fmi2GetFMUstate` (new and overwritten states),
//! `fmi2SetFMUstate` and `fmi2FreeFMUstate` of own, freed, foreign, forged and NULL states,
//! `fmi2SerializedFMUstateSize`/`fmi2SerializeFMUstate` into exact, short and NULL
//! buffers, and `fmi2DeSerializeFMUstate` of good, truncated, bit-flipped, crafted (a
//! recomputed checksum over a NaN time, an impossible state, random bytes), foreign and
//! garbage buffers.

use std::ptr;

use fmi_host::ffi::Fmi2FmuState;

use super::{timed, Buf, Rec, Session, Snap, Want};
use crate::fuzz::standard::{Func, St};
use crate::serialized::{layout, reseal};

/// Most FMU states kept per instance, and serialized buffers per FMU.
const MAX_STATES: usize = 12;
const MAX_BUFS: usize = 8;

/// A state pointer that is no live state of this FMU's instances: a freed one, NULL, or
/// a forged copy (in memory of the fuzzer's own).
fn bad_state(s: &mut Session, ti: usize) -> Fmi2FmuState {
    let t = &s.targets[ti];
    // By the order they were freed, whatever their addresses (the draws depend on the seed
    // alone); one whose address a live state took again is passed as NULL instead.
    let dead = t.dead_states.clone();
    match s.rng.below(3) {
        0 if !dead.is_empty() => match *s.rng.pick(&dead) {
            p if s.targets[ti].is_live_state(p) => ptr::null_mut(),
            p => p,
        },
        1 => {
            let mut b = Box::new([0u64; 32]);
            b[0] = s.rng.next_u64();
            let p = b.as_mut_ptr().cast();
            s.forged.push(b);
            if s.forged.len() > 8 {
                s.forged.remove(0);
            }
            p
        }
        _ => ptr::null_mut(),
    }
}

impl Session {
    fn own_state(&mut self, ti: usize, k: usize, known: bool) -> Option<usize> {
        let idx: Vec<usize> = self
            .inst(ti, k)
            .states
            .iter()
            .enumerate()
            .filter(|(_, s)| !known || s.rec.is_some())
            .map(|(i, _)| i)
            .collect();
        (!idx.is_empty()).then(|| *self.rng.pick(&idx))
    }

    /// A live state of another instance of this FMU: (instance, index).
    fn other_state(&mut self, ti: usize, k: usize) -> Option<(usize, usize)> {
        let mut all = Vec::new();
        for (j, inst) in self.targets[ti].live.iter().enumerate() {
            if j != k {
                all.extend(
                    inst.states
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| s.rec.is_some())
                        .map(|(i, _)| (j, i)),
                );
            }
        }
        (!all.is_empty()).then(|| *self.rng.pick(&all))
    }

    pub(super) fn get_fmu_state(&mut self, ti: usize, k: usize) {
        let Some(get) = self.targets[ti].f.get_fmu_state else {
            return;
        };
        if self.inst(ti, k).states.len() >= MAX_STATES {
            return self.free_fmu_state(ti, k);
        }
        let inst = self.inst(ti, k);
        let (c, st, rec) = (
            inst.c,
            inst.st,
            Rec {
                st: inst.st,
                time: inst.time,
                stop: inst.stop,
            },
        );
        let variant = self.rng.weighted(&[80, 15, 5]);
        let update = if variant == 1 {
            self.own_state(ti, k, false)
        } else {
            None
        };
        let mut p: Fmi2FmuState = update.map_or(ptr::null_mut(), |i| self.inst(ti, k).states[i].p);
        let null = variant == 2;
        let want = if null { Want::Refused } else { Want::Ok };
        let out: *mut Fmi2FmuState = if null { ptr::null_mut() } else { &mut p };
        // SAFETY: a live instance; `out` is NULL (to be refused) or holds NULL or a live
        // state of this instance.
        let s = timed(&mut self.tally, Func::GetFmuState, || unsafe {
            get(c, out)
        });
        if !self.judge(ti, k, Func::GetFmuState, st, want, s, || {
            format!("update {update:?}, null {null}")
        }) || !Func::GetFmuState.allowed_in(st)
        {
            return;
        }
        if p.is_null() {
            return self.wrong(ti, "fmi2GetFMUstate succeeded with a NULL state".into());
        }
        let states = &mut self.inst_mut(ti, k).states;
        if let Some(i) = update {
            states[i] = Snap { p, rec: Some(rec) };
        } else {
            states.push(Snap { p, rec: Some(rec) });
        }
    }

    pub(super) fn set_fmu_state(&mut self, ti: usize, k: usize) {
        let Some(set) = self.targets[ti].f.set_fmu_state else {
            return;
        };
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let variant = self.rng.weighted(&[70, 20, 10]);
        let (p, want, rec) = match (
            variant,
            self.own_state(ti, k, true),
            self.other_state(ti, k),
        ) {
            (0, Some(i), _) => {
                let s = &self.inst(ti, k).states[i];
                (s.p, Want::Ok, s.rec)
            }
            (2, _, Some((j, i))) => {
                let s = &self.targets[ti].live[j].states[i];
                (s.p, Want::Any, s.rec)
            }
            _ => (bad_state(self, ti), Want::Refused, None),
        };
        // SAFETY: a live instance; `p` is one of its states, another instance's, or a
        // pointer the FMU must refuse without reading it.
        let s = timed(&mut self.tally, Func::SetFmuState, || unsafe { set(c, p) });
        if self.judge(ti, k, Func::SetFmuState, st, want, s, || {
            format!("variant {variant}")
        }) && Func::SetFmuState.allowed_in(st)
        {
            // (A success on a bad state was judged wrong already.)
            if let Some(r) = rec {
                let inst = self.inst_mut(ti, k);
                inst.st = r.st;
                inst.time = r.time;
                inst.stop = r.stop;
                inst.discard = None;
            }
        }
    }

    pub(super) fn free_fmu_state(&mut self, ti: usize, k: usize) {
        let Some(free) = self.targets[ti].f.free_fmu_state else {
            return;
        };
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let variant = self.rng.weighted(&[70, 10, 10, 5, 5]);
        let own = self.own_state(ti, k, false);
        let other = self.other_state(ti, k);
        let (mut p, want, owner) = match (variant, own, other) {
            (0, Some(i), _) => (self.inst(ti, k).states[i].p, Want::Ok, Some((k, i))),
            (1, _, _) => (ptr::null_mut(), Want::Ok, None),
            (3, _, Some((j, i))) => (
                self.targets[ti].live[j].states[i].p,
                Want::Any,
                Some((j, i)),
            ),
            (4, _, _) => (ptr::null_mut(), Want::Any, None),
            _ => {
                let p = bad_state(self, ti);
                // A NULL state is ignored (FMI 2.0 §2.1.8), not refused.
                let want = if p.is_null() { Want::Ok } else { Want::Refused };
                (p, want, None)
            }
        };
        let p_in = p;
        let out: *mut Fmi2FmuState = if variant == 4 {
            ptr::null_mut()
        } else {
            &mut p
        };
        // SAFETY: a live instance; `out` is NULL or holds NULL, a live state, or a pointer
        // the FMU must refuse without reading it.
        let s = timed(&mut self.tally, Func::FreeFmuState, || unsafe {
            free(c, out)
        });
        let success = self.judge(ti, k, Func::FreeFmuState, st, want, s, || {
            format!("variant {variant}")
        });
        if success && Func::FreeFmuState.allowed_in(st) {
            if let Some((j, i)) = owner {
                let snap = self.targets[ti].live[j].states.swap_remove(i);
                self.targets[ti].dead_states.push(snap.p);
            }
            if variant != 4 && !p.is_null() {
                self.wrong(
                    ti,
                    format!("fmi2FreeFMUstate left the state pointer {p_in:?} set"),
                );
            }
        }
    }

    /// `fmi2SerializedFMUstateSize`, then `fmi2SerializeFMUstate` into a buffer of that
    /// size (or a shorter one, or NULL); a good buffer is kept for deserialization.
    pub(super) fn serialize(&mut self, ti: usize, k: usize) {
        let f = self.targets[ti].f;
        let (Some(size_of), Some(ser)) = (f.serialized_fmu_state_size, f.serialize_fmu_state)
        else {
            return;
        };
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let own = self.own_state(ti, k, false);
        let (p, rec, mut want) = match own {
            Some(i) if self.rng.chance(0.95) => {
                let s = &self.inst(ti, k).states[i];
                (s.p, s.rec, Want::Ok)
            }
            _ => (bad_state(self, ti), None, Want::Refused),
        };
        let null = self.rng.chance(0.03);
        if null {
            want = Want::Refused;
        }
        let mut size = 0usize;
        let out: *mut usize = if null { ptr::null_mut() } else { &mut size };
        // SAFETY: a live instance; `p` is its state or one to be refused unread.
        let s = timed(&mut self.tally, Func::SerializedFmuStateSize, || unsafe {
            size_of(c, p, out)
        });
        if !self.judge(ti, k, Func::SerializedFmuStateSize, st, want, s, || {
            format!("null {null}")
        }) || !Func::SerializedFmuStateSize.allowed_in(st)
        {
            return;
        }
        if size == 0 {
            return self.wrong(ti, "fmi2SerializedFMUstateSize gave 0".into());
        }
        let variant = self.rng.weighted(&[85, 10, 5]);
        let n = match variant {
            1 => self.rng.below(size),
            _ => size,
        };
        let mut buf = vec![0u8; size];
        let bp = if variant == 2 {
            ptr::null_mut()
        } else {
            buf.as_mut_ptr().cast()
        };
        let want = if variant == 0 {
            Want::Ok
        } else {
            Want::Refused
        };
        let st = self.inst(ti, k).st;
        // SAFETY: a live instance and its state; `n <= size` writable bytes (or NULL).
        let s = timed(&mut self.tally, Func::SerializeFmuState, || unsafe {
            ser(c, p, bp, n)
        });
        if self.judge(ti, k, Func::SerializeFmuState, st, want, s, || {
            format!("size {size}, given {n}, variant {variant}")
        }) && variant == 0
            && Func::SerializeFmuState.allowed_in(st)
        {
            let bufs = &mut self.targets[ti].bufs;
            let b = Buf { bytes: buf, rec };
            if bufs.len() < MAX_BUFS {
                bufs.push(b);
            } else {
                let i = self.rng.below(MAX_BUFS);
                self.targets[ti].bufs[i] = b;
            }
        }
    }

    /// `fmi2DeSerializeFMUstate` of a buffer of one of the kinds in the module docs.
    pub(super) fn deserialize(&mut self, ti: usize, k: usize) {
        let Some(de) = self.targets[ti].f.deserialize_fmu_state else {
            return;
        };
        if self.inst(ti, k).states.len() >= MAX_STATES {
            return self.free_fmu_state(ti, k);
        }
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let other = (ti + 1) % self.targets.len();
        let variant = self.rng.weighted(&[45, 10, 10, 8, 5, 7, 5, 5, 5]);
        let source = if variant == 7 { other } else { ti };
        let pool = &self.targets[source].bufs;
        let Some(good) = (!pool.is_empty()).then(|| self.rng.below(pool.len())) else {
            return self.serialize(ti, k);
        };
        let Buf { bytes, rec } = &self.targets[source].bufs[good];
        let (mut bytes, mut rec) = (bytes.clone(), *rec);
        let len = bytes.len();
        let restorable = |r: Option<Rec>| r.is_some_and(|r| !matches!(r.st, St::Error | St::Fatal));
        let mut want = if restorable(rec) { Want::Ok } else { Want::Any };
        let payload = layout(&bytes).map(|l| l.payload_at);
        let r = &mut self.rng;
        match (variant, payload) {
            (0, _) => {}
            (1, _) => {
                bytes.truncate(r.below(len));
                want = Want::Refused;
            }
            (2, _) => {
                let bit = r.below(8 * len);
                bytes[bit / 8] ^= 1 << (bit % 8);
                want = Want::Refused;
            }
            (3, Some(p)) if p + 9 <= len => {
                bytes[p + 1..p + 9].copy_from_slice(&f64::NAN.to_le_bytes());
                reseal(&mut bytes);
                want = Want::Refused;
            }
            (4, Some(p)) if p < len => {
                bytes[p] = *r.pick(&[0u8, 4, 6, 9, 200]);
                reseal(&mut bytes);
                want = Want::Refused;
            }
            (5, Some(p)) if p < len => {
                for _ in 0..=r.below(4) {
                    let i = p + r.below(len - p);
                    bytes[i] = r.next_u64() as u8;
                }
                reseal(&mut bytes);
                rec = None;
                want = Want::Any;
            }
            (6, _) => {
                bytes = (0..r.below(256)).map(|_| r.next_u64() as u8).collect();
                want = Want::Refused;
            }
            (7, _) => want = Want::Refused,
            _ => {
                bytes.clear();
                want = Want::Refused;
            }
        }
        let update = if self.rng.chance(0.1) {
            self.own_state(ti, k, false)
        } else {
            None
        };
        let mut p: Fmi2FmuState = update.map_or(ptr::null_mut(), |i| self.inst(ti, k).states[i].p);
        let null_out = self.rng.chance(0.02);
        if null_out {
            want = Want::Refused;
        }
        let null_bytes = variant == 8 && self.rng.chance(0.5);
        let (bp, n) = if null_bytes {
            (ptr::null(), 16)
        } else {
            (bytes.as_ptr().cast(), bytes.len())
        };
        let out: *mut Fmi2FmuState = if null_out { ptr::null_mut() } else { &mut p };
        // SAFETY: a live instance; `n` readable bytes at `bp` (or NULL, to be refused);
        // `out` NULL or holding NULL or a live state of this instance.
        let s = timed(&mut self.tally, Func::DeSerializeFmuState, || unsafe {
            de(c, bp, n, out)
        });
        let args = || format!("variant {variant}, {n} of {len} bytes, update {update:?}");
        if !self.judge(ti, k, Func::DeSerializeFmuState, st, want, s, args)
            || !Func::DeSerializeFmuState.allowed_in(st)
        {
            return;
        }
        if p.is_null() {
            return self.wrong(
                ti,
                "fmi2DeSerializeFMUstate succeeded with a NULL state".into(),
            );
        }
        let states = &mut self.inst_mut(ti, k).states;
        match update {
            Some(i) => states[i] = Snap { p, rec },
            None => states.push(Snap { p, rec }),
        }
    }
}
