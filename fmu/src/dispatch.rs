//! The Real variables' dispatch, precomputed from the table when it is built: one dense
//! array indexed by the Real value reference, each entry holding everything an
//! `fmi2GetReal` or `fmi2SetReal` of that variable needs (its accessors, its bounds as
//! plain numbers, the states in which `fmi2SetReal` may set it). A get or set is one
//! bounds check and one entry, in place of the value reference's table position, the
//! variable behind it, its kind and its optional bounds and the settable mask looked up
//! one after the other. The table ([`VariableTable`](crate::table::VariableTable)) stays
//! the single source: every entry is derived from its variable, in value-reference order.

use crate::state::{Function, StateMask};
use crate::variable::{RealVar, Setter, Variable};

/// What a get or set of one Real variable needs.
#[derive(Debug)]
pub(crate) struct RealSlot<M: 'static> {
    /// The getter.
    pub(crate) get: fn(&M) -> f64,
    /// The setter (inputs and parameters).
    pub(crate) set: Option<Setter<M, f64>>,
    /// The input-derivative hook to call with `0.0` when the input is set: none when the
    /// setter clears the derivative itself ([`RealVar::setter_clears_derivative`]).
    pub(crate) clear_derivative: Option<fn(&mut M, f64)>,
    /// The lower bound, at least the lowest finite number (which it is when the variable
    /// has none).
    pub(crate) lo: f64,
    /// The upper bound, at most the largest finite number (which it is when the variable
    /// has none).
    pub(crate) hi: f64,
    /// The states in which `fmi2SetReal` may set it: those `fmi2SetReal` may be called in
    /// and the variable's own ([`StateMask::settable`]), empty without a setter.
    pub(crate) set_in: StateMask,
    /// The variable's position in the table (its name, for messages).
    pub(crate) index: usize,
}

impl<M: 'static> RealSlot<M> {
    /// The entry of the Real variable `v` at table position `index`.
    pub(crate) fn new(index: usize, v: &Variable<M>, r: &RealVar<M>) -> Self {
        let settable = StateMask::settable(v.causality, v.variability);
        let set_in = if r.set.is_some() {
            settable.and(Function::SetReal.allowed())
        } else {
            StateMask::EMPTY
        };
        RealSlot {
            get: r.get,
            set: r.set,
            clear_derivative: if r.setter_clears_derivative {
                None
            } else {
                r.set_derivative
            },
            lo: r.min.map_or(f64::MIN, |lo| lo.max(f64::MIN)),
            hi: r.max.map_or(f64::MAX, |hi| hi.min(f64::MAX)),
            set_in,
            index,
        }
    }

    /// Whether `x` is finite and within the bounds (which check failed is found out by the
    /// caller's general path). Two comparisons: the bounds are finite, so `lo <= x <= hi`
    /// excludes both infinities, and NaN fails every comparison.
    #[inline(always)]
    pub(crate) fn admits(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::FmiState;
    use model_description::types::Variability;

    struct M(f64);
    fn set(m: &mut M, v: f64) -> Result<(), crate::ModelError> {
        m.0 = v;
        Ok(())
    }

    fn slot(v: &Variable<M>) -> RealSlot<M> {
        match &v.kind {
            crate::Kind::Real(r) => RealSlot::new(0, v, r),
            _ => unreachable!("a Real"),
        }
    }

    #[test]
    fn bounds_finiteness_and_states_come_from_the_variable() {
        let input = Variable::<M>::real("u", |m| m.0)
            .input()
            .set_real(set)
            .start(0.0)
            .min(-1.0)
            .max(2.0);
        let s = slot(&input);
        assert!(s.admits(-1.0) && s.admits(2.0) && s.admits(0.5));
        assert!(!s.admits(-1.5) && !s.admits(2.5) && !s.admits(f64::NAN));
        // An input may be set wherever fmi2SetReal may be called.
        assert_eq!(s.set_in, Function::SetReal.allowed());

        let unbounded = Variable::<M>::real("p", |m| m.0)
            .parameter(Variability::Fixed)
            .set_real(set)
            .start(0.0);
        let s = slot(&unbounded);
        assert!(s.admits(f64::MAX) && s.admits(-f64::MAX));
        assert!(!s.admits(f64::INFINITY) && !s.admits(f64::NEG_INFINITY) && !s.admits(f64::NAN));
        // A fixed parameter only before initialization ends.
        assert!(s.set_in.contains(FmiState::Instantiated));
        assert!(s.set_in.contains(FmiState::InitializationMode));
        assert!(!s.set_in.contains(FmiState::StepComplete));

        // Bounds on one side only: the other side still refuses its infinity.
        let above = Variable::<M>::real("a", |m| m.0)
            .input()
            .set_real(set)
            .start(0.0)
            .min(-1.0);
        let s = slot(&above);
        assert!(s.admits(-1.0) && s.admits(f64::MAX));
        assert!(!s.admits(f64::INFINITY) && !s.admits(-1.5) && !s.admits(f64::NAN));
        let below = Variable::<M>::real("b", |m| m.0)
            .input()
            .set_real(set)
            .start(0.0)
            .max(2.0);
        let s = slot(&below);
        assert!(s.admits(2.0) && s.admits(f64::MIN));
        assert!(!s.admits(f64::NEG_INFINITY) && !s.admits(2.5) && !s.admits(f64::NAN));

        let output = Variable::<M>::real("y", |m| m.0).output();
        assert_eq!(slot(&output).set_in, StateMask::EMPTY);

        // The derivative is cleared after a set by the hook, unless the setter does it.
        fn hook(m: &mut M, r: f64) {
            m.0 = r;
        }
        let with_hook = Variable::<M>::real("w", |m| m.0)
            .input()
            .set_real(set)
            .set_derivative(hook)
            .start(0.0);
        assert!(slot(&with_hook).clear_derivative.is_some());
        let clearing = with_hook.setter_clears_derivative();
        assert!(slot(&clearing).clear_derivative.is_none());
    }
}
