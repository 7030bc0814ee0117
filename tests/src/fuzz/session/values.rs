//! The calls on variable values and time: `fmi2Get*`/`fmi2Set*` (declared, unknown and
//! wrong-type value references, NULL arrays, values inside and outside the declared
//! ranges, non-finite and extreme Reals, enumeration items and non-items), the input and
//! output derivatives, `fmi2DoStep` (steps of every size, wrong communication points,
//! non-finite, non-advancing and overflowing steps) and the status queries.

use std::ffi::c_char;
use std::ptr;

use fmi_host::ffi::{Fmi2Status, FMI2_DISCARD, FMI2_FALSE, FMI2_OK, FMI2_TRUE};

use super::{ok, timed, Session, Want};
use crate::fuzz::iface::{Base, Var};
use crate::fuzz::standard::{Func, Settable, St};

/// A value reference that is not one of `base`'s.
fn unknown_vr(s: &mut Session, ti: usize, base: Base) -> u32 {
    loop {
        let vr = match s.rng.below(3) {
            0 => u32::MAX,
            1 => s.rng.below(2000) as u32,
            _ => s.rng.next_u64() as u32,
        };
        if !s.targets[ti].iface.has(base, vr) {
            return vr;
        }
    }
}

/// A Real for `v` and what it lets a set expect.
fn real_value(s: &mut Session, v: &Var, st: St) -> (f64, Want) {
    let (lo, hi) = v.real_range;
    let r = &mut s.rng;
    let x = match r.weighted(&[55, 10, 10, 10, 15]) {
        0 => match v.start {
            Some(x0) if x0 != 0.0 => x0 * (1.0 + r.uniform(-0.3, 0.3)),
            _ if lo.is_finite() && hi.is_finite() => r.uniform(lo, hi),
            _ => r.uniform(-1.0, 1.0) * 10f64.powf(r.uniform(-3.0, 3.0)),
        },
        1 => *r.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        2 => *r.pick(&[
            1e308,
            -1e308,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            0.0,
            -0.0,
        ]),
        3 if lo.is_finite() && r.chance(0.5) => lo - lo.abs().max(1.0),
        3 if hi.is_finite() => hi + hi.abs().max(1.0),
        _ if lo.is_finite() && r.chance(0.3) => lo,
        _ if hi.is_finite() && r.chance(0.3) => hi,
        _ => r.uniform(-1e3, 1e3),
    };
    let want = match v.settable(st) {
        Settable::No => Want::Refused,
        _ if !x.is_finite() || x < lo || x > hi => Want::Refused,
        _ => Want::Any,
    };
    (x, want)
}

/// An Integer for `v` (Integer or Enumeration) and what it lets a set expect.
fn int_value(s: &mut Session, v: &Var, st: St) -> (i32, Want) {
    let (lo, hi) = v.int_range;
    let r = &mut s.rng;
    let x = if !v.items.is_empty() {
        if r.chance(0.8) {
            *r.pick(&v.items)
        } else {
            *r.pick(&[0, -1, 99, i32::MAX, i32::MIN])
        }
    } else if v.name == "max_internal_steps" {
        // The documented work budget: mostly small, so that steps stay quick, never above
        // its default (a larger budget is a master's choice of longer calls; the bound on
        // a call's time is for the default).
        let default = v.int_start.unwrap_or(1000).max(1);
        match r.below(20) {
            0 => *r.pick(&[0, -1, i32::MIN]),
            1 => default,
            2 => 1 + r.below(default as usize) as i32,
            _ => 1 + r.below(300) as i32,
        }
    } else {
        match r.below(5) {
            0 => *r.pick(&[i32::MIN, i32::MAX, 0, -1]),
            1 => lo.saturating_sub(1),
            2 => hi.saturating_add(1),
            _ => lo.max(-1000) + r.below((hi.min(1000) - lo.max(-1000)).max(0) as usize + 1) as i32,
        }
    };
    let want = match v.settable(st) {
        Settable::No => Want::Refused,
        _ if x < lo || x > hi || (!v.items.is_empty() && !v.items.contains(&x)) => Want::Refused,
        _ => Want::Any,
    };
    (x, want)
}

impl Session {
    /// `fmi2Get*` of `base` with 0 to 4 value references (declared, or one unknown, or a
    /// NULL array); the Reals when the call succeeded.
    pub(super) fn get_values(&mut self, ti: usize, k: usize, base: Base) -> Option<Vec<f64>> {
        let vrs: Vec<u32> = self.targets[ti].iface.of(base).map(|v| v.vr).collect();
        let mut pick = Vec::new();
        let variant = self.rng.weighted(&[75, 8, 10, 7]);
        let mut want = if base == Base::Real {
            Want::Any
        } else {
            Want::Ok
        };
        match variant {
            0 if !vrs.is_empty() => {
                for _ in 0..=self.rng.below(4) {
                    pick.push(*self.rng.pick(&vrs));
                }
            }
            1 => {}
            _ => {
                if !vrs.is_empty() {
                    pick.push(*self.rng.pick(&vrs));
                }
                let at = self.rng.below(pick.len() + 1);
                pick.insert(at, unknown_vr(self, ti, base));
                want = Want::Refused;
            }
        }
        let null = variant == 3;
        if null {
            want = Want::Refused;
        }
        self.get_vrs(ti, k, base, &pick, null, want)
    }

    /// `fmi2Get*` of `base` at `vrs` (`null`: the value references as a NULL array).
    pub(super) fn get_vrs(
        &mut self,
        ti: usize,
        k: usize,
        base: Base,
        vrs: &[u32],
        null: bool,
        want: Want,
    ) -> Option<Vec<f64>> {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let f = self.targets[ti].f;
        let n = vrs.len().max(usize::from(null) * 2);
        let vp = if null { ptr::null() } else { vrs.as_ptr() };
        let mut reals = vec![0.0f64; n];
        let mut ints = vec![0i32; n];
        let mut strs: Vec<*const c_char> = vec![ptr::null(); n];
        let func = match base {
            Base::Real => Func::GetReal,
            Base::Integer => Func::GetInteger,
            Base::Boolean => Func::GetBoolean,
            Base::String => Func::GetString,
        };
        // SAFETY: a live instance; `n` value references at `vp` (or NULL, to be refused)
        // and `n` writable values.
        let s = timed(&mut self.tally, func, || unsafe {
            match base {
                Base::Real => (f.get_real)(c, vp, n, reals.as_mut_ptr()),
                Base::Integer => (f.get_integer)(c, vp, n, ints.as_mut_ptr()),
                Base::Boolean => (f.get_boolean)(c, vp, n, ints.as_mut_ptr()),
                Base::String => (f.get_string)(c, vp, n, strs.as_mut_ptr()),
            }
        });
        let success = self.judge(ti, k, func, st, want, s, || {
            format!("vrs {vrs:?}, null {null}")
        });
        if !success || !func.allowed_in(st) {
            return None;
        }
        match base {
            Base::Real => self.non_finite(ti, func, &reals),
            Base::String if strs[..vrs.len()].iter().any(|p| p.is_null()) => self.wrong(
                ti,
                "fmi2GetString returned a NULL string with a success".into(),
            ),
            _ => {}
        }
        Some(if base == Base::Integer {
            ints.iter().map(|&i| f64::from(i)).collect()
        } else {
            reals
        })
    }

    /// `fmi2Set*` of `base`: 1 to 3 variables (mostly ones the state lets be set), values
    /// of every kind; a single refused value must leave the old one (read before and after).
    pub(super) fn set_values(&mut self, ti: usize, k: usize, base: Base) {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let vars: Vec<Var> = self.targets[ti].iface.of(base).cloned().collect();
        let settable: Vec<&Var> = vars
            .iter()
            .filter(|v| v.settable(st) == Settable::Yes)
            .collect();
        let mut chosen: Vec<Var> = Vec::new();
        for _ in 0..=self.rng.below(3).min(self.rng.below(3)) {
            if !settable.is_empty() && self.rng.chance(0.8) {
                chosen.push((*self.rng.pick(&settable)).clone());
            } else if !vars.is_empty() {
                chosen.push(self.rng.pick(&vars).clone());
            }
        }
        let mut vrs: Vec<u32> = chosen.iter().map(|v| v.vr).collect();
        let mut want = Want::Any;
        if chosen.is_empty() || self.rng.chance(0.07) {
            vrs.push(unknown_vr(self, ti, base));
            want = Want::Refused;
        }
        let null = self.rng.chance(0.03);
        if null {
            want = Want::Refused;
        }
        let mut reals = Vec::new();
        let mut ints = Vec::new();
        let names = [c"fuzz", c""];
        let mut strs: Vec<*const c_char> = Vec::new();
        for v in &chosen {
            let w = match base {
                Base::Real => {
                    let (x, w) = real_value(self, v, st);
                    reals.push(x);
                    w
                }
                Base::Integer => {
                    let (x, w) = int_value(self, v, st);
                    ints.push(x);
                    w
                }
                Base::Boolean => {
                    ints.push(
                        *self
                            .rng
                            .pick(&[FMI2_TRUE, FMI2_FALSE, FMI2_TRUE, FMI2_FALSE, 2, -1]),
                    );
                    if v.settable(st) == Settable::No {
                        Want::Refused
                    } else {
                        Want::Any
                    }
                }
                Base::String => {
                    if self.rng.chance(0.1) {
                        strs.push(ptr::null());
                        Want::Refused
                    } else {
                        strs.push(self.rng.pick(&names).as_ptr());
                        if v.settable(st) == Settable::No {
                            Want::Refused
                        } else {
                            Want::Any
                        }
                    }
                }
            };
            want = want.and(w);
        }
        // The unknown value reference (if any) gets a value too.
        reals.resize(vrs.len(), 0.0);
        ints.resize(vrs.len(), 0);
        strs.resize(vrs.len(), names[0].as_ptr());
        // A single Real or Integer in a state where it can be read: read it before.
        let single = vrs.len() == 1 && !null && want != Want::Ok;
        let check_old = single
            && matches!(base, Base::Real | Base::Integer)
            && matches!(st, St::InitializationMode | St::StepComplete)
            && chosen.len() == 1;
        let before = if check_old {
            match self.get_vrs(ti, k, base, &vrs, false, Want::Any) {
                Some(v) if self.inst(ti, k).st == st => Some(v),
                _ => return,
            }
        } else {
            None
        };
        let f = self.targets[ti].f;
        let n = vrs.len();
        let vp = if null { ptr::null() } else { vrs.as_ptr() };
        let func = match base {
            Base::Real => Func::SetReal,
            Base::Integer => Func::SetInteger,
            Base::Boolean => Func::SetBoolean,
            Base::String => Func::SetString,
        };
        // SAFETY: a live instance; `n` value references (or NULL, to be refused) and `n`
        // values.
        let s = timed(&mut self.tally, func, || unsafe {
            match base {
                Base::Real => (f.set_real)(c, vp, n, reals.as_ptr()),
                Base::Integer => (f.set_integer)(c, vp, n, ints.as_ptr()),
                Base::Boolean => (f.set_boolean)(c, vp, n, ints.as_ptr()),
                Base::String => (f.set_string)(c, vp, n, strs.as_ptr()),
            }
        });
        let names: Vec<&str> = chosen.iter().map(|v| v.name.as_str()).collect();
        let args = || format!("{names:?} vrs {vrs:?} = reals {reals:?} ints {ints:?}, null {null}");
        self.judge(ti, k, func, st, want, s, args);
        if let (Some(old), FMI2_DISCARD) = (before, s) {
            if let Some(now) = self.get_vrs(ti, k, base, &vrs, false, Want::Ok) {
                if now
                    .iter()
                    .zip(&old)
                    .any(|(a, b)| a.to_bits() != b.to_bits())
                {
                    self.wrong(ti, format!("{} refused {names:?} with fmi2Discard but the value changed: {old:?} -> {now:?}", func.name()));
                }
            }
        }
    }

    /// `fmi2SetRealInputDerivatives`, `fmi2GetRealOutputDerivatives`,
    /// `fmi2GetDirectionalDerivative`.
    pub(super) fn derivatives(&mut self, ti: usize, k: usize, func: Func) {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let t = &self.targets[ti];
        let f = t.f;
        let of = |causality| -> Vec<u32> {
            t.iface
                .of(Base::Real)
                .filter(|v| v.causality == causality)
                .map(|v| v.vr)
                .collect()
        };
        use model_description::types::Causality;
        let (inputs, outputs) = (of(Causality::Input), of(Causality::Output));
        let (provides, max_order, interpolates) = (
            t.iface.provides_directional_derivative,
            t.iface.max_output_derivative_order,
            t.iface.can_interpolate_inputs,
        );
        let mut want = Want::Any;
        let r = &mut self.rng;
        let order: i32 = *r.pick(&[1, 1, 1, 2, 0, -1]);
        let mut vr = match (func, r.below(10)) {
            (Func::SetRealInputDerivatives, 0..=7) if !inputs.is_empty() => *r.pick(&inputs),
            (_, 0..=7) if func != Func::SetRealInputDerivatives && !outputs.is_empty() => {
                *r.pick(&outputs)
            }
            _ => {
                want = Want::Refused;
                u32::MAX
            }
        };
        let value = *r.pick(&[0.5, -2.0, 0.0, 1e3, f64::NAN]);
        let mut out = [0.0f64; 1];
        let status: Fmi2Status = match func {
            Func::SetRealInputDerivatives => {
                if !inputs.contains(&vr) || order < 1 || !value.is_finite() || !interpolates {
                    want = Want::Refused;
                }
                // SAFETY: a live instance; arrays of one element.
                timed(&mut self.tally, func, || unsafe {
                    (f.set_real_input_derivatives)(c, &vr, 1, &order, &value)
                })
            }
            Func::GetRealOutputDerivatives => {
                if order < 1 || order as u32 > max_order {
                    want = Want::Refused;
                }
                // SAFETY: as above.
                timed(&mut self.tally, func, || unsafe {
                    (f.get_real_output_derivatives)(c, &vr, 1, &order, out.as_mut_ptr())
                })
            }
            _ => {
                let Some(g) = f.get_directional_derivative else {
                    return;
                };
                if !provides {
                    want = Want::Refused;
                }
                let known = inputs.first().copied().unwrap_or(u32::MAX);
                if !outputs.contains(&vr) {
                    vr = u32::MAX;
                }
                let dv = [1.0];
                // SAFETY: as above.
                timed(&mut self.tally, func, || unsafe {
                    g(c, &vr, 1, &known, 1, dv.as_ptr(), out.as_mut_ptr())
                })
            }
        };
        let args = || format!("vr {vr}, order {order}, value {value}");
        if self.judge(ti, k, func, st, want, status, args) && func != Func::SetRealInputDerivatives
        {
            self.non_finite(ti, func, &out);
        }
    }

    /// `fmi2DoStep` from the current time (or a wrong one) over a step of any size.
    pub(super) fn do_step(&mut self, ti: usize, k: usize) {
        let inst = self.inst(ti, k);
        let (c, st, time, stop) = (inst.c, inst.st, inst.time, inst.stop);
        let f = self.targets[ti].f;
        let r = &mut self.rng;
        let now = time.unwrap_or(0.0);
        let t = match r.below(40) {
            0 => now + 1.0 + now.abs() * 1e-3,
            1 => f64::NAN,
            _ => now,
        };
        let h = match r.weighted(&[80, 6, 1, 13]) {
            0 => 10f64.powf(r.uniform(-5.0, -2.5)),
            1 => 10f64.powf(r.uniform(-2.5, 0.0)),
            2 => 10f64.powf(r.uniform(1.0, 300.0)),
            _ => *r.pick(&[0.0, -1e-3, f64::NAN, f64::INFINITY, 5e-324, f64::MAX, -0.0]),
        };
        let end = t + h;
        let mut want = Want::Any;
        let mismatch = time.is_some_and(|now| t != now);
        if !t.is_finite() || !h.is_finite() || h <= 0.0 || !end.is_finite() || end <= t || mismatch
        {
            want = Want::Refused;
        }
        if let Some(stop) = stop {
            if end > stop + 1e-9 * stop.abs().max(1.0) {
                want = Want::Refused;
            } else if end > stop {
                want = want.and(Want::Any);
            }
        }
        let no_prior = if r.chance(0.5) { FMI2_TRUE } else { FMI2_FALSE };
        // SAFETY: a live instance; plain values.
        let s = timed(&mut self.tally, Func::DoStep, || unsafe {
            (f.do_step)(c, t, h, no_prior)
        });
        let success = self.judge(ti, k, Func::DoStep, st, want, s, || {
            format!("t {t}, h {h}, time {time:?}, stop {stop:?}")
        });
        if !Func::DoStep.allowed_in(st) {
            return;
        }
        let inst = self.inst_mut(ti, k);
        if success {
            inst.time = Some(end);
        } else if s == FMI2_DISCARD {
            inst.st = St::StepFailed;
            inst.discard = Some((t, end));
        }
    }

    /// The five status queries, with the kind each is for, another kind, or none.
    pub(super) fn status(&mut self, ti: usize, k: usize, func: Func) {
        let inst = self.inst(ti, k);
        let (c, st, discard) = (inst.c, inst.st, inst.discard);
        let f = self.targets[ti].f;
        let own = match func {
            Func::GetStatus => 0,
            Func::GetRealStatus => 2,
            Func::GetBooleanStatus => 3,
            Func::GetStringStatus => 1,
            _ => self.rng.below(4) as i32,
        };
        let r = &mut self.rng;
        let kind = match r.below(10) {
            0 => *r.pick(&[-1, 4, 99]),
            1 => r.below(4) as i32,
            _ => own,
        };
        let null = r.chance(0.03);
        let mut want = if !(0..=3).contains(&kind) || null {
            Want::Refused
        } else {
            Want::Any
        };
        let after_discard = func == Func::GetRealStatus && kind == 2 && st == St::StepFailed;
        if after_discard && discard.is_some() && want == Want::Any {
            want = Want::Ok;
        }
        let mut real = 0.0f64;
        let mut int = 0i32;
        let mut text: *const c_char = ptr::null();
        // SAFETY: a live instance; one writable value (or NULL, to be refused).
        let s = timed(&mut self.tally, func, || unsafe {
            match func {
                Func::GetStatus => {
                    (f.get_status)(c, kind, if null { ptr::null_mut() } else { &mut int })
                }
                Func::GetRealStatus => {
                    (f.get_real_status)(c, kind, if null { ptr::null_mut() } else { &mut real })
                }
                Func::GetIntegerStatus => {
                    (f.get_integer_status)(c, kind, if null { ptr::null_mut() } else { &mut int })
                }
                Func::GetBooleanStatus => {
                    (f.get_boolean_status)(c, kind, if null { ptr::null_mut() } else { &mut int })
                }
                _ => (f.get_string_status)(c, kind, if null { ptr::null_mut() } else { &mut text }),
            }
        });
        if !self.judge(ti, k, func, st, want, s, || {
            format!("kind {kind}, null {null}")
        }) || !func.allowed_in(st)
        {
            return;
        }
        match func {
            Func::GetRealStatus => {
                self.non_finite(ti, func, &[real]);
                if let (true, Some((t0, t1))) = (after_discard && s == FMI2_OK, discard) {
                    if !(t0..=t1).contains(&real) {
                        self.wrong(ti, format!("fmi2LastSuccessfulTime {real} outside the discarded step [{t0}, {t1}]"));
                    }
                }
            }
            Func::GetStringStatus if text.is_null() && ok(s) => self.wrong(
                ti,
                "fmi2GetStringStatus returned NULL with a success".into(),
            ),
            _ => {}
        }
    }
}
