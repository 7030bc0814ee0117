//! Finding entries: by slot ([`entry`], [`position`], checked at compile time to be
//! one per slot), by name ([`by_name`], [`NAMES`]), and the per-group accessors
//! (`Input::entry`, `Device::ALL`, `Input::check`, …) that the configuration structs
//! and the hot paths use.

use super::entry::Entry;
use super::slot::{Calculated, Device, Electronic, Input, Noise, Numeric, Output, Slot};
use super::table::CONTRACT;
use crate::error::{GyroError, Range};

/// Whether two slots are the same (in a `const` context, where `==` is not available).
const fn same(a: Slot, b: Slot) -> bool {
    match (a, b) {
        (Slot::Input(x), Slot::Input(y)) => x as u8 == y as u8,
        (Slot::Output(x), Slot::Output(y)) => x as u8 == y as u8,
        (Slot::Device(x), Slot::Device(y)) => x as u8 == y as u8,
        (Slot::Electronics(x), Slot::Electronics(y)) => x as u8 == y as u8,
        (Slot::Numerics(x), Slot::Numerics(y)) => x as u8 == y as u8,
        (Slot::Noise(x), Slot::Noise(y)) => x as u8 == y as u8,
        (Slot::Calculated(x), Slot::Calculated(y)) => x as u8 == y as u8,
        _ => false,
    }
}

/// The table position of `slot`: every slot has exactly one entry (checked when the
/// constants below are evaluated, so a missing or doubled entry does not compile).
pub const fn position(slot: Slot) -> usize {
    let mut i = 0;
    let mut found = usize::MAX;
    while i < CONTRACT.len() {
        if same(CONTRACT[i].slot, slot) {
            assert!(found == usize::MAX, "a slot has two entries in CONTRACT");
            found = i;
        }
        i += 1;
    }
    assert!(found != usize::MAX, "a slot has no entry in CONTRACT");
    found
}

/// The entry of `slot`.
pub const fn entry(slot: Slot) -> &'static Entry {
    &CONTRACT[position(slot)]
}

/// The entry called `name` (a linear search: for names given by people, not hot paths).
pub fn by_name(name: &str) -> Option<&'static Entry> {
    CONTRACT.iter().find(|e| e.name == name)
}

/// The names of [`CONTRACT`], in table order.
pub static NAMES: [&str; CONTRACT.len()] = {
    let mut names = [""; CONTRACT.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = CONTRACT[i].name;
        i += 1;
    }
    names
};

/// Table positions of the members of a slot group, and each member's entry.
macro_rules! group {
    ($ty:ident, $variant:ident) => {
        impl $ty {
            /// Table positions of [`ALL`](Self::ALL) (each entry exists once, checked at
            /// compile time).
            const POSITIONS: [usize; Self::ALL.len()] = {
                let mut p = [0; Self::ALL.len()];
                let mut i = 0;
                while i < p.len() {
                    p[i] = position(Slot::$variant(Self::ALL[i]));
                    i += 1;
                }
                p
            };

            /// Its table entry.
            #[inline]
            pub const fn entry(self) -> &'static Entry {
                &CONTRACT[Self::POSITIONS[self as usize]]
            }

            /// Its contract name.
            #[inline]
            pub const fn name(self) -> &'static str {
                self.entry().name
            }

            /// Its start value (the library's default).
            #[inline]
            pub const fn start(self) -> f64 {
                self.entry().start_value()
            }
        }
    };
}

group!(Input, Input);
group!(Output, Output);
group!(Device, Device);
group!(Electronic, Electronics);
group!(Numeric, Numerics);
group!(Noise, Noise);
group!(Calculated, Calculated);

impl Input {
    /// The accepted values.
    #[inline]
    pub const fn range(self) -> Range {
        range_of(Slot::Input(self))
    }

    /// Check a value of this input: finite and in its range.
    #[inline]
    pub fn check(self, value: f64) -> Result<(), GyroError> {
        let range = self.range();
        if range.contains(value) {
            Ok(())
        } else {
            Err(self.refused(value))
        }
    }

    #[cold]
    #[inline(never)]
    fn refused(self, value: f64) -> GyroError {
        let name = self.name();
        if value.is_finite() {
            GyroError::OutOfRange {
                name,
                value,
                range: self.range(),
            }
        } else {
            GyroError::NotFinite { name, value }
        }
    }

    /// Check a time derivative of this input: finite.
    pub fn check_derivative(self, value: f64) -> Result<(), GyroError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(GyroError::DerivativeNotFinite {
                name: self.name(),
                value,
            })
        }
    }
}

/// The range of a range-checked entry (`[-inf, inf]` for one that has none).
pub const fn range_of(slot: Slot) -> Range {
    match entry(slot).range {
        Some(r) => r,
        None => Range::closed(f64::NEG_INFINITY, f64::INFINITY),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::entry::Kind;

    #[test]
    fn names_are_unique_and_settable_entries_have_valid_starts() {
        for (k, e) in CONTRACT.iter().enumerate() {
            assert!(CONTRACT[..k].iter().all(|q| q.name != e.name), "{}", e.name);
            assert_eq!(e.is_settable(), e.start.is_some(), "{}", e.name);
            if let Some(s) = e.start {
                e.check(s).unwrap_or_else(|err| panic!("{}: {err}", e.name));
            }
            let is_known = |n: &&str| by_name(n).is_some_and(Entry::is_settable);
            assert!(e.depends_on.iter().all(is_known), "{}", e.name);
            if matches!(e.kind, Kind::Real | Kind::Integer) && e.is_settable() {
                assert!(e.range.is_some(), "{} is settable but has no range", e.name);
            }
        }
    }

    #[test]
    fn checks_refuse_just_outside_and_accept_the_bounds() {
        for e in CONTRACT.iter().filter(|e| e.is_settable()) {
            if let Some(r) = e.range {
                e.check(r.min).unwrap();
                e.check(r.max).unwrap();
                for v in [r.min.next_down(), r.max.next_up()] {
                    let m = e.check(v).unwrap_err().to_string();
                    assert!(m.contains(e.name) && m.contains(&r.to_string()), "{m}");
                }
            }
        }
        assert!(entry(Slot::Numerics(Numeric::Fidelity)).check(2.0).is_err());
        assert!(Input::Rate.check(f64::NAN).is_err());
    }
}
