//! The FMU's variable table, generated from the gyro's contract table
//! ([`gyro::contract::CONTRACT`]): one [`Variable`] per entry, in the contract's order
//! (the value references, numbered per type in table order, are the contract's), with
//! the entry's causality, variability, unit, display unit, start value, range (declared
//! as `min`/`max`), description and dependencies. Nothing here is written twice: a new
//! entry of the contract is a new variable of the FMU.
//!
//! Each variable's accessors are chosen at compile time by the entry's slot: the
//! functions below are generic over the entry's table position `K`, so the slot is a
//! constant in each instance and a get or set compiles to the field access it names (no
//! lookup by name on any call). The FMU's enumeration values are the contract's item
//! indices plus one (FMI enumerations are customarily numbered from 1); an Integer's
//! declared range is the contract's narrowed to what an `fmi2Integer` holds.

use fmu::types::Variability as FmiVariability;
use fmu::{EnumItem, EnumType, ModelError, Variable};
use gyro::contract::{
    Calculated, Entry, Enumeration, Input, Kind, Output, Slot, Variability, CONTRACT, FIDELITY,
    MODE_MATCHING, PRESET,
};

use crate::model::{EigenGyro, DEFAULT_MAX_INTERNAL_STEPS};

/// Shorthand for the table entries.
type V = Variable<EigenGyro>;

/// The table of the listed positions of [`CONTRACT`], the FMU's own variable, then the
/// positions appended to the contract after it (so that no value reference moves).
macro_rules! table {
    ($($k:literal)*; $own:expr; $($k2:literal)*) => {
        [$(variable::<$k>()),*, $own, $(variable::<$k2>()),*]
    };
}
/// The FMU variables: the contract's entries up to `tuning_gain_limit` (the length is
/// checked at compile time), the one the FMI layer adds, the work budget of a step (not a
/// parameter of the gyro: of the FMI call), then the contract's entries appended after it
/// (the second wave's), so every variable keeps its value reference.
pub static VARIABLES: [V; CONTRACT.len() + 1] = table!(
    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32
    33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48;
    V::max_internal_steps(
        |m| m.max_internal_steps,
        |m, v| {
            m.max_internal_steps = v;
            Ok(())
        },
        DEFAULT_MAX_INTERNAL_STEPS,
        "work budget of one fmi2DoStep, in internal steps: one internal step is the work of 12 right-hand-side evaluations (an attempted adaptive integrator step); the rest of the work is charged its measured multiple of an evaluation (an exponential substep about 5/12, a noise-grid segment 2/12, an operator build 28 evaluations plus 10 per matrix product of its phi functions, 14 + 3 per doubling). A step that needs more returns fmi2Discard with the state rolled back to its start (fmi2LastSuccessfulTime = the step's start): the same step stops at the same point on any machine, and the default keeps a call under about 0.2 s on a 2020s x86-64 core"
    );
    49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66
);

/// The enumeration types of the contract, as the FMU declares them.
pub static ENUM_TYPES: &[&EnumType] = &[&FIDELITY_TYPE, &PRESET_TYPE, &MODE_MATCHING_TYPE];

/// `Fidelity`, from [`FIDELITY`].
static FIDELITY_TYPE: EnumType = enum_type(&FIDELITY, &FIDELITY_ITEMS);

static FIDELITY_ITEMS: [EnumItem; FIDELITY.items.len()] = enum_items(&FIDELITY);

/// `Preset`, from [`PRESET`].
static PRESET_TYPE: EnumType = enum_type(&PRESET, &PRESET_ITEMS);

static PRESET_ITEMS: [EnumItem; PRESET.items.len()] = enum_items(&PRESET);

/// `ModeMatching`, from [`MODE_MATCHING`].
static MODE_MATCHING_TYPE: EnumType = enum_type(&MODE_MATCHING, &MODE_MATCHING_ITEMS);

static MODE_MATCHING_ITEMS: [EnumItem; MODE_MATCHING.items.len()] = enum_items(&MODE_MATCHING);

/// The FMU type of a contract enumeration.
const fn enum_type(e: &'static Enumeration, items: &'static [EnumItem]) -> EnumType {
    EnumType {
        name: e.name,
        description: Some(e.description),
        items,
    }
}

/// The items of a contract enumeration, valued from 1.
const fn enum_items<const N: usize>(e: &'static Enumeration) -> [EnumItem; N] {
    assert!(e.items.len() == N && e.meanings.len() == N);
    let mut items = [const {
        EnumItem {
            name: "",
            value: 0,
            description: "",
        }
    }; N];
    let mut i = 0;
    while i < N {
        items[i] = EnumItem {
            name: e.items[i],
            value: i as i32 + 1,
            description: e.meanings[i],
        };
        i += 1;
    }
    items
}

/// The FMU type of the enumeration `e` (one of [`FIDELITY`], [`PRESET`],
/// [`MODE_MATCHING`]; another fails to compile until it has its type here).
const fn declared_type(e: &'static Enumeration) -> &'static EnumType {
    if same_str(e.name, FIDELITY.name) {
        &FIDELITY_TYPE
    } else if same_str(e.name, PRESET.name) {
        &PRESET_TYPE
    } else if same_str(e.name, MODE_MATCHING.name) {
        &MODE_MATCHING_TYPE
    } else {
        panic!("a contract enumeration without an FMU type")
    }
}

const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The FMU variable of contract entry `K`.
const fn variable<const K: usize>() -> V {
    let e = &CONTRACT[K];
    let mut v = match (e.slot, e.kind) {
        (Slot::Input(_), _) => V::real(e.name, get_input::<K>)
            .input()
            .set_real(set_input::<K>)
            .set_derivative(set_input_derivative::<K>)
            // `EigenGyro::set_input` clears the input's derivative (staged or on the gyro).
            .setter_clears_derivative(),
        (Slot::Output(_), Kind::Boolean) => V::boolean(e.name, get_flag_output::<K>).output(),
        (Slot::Output(_), _) => V::real(e.name, get_output::<K>).output(),
        (Slot::Calculated(_), _) => V::real(e.name, get_calculated::<K>).calculated_parameter(),
        (_, Kind::Real) => V::real(e.name, get_param::<K>)
            .parameter(FmiVariability::Fixed)
            .set_real(set_param::<K>),
        (_, Kind::Boolean) => V::boolean(e.name, get_flag::<K>)
            .parameter(FmiVariability::Fixed)
            .set_boolean(set_flag::<K>),
        (_, Kind::Integer) => V::integer(e.name, get_integer::<K>)
            .parameter(FmiVariability::Fixed)
            .set_integer(set_integer::<K>),
        (_, Kind::Enumeration(en)) => V::enumeration(e.name, declared_type(en), get_item::<K>)
            .parameter(FmiVariability::Fixed)
            .set_integer(set_item::<K>),
    };
    v = v.variability(match e.variability {
        Variability::Continuous => FmiVariability::Continuous,
        Variability::Discrete => FmiVariability::Discrete,
        Variability::Fixed => FmiVariability::Fixed,
    });
    if !e.unit.is_empty() {
        v = v.unit(e.unit);
    }
    if !e.display_unit.is_empty() {
        v = v.display_unit(e.display_unit);
    }
    if let Some(s) = e.start {
        v = match e.kind {
            Kind::Real => v.start(s),
            Kind::Boolean => v.start_bool(s != 0.0),
            Kind::Integer => v.start_int(s as i32),
            Kind::Enumeration(_) => v.start_int(s as i32 + 1),
        };
    }
    if let Some(r) = e.range {
        v = match e.kind {
            Kind::Real => v.min(r.min).max(r.max),
            // `as` saturates: the contract's range narrowed to an fmi2Integer's.
            Kind::Integer => v.int_range(r.min as i32, r.max as i32),
            Kind::Boolean | Kind::Enumeration(_) => panic!("a range on a Boolean or item"),
        };
    }
    v.description(e.description).depends_on(e.depends_on)
}

/// The input of entry `k` (a compile error for another slot).
const fn input_of(k: usize) -> Input {
    match CONTRACT[k].slot {
        Slot::Input(i) => i,
        _ => panic!("not an input"),
    }
}

const fn output_of(k: usize) -> Output {
    match CONTRACT[k].slot {
        Slot::Output(o) => o,
        _ => panic!("not an output"),
    }
}

const fn calculated_of(k: usize) -> Calculated {
    match CONTRACT[k].slot {
        Slot::Calculated(c) => c,
        _ => panic!("not a calculated parameter"),
    }
}

const fn entry<const K: usize>() -> &'static Entry {
    &CONTRACT[K]
}

#[inline]
fn get_input<const K: usize>(m: &EigenGyro) -> f64 {
    m.inputs().get(const { input_of(K) })
}

#[inline]
fn set_input<const K: usize>(m: &mut EigenGyro, v: f64) -> Result<(), ModelError> {
    m.set_input(const { input_of(K) }, v)
}

#[inline]
fn set_input_derivative<const K: usize>(m: &mut EigenGyro, v: f64) {
    m.set_input_derivative(const { input_of(K) }, v);
}

#[inline]
fn get_output<const K: usize>(m: &EigenGyro) -> f64 {
    m.outputs().get(const { output_of(K) })
}

#[inline]
fn get_flag_output<const K: usize>(m: &EigenGyro) -> bool {
    m.outputs().get(const { output_of(K) }) != 0.0
}

fn get_calculated<const K: usize>(m: &EigenGyro) -> f64 {
    m.calculated(const { calculated_of(K) })
}

fn get_param<const K: usize>(m: &EigenGyro) -> f64 {
    m.param(entry::<K>())
}

fn set_param<const K: usize>(m: &mut EigenGyro, v: f64) -> Result<(), ModelError> {
    m.set_param(entry::<K>(), v)
}

fn get_flag<const K: usize>(m: &EigenGyro) -> bool {
    m.param(entry::<K>()) != 0.0
}

fn set_flag<const K: usize>(m: &mut EigenGyro, v: bool) -> Result<(), ModelError> {
    m.set_param(entry::<K>(), f64::from(u8::from(v)))
}

/// Staged through the FMU, the value is within an `fmi2Integer`'s range.
fn get_integer<const K: usize>(m: &EigenGyro) -> i32 {
    m.param(entry::<K>()) as i32
}

fn set_integer<const K: usize>(m: &mut EigenGyro, v: i32) -> Result<(), ModelError> {
    m.set_param(entry::<K>(), f64::from(v))
}

fn get_item<const K: usize>(m: &EigenGyro) -> i32 {
    m.param(entry::<K>()) as i32 + 1
}

/// The layer passes item values only (1-based); the contract's index is one less.
fn set_item<const K: usize>(m: &mut EigenGyro, v: i32) -> Result<(), ModelError> {
    m.set_param(entry::<K>(), f64::from(v) - 1.0)
}
