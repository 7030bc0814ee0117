//! Reading and writing variables: the `fmi2Get*`/`fmi2Set*` methods of [`Instance`] and
//! `fmi2SetRealInputDerivatives`.
//!
//! A value is accepted when the variable is an input or parameter (not constant) and
//! the state allows its variability ([`StateMask::settable`](crate::state::StateMask::settable)). Reals must be finite and
//! within `[min, max]`; enumerations must be item values. A call either applies all its
//! values or none: everything the table can check is checked first, and a setter that
//! still fails has the values before the call restored. A refused value is `fmi2Discard`
//! and leaves the instance in its state, so a master can go on with the old value
//! ([`FmiError::status`]); an unknown value reference or a variable that cannot be set in
//! the state is `fmi2Error`.

use model_description::types::Causality;

use crate::dispatch::RealSlot;
use crate::error::{
    length_mismatch, model_error, non_finite, non_finite_value, not_settable, real_out_of_range,
    unknown_vr, FmiError,
};
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::state::Function;
use crate::status::ModelError;
use crate::variable::{Access, Kind, Setter, StrGetter, StrSetter, Variable};

/// A Real's setter and the derivative hook to call with `0.0` after it
/// ([`Instance::real_setter`]).
pub(crate) type RealSetter<M> = (Setter<M, f64>, Option<fn(&mut M, f64)>);

/// Up to this many values per set call are handled without allocation.
const SMALL_SET: usize = 16;

impl<M: FmuModel> Instance<M> {
    #[inline]
    fn lookup(&self, f: Function, access: Access, vr: u32) -> Result<usize, FmiError> {
        match self.table.lookup(access, vr) {
            Some(i) => Ok(i),
            None => Err(unknown_vr(f, access, vr)),
        }
    }

    /// The shape of `fmi2GetReal`/`Integer`/`Boolean`: the state check, the lengths, then
    /// each value reference looked up among the variables of `access` and read by `read`
    /// (`None` for a kind `access` never finds).
    #[inline(always)]
    fn get_values<T>(
        &mut self,
        f: Function,
        access: Access,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Kind<M>, &M) -> Option<T>,
    ) -> Result<(), FmiError> {
        self.guard(f)?;
        check_len(f, vrs.len(), out.len())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = self.lookup(f, access, *vr)?;
            if let Some(x) = read(&self.table.variables()[i].kind, &self.model) {
                *o = x;
            }
        }
        Ok(())
    }

    /// `fmi2GetReal`. A non-finite value is never returned with OK: it is
    /// [`FmiError::NonFiniteValue`] naming the variable.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        let f = Function::GetReal;
        self.guard(f)?;
        check_len(f, vrs.len(), out.len())?;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let Some(r) = self.table.real(vr) else {
                return Err(unknown_vr(f, Access::Real, vr));
            };
            *o = (r.get)(&self.model);
        }
        match out.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(k) => Err(self.non_finite_at(f, vrs[k], out[k])),
        }
    }

    /// The getter of [`get_real`](Self::get_real) of the one value `vr` when the state
    /// allows the call and `vr` is a Real; `None` otherwise, with nothing read:
    /// `get_real` then tells why. The ABI's path for the usual call, inlined into it,
    /// calls the getter on [`model`](Self::model) and checks the value finite.
    #[inline(always)]
    pub(crate) fn real_getter(&self, vr: u32) -> Option<fn(&M) -> f64> {
        if !Function::GetReal.allowed().contains(self.clock.state) {
            return None;
        }
        Some(self.table.real(vr)?.get)
    }

    /// The error of the non-finite value `x` of the Real `vr` (out of line).
    #[cold]
    #[inline(never)]
    pub(crate) fn non_finite_at(&self, f: Function, vr: u32, x: f64) -> FmiError {
        let name = self
            .table
            .lookup(Access::Real, vr)
            .map_or("?", |i| self.table.variables()[i].name);
        non_finite_value(f, name, x, self.clock.time)
    }

    /// `fmi2GetInteger` (Integer and Enumeration variables).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        self.get_values(
            Function::GetInteger,
            Access::Integer,
            vrs,
            out,
            |k, m| match k {
                Kind::Integer(v) => Some((v.get)(m)),
                Kind::Enumeration(v) => Some((v.get)(m)),
                _ => None,
            },
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), FmiError> {
        self.get_values(
            Function::GetBoolean,
            Access::Boolean,
            vrs,
            out,
            |k, m| match k {
                Kind::Boolean(v) => Some((v.get)(m)),
                _ => None,
            },
        )
    }

    /// `fmi2GetString`: the strings are appended to `out`.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut Vec<String>) -> Result<(), FmiError> {
        let f = Function::GetString;
        self.guard(f)?;
        let mut vals = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let i = self.lookup(f, Access::String, *vr)?;
            if let Kind::String(v) = &self.table.variables()[i].kind {
                vals.push((v.get)(&self.model).to_owned());
            }
        }
        out.extend(vals);
        Ok(())
    }

    /// Whether variable `i` may be set in the current state (one bit test of the mask
    /// computed at instantiation).
    #[inline]
    fn check_settable(&self, f: Function, i: usize) -> Result<&'static Variable<M>, FmiError> {
        let v = &self.table.variables()[i];
        if self.settable[i].contains(self.clock.state) {
            Ok(v)
        } else {
            Err(not_settable(
                f,
                v.name,
                v.causality,
                v.variability,
                self.clock.state,
            ))
        }
    }

    /// Everything the table can check about `x` for the Real variable `vr`: settable now,
    /// finite, within `[min, max]`; the variable's dispatch entry.
    #[inline]
    fn check_real(&self, f: Function, vr: u32, x: f64) -> Result<&RealSlot<M>, FmiError> {
        let Some(r) = self.table.real(vr) else {
            return Err(unknown_vr(f, Access::Real, vr));
        };
        let v = self.check_settable(f, r.index)?;
        if !r.admits(x) {
            return Err(refused_real(f, v, x));
        }
        Ok(r)
    }

    /// `fmi2SetReal`: all values or none (see the module docs).
    ///
    /// Two passes: the first checks every value (nothing is stored: a lookup is an index
    /// into a table), the second applies them, keeping the value each setter replaces so
    /// that a failing setter can have the earlier ones restored. A single value (the usual
    /// call) has nothing earlier to restore and needs no buffer at all.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let f = Function::SetReal;
        self.guard(f)?;
        check_len(f, vrs.len(), values.len())?;
        if let ([vr], [x]) = (vrs, values) {
            let r = self.check_real(f, *vr, *x)?;
            return match (r.set, r.clear_derivative) {
                (Some(set), d) => apply_real(&mut self.model, set, d, *x),
                (None, _) => Ok(()),
            };
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.check_real(f, vr, x)?;
        }
        // Old values on the stack for the usual few values, no allocation.
        let mut old_stack = [0.0f64; SMALL_SET];
        let mut old_heap = Vec::new();
        let old: &mut [f64] = if vrs.len() <= SMALL_SET {
            &mut old_stack[..vrs.len()]
        } else {
            old_heap.resize(vrs.len(), 0.0);
            &mut old_heap[..]
        };
        for (k, (&vr, &x)) in vrs.iter().zip(values).enumerate() {
            // Found: the first pass checked every value reference.
            let Some(r) = self.table.real(vr) else {
                continue;
            };
            let Some(set) = r.set else { continue };
            old[k] = (r.get)(&self.model);
            if let Err(error) = set(&mut self.model, x) {
                for j in (0..k).rev() {
                    if let Some(sj) = self.table.real(vrs[j]).and_then(|rj| rj.set) {
                        // Restoring a value the setter accepted before cannot fail.
                        let _ = sj(&mut self.model, old[j]);
                    }
                }
                return Err(model_error(f, error));
            }
            if let Some(d) = r.clear_derivative {
                d(&mut self.model, 0.0);
            }
        }
        Ok(())
    }

    /// The setter of [`set_real`](Self::set_real) of the one value `x` for `vr`, and the
    /// derivative hook to call with `0.0` after it succeeds, when every check passes (the
    /// state allows the call and the variable to be set, `x` is finite and within its
    /// bounds). `None` when a check fails, with nothing changed: `set_real` then tells
    /// why. The ABI's path for the usual call, inlined into it, calls them on the model
    /// as `set_real` does ([`apply_real`]: a setter's error is
    /// [`model_error`]`(SetReal, ..)`).
    #[inline(always)]
    pub(crate) fn real_setter(&self, vr: u32, x: f64) -> Option<RealSetter<M>> {
        let r = self.table.real(vr)?;
        if !(r.set_in.contains(self.clock.state) && r.admits(x)) {
            return None;
        }
        // `set_in` is empty for a variable without a setter.
        Some((r.set?, r.clear_derivative))
    }

    /// The shape of `fmi2SetInteger`/`Boolean`/`String`, all values or none (see the
    /// module docs): the state check, the lengths; then every value reference looked up
    /// among the variables of `access` and checked settable, and `pick` checks the value
    /// against the variable and gives its setter and getter (`None`: nothing to set); only
    /// when every value has passed are they applied, in order, each replaced value saved
    /// so that a failing setter has the earlier ones restored, latest first.
    fn set_values<X: Assign<M>>(
        &mut self,
        f: Function,
        access: Access,
        vrs: &[u32],
        values: &[X],
        pick: impl Fn(&'static Variable<M>, X) -> Result<Option<(X::Set, X::Get)>, FmiError>,
    ) -> Result<(), FmiError> {
        self.guard(f)?;
        check_len(f, vrs.len(), values.len())?;
        let mut plan = Vec::with_capacity(vrs.len());
        for (vr, &x) in vrs.iter().zip(values) {
            let i = self.lookup(f, access, *vr)?;
            let v = self.check_settable(f, i)?;
            if let Some((set, get)) = pick(v, x)? {
                plan.push((set, get, x));
            }
        }
        let old: Vec<X::Old> = plan
            .iter()
            .map(|&(_, get, _)| X::save(&self.model, get))
            .collect();
        for (k, &(set, _, x)) in plan.iter().enumerate() {
            if let Err(error) = X::apply(&mut self.model, set, x) {
                for (&(set, _, _), old) in plan[..k].iter().zip(&old).rev() {
                    // Restoring a value the setter accepted before cannot fail.
                    let _ = X::restore(&mut self.model, set, old);
                }
                return Err(FmiError::Model {
                    function: f.name(),
                    error,
                });
            }
        }
        Ok(())
    }

    /// `fmi2SetInteger` (Integer and Enumeration variables).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        let f = Function::SetInteger;
        self.set_values(f, Access::Integer, vrs, values, |v, x| match &v.kind {
            Kind::Integer(iv) => {
                if iv.min.is_some_and(|lo| x < lo) || iv.max.is_some_and(|hi| x > hi) {
                    return Err(FmiError::OutOfRange {
                        function: f.name(),
                        name: v.name,
                        value: x.to_string(),
                        min: iv.min.map_or("-inf".into(), |m| m.to_string()),
                        max: iv.max.map_or("inf".into(), |m| m.to_string()),
                    });
                }
                Ok(iv.set.map(|set| (set, iv.get)))
            }
            Kind::Enumeration(e) => {
                if !e.declared_type.contains(x) {
                    return Err(FmiError::NotAnItem {
                        function: f.name(),
                        name: v.name,
                        value: x,
                        declared_type: e.declared_type.name,
                        items: e
                            .declared_type
                            .items
                            .iter()
                            .map(|it| format!("{} = {}", it.name, it.value))
                            .collect::<Vec<_>>()
                            .join(", "),
                    });
                }
                Ok(e.set.map(|set| (set, e.get)))
            }
            _ => Ok(None),
        })
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        self.set_values(
            Function::SetBoolean,
            Access::Boolean,
            vrs,
            values,
            |v, _| {
                Ok(match &v.kind {
                    Kind::Boolean(b) => b.set.map(|set| (set, b.get)),
                    _ => None,
                })
            },
        )
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        self.set_values(Function::SetString, Access::String, vrs, values, |v, _| {
            Ok(match &v.kind {
                Kind::String(s) => s.set.map(|set| (set, s.get)),
                _ => None,
            })
        })
    }

    /// `fmi2SetRealInputDerivatives`: first derivatives of Real inputs that have a
    /// derivative hook; any other order is an error.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), FmiError> {
        let f = Function::SetRealInputDerivatives;
        self.guard(f)?;
        check_len(f, vrs.len(), orders.len())?;
        check_len(f, vrs.len(), values.len())?;
        let vars = self.table.variables();
        let mut plan = Vec::with_capacity(vrs.len());
        for ((vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let i = self.lookup(f, Access::Real, *vr)?;
            let v = &vars[i];
            let hook = match &v.kind {
                Kind::Real(r) if v.causality == Causality::Input => r.set_derivative,
                _ => None,
            };
            let Some(hook) = hook else {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!("`{}` is not a Real input that accepts derivatives", v.name),
                });
            };
            if order != 1 {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!(
                        "derivative order {order} of `{}`: only first derivatives are supported (order 1)",
                        v.name
                    ),
                });
            }
            if !x.is_finite() {
                return Err(FmiError::NonFinite {
                    function: f.name(),
                    name: v.name,
                    value: x,
                });
            }
            plan.push((hook, x));
        }
        for (hook, x) in plan {
            hook(&mut self.model, x);
        }
        Ok(())
    }
}

/// A value type of the all-or-none setters ([`Instance::set_values`]): how the value a
/// setter replaces is saved, how a value is set, and how a saved one is put back.
trait Assign<M>: Copy {
    /// The variable's setter.
    type Set: Copy;
    /// The variable's getter.
    type Get: Copy;
    /// A saved value (owned: a string getter's result borrows the model).
    type Old;
    fn save(model: &M, get: Self::Get) -> Self::Old;
    fn apply(model: &mut M, set: Self::Set, x: Self) -> Result<(), ModelError>;
    fn restore(model: &mut M, set: Self::Set, old: &Self::Old) -> Result<(), ModelError>;
}

macro_rules! assign_copy {
    ($($t:ty),*) => {$(
        impl<M> Assign<M> for $t {
            type Set = Setter<M, $t>;
            type Get = fn(&M) -> $t;
            type Old = $t;
            fn save(model: &M, get: Self::Get) -> $t {
                get(model)
            }
            fn apply(model: &mut M, set: Self::Set, x: $t) -> Result<(), ModelError> {
                set(model, x)
            }
            fn restore(model: &mut M, set: Self::Set, old: &$t) -> Result<(), ModelError> {
                set(model, *old)
            }
        }
    )*};
}
assign_copy!(i32, bool);

impl<M> Assign<M> for &str {
    type Set = StrSetter<M>;
    type Get = StrGetter<M>;
    type Old = String;
    fn save(model: &M, get: Self::Get) -> String {
        get(model).to_owned()
    }
    fn apply(model: &mut M, set: Self::Set, x: &str) -> Result<(), ModelError> {
        set(model, x)
    }
    fn restore(model: &mut M, set: Self::Set, old: &String) -> Result<(), ModelError> {
        set(model, old)
    }
}

/// Set a Real to `x` (checked) with its setter `set`; a set input's derivative is cleared
/// (`clear_derivative`, its hook, called with `0.0`; none when the setter clears it).
#[inline(always)]
fn apply_real<M>(
    model: &mut M,
    set: Setter<M, f64>,
    clear_derivative: Option<fn(&mut M, f64)>,
    x: f64,
) -> Result<(), FmiError> {
    set(model, x).map_err(|error| model_error(Function::SetReal, error))?;
    if let Some(d) = clear_derivative {
        d(model, 0.0);
    }
    Ok(())
}

/// The error of a Real value `x` that [`RealSlot::admits`] refuses for `v`: not finite,
/// or outside `[min, max]` (out of line).
#[cold]
#[inline(never)]
fn refused_real<M>(f: Function, v: &Variable<M>, x: f64) -> FmiError {
    let (min, max) = match &v.kind {
        Kind::Real(r) => (r.min, r.max),
        _ => (None, None),
    };
    if x.is_finite() {
        real_out_of_range(f, v.name, x, min, max)
    } else {
        non_finite(f, v.name, x)
    }
}

#[inline]
fn check_len(f: Function, nvr: usize, nvalues: usize) -> Result<(), FmiError> {
    if nvr == nvalues {
        Ok(())
    } else {
        Err(length_mismatch(f, nvr, nvalues))
    }
}
