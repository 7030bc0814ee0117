//! The variable table of a model, checked and indexed: value references, O(1)
//! dispatch by value reference, log categories, and the GUID it is stamped with.
//!
//! # Value references
//! Variables are numbered per access type in table order: the first Real is `vr = 0`,
//! the second Real `vr = 1`, the first Integer or Enumeration `vr = 0`, and so on. A
//! lookup is an index into a `Vec` per access type — no string comparison.
//!
//! # GUID
//! [`VariableTable::build`] (in [`guid`](crate::guid)) stamps the checked table with
//! the hash of the description generated from it; [`VariableTable::guid`] returns it.

use model_description::types::{Causality, Variability};

use crate::dispatch::RealSlot;
use crate::model::{FmuModel, LogCategoryDef};
use crate::variable::{Access, EnumType, Kind, Variable};

/// Log categories every FMU built with this layer declares, before the model's own.
pub const LAYER_LOG_CATEGORIES: &[LogCategoryDef] = &[
    LogCategoryDef {
        name: "logStatusWarning",
        description: "Calls that returned fmi2Warning (always logged)",
    },
    LogCategoryDef {
        name: "logStatusDiscard",
        description: "Calls that returned fmi2Discard (always logged)",
    },
    LogCategoryDef {
        name: "logStatusError",
        description: "Calls that returned fmi2Error (always logged)",
    },
    LogCategoryDef {
        name: "logStatusFatal",
        description: "Calls that returned fmi2Fatal (always logged)",
    },
    LogCategoryDef {
        name: "logCalls",
        description: "Every FMI function call with its arguments (debug)",
    },
];

/// A mistake in a model's variable table or metadata, found when the table is built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Two variables (or a variable and an enumeration type) share a name.
    #[error("the name `{0}` is used twice")]
    DuplicateName(&'static str),
    /// A variable has an empty name.
    #[error("variable {index} has an empty name")]
    EmptyName {
        /// Position in the table.
        index: usize,
    },
    /// A unit is not in the model's unit definitions.
    #[error("variable `{variable}` uses unit `{unit}`, which is not declared")]
    UndeclaredUnit {
        /// Variable.
        variable: &'static str,
        /// Unit.
        unit: &'static str,
    },
    /// A display unit is not a display unit of the variable's unit.
    #[error("variable `{variable}`: `{display}` is not a display unit of `{unit}`")]
    UnknownDisplayUnit {
        /// Variable.
        variable: &'static str,
        /// Unit (empty when the variable has none).
        unit: &'static str,
        /// Display unit.
        display: &'static str,
    },
    /// A dependency names no variable, or one that is not a known (input or parameter).
    #[error("variable `{variable}` depends on `{dependency}`, which is not an input or parameter of the table")]
    BadDependency {
        /// Variable.
        variable: &'static str,
        /// Dependency name.
        dependency: &'static str,
    },
    /// An input or parameter has no setter.
    #[error("`{0}` is an input or parameter but has no setter")]
    MissingSetter(&'static str),
    /// A variable that the environment cannot set has a setter.
    #[error("`{variable}` has causality {causality} and must not have a setter")]
    UnexpectedSetter {
        /// Variable.
        variable: &'static str,
        /// Its causality.
        causality: Causality,
    },
    /// An input or parameter has no start value.
    #[error("`{0}` is an input or parameter but has no start value")]
    MissingStart(&'static str),
    /// A derivative hook on something other than a Real input.
    #[error("`{0}` has an input-derivative hook but is not a continuous Real input")]
    DerivativeHookNotInput(&'static str),
    /// A start value outside `[min, max]` or not an enumeration item.
    #[error("`{variable}`: start value {start} is not allowed ({reason})")]
    BadStart {
        /// Variable.
        variable: &'static str,
        /// Start (formatted).
        start: String,
        /// Why.
        reason: &'static str,
    },
    /// More variables of one type than value references.
    #[error("more than 2^32 variables of type {0}")]
    TooManyVariables(Access),
    /// Two log categories share a name.
    #[error("log category `{0}` is declared twice")]
    DuplicateCategory(&'static str),
    /// Writing the model description failed.
    #[error("cannot write the model description: {0}")]
    Description(String),
}

/// A model's variable table, checked and indexed.
#[derive(Debug)]
pub struct VariableTable<M: 'static> {
    vars: &'static [Variable<M>],
    vrs: Vec<u32>,
    by_vr: [Vec<usize>; 4],
    /// The Reals' dispatch, indexed by value reference ([`dispatch`](crate::dispatch)).
    reals: Vec<RealSlot<M>>,
    enum_types: Vec<&'static EnumType>,
    categories: Vec<LogCategoryDef>,
    guid: String,
}

impl<M: FmuModel> VariableTable<M> {
    /// Check and index `M`'s table, with an empty GUID (the description it is hashed
    /// from is generated from this table: [`VariableTable::build`] stamps it).
    pub(crate) fn checked() -> Result<Self, TableError> {
        let vars = M::variables();
        let info = M::info();
        let mut counters = [0u32; 4];
        let mut vrs = Vec::with_capacity(vars.len());
        let mut by_vr: [Vec<usize>; 4] = Default::default();
        let mut reals = Vec::new();
        let mut names = std::collections::HashSet::new();
        let mut enum_types: Vec<&'static EnumType> = M::enum_types().to_vec();
        for (index, v) in vars.iter().enumerate() {
            if v.name.is_empty() {
                return Err(TableError::EmptyName { index });
            }
            if !names.insert(v.name) {
                return Err(TableError::DuplicateName(v.name));
            }
            let access = v.kind.access();
            let slot = &mut counters[access as usize];
            vrs.push(*slot);
            *slot = slot
                .checked_add(1)
                .ok_or(TableError::TooManyVariables(access))?;
            by_vr[access as usize].push(index);
            check_variable(v, vars)?;
            if let Kind::Enumeration(e) = &v.kind {
                if !enum_types
                    .iter()
                    .any(|t| std::ptr::eq(*t, e.declared_type) || t.name == e.declared_type.name)
                {
                    enum_types.push(e.declared_type);
                }
            }
            if let Kind::Real(r) = &v.kind {
                reals.push(RealSlot::new(index, v, r));
                if let Some(unit) = r.unit {
                    let Some(def) = info.units.iter().find(|u| u.name == unit) else {
                        return Err(TableError::UndeclaredUnit {
                            variable: v.name,
                            unit,
                        });
                    };
                    if let Some(d) = r.display_unit {
                        if !def.display_units.iter().any(|(n, _, _)| *n == d) {
                            return Err(TableError::UnknownDisplayUnit {
                                variable: v.name,
                                unit,
                                display: d,
                            });
                        }
                    }
                } else if let Some(d) = r.display_unit {
                    return Err(TableError::UnknownDisplayUnit {
                        variable: v.name,
                        unit: "",
                        display: d,
                    });
                }
            }
        }
        for t in &enum_types {
            if !names.insert(t.name) {
                return Err(TableError::DuplicateName(t.name));
            }
        }
        let mut categories: Vec<LogCategoryDef> = LAYER_LOG_CATEGORIES.to_vec();
        for c in info.log_categories {
            if categories.iter().any(|k| k.name == c.name) {
                return Err(TableError::DuplicateCategory(c.name));
            }
            categories.push(*c);
        }
        Ok(VariableTable {
            vars,
            vrs,
            by_vr,
            reals,
            enum_types,
            categories,
            guid: String::new(),
        })
    }

    /// Set the GUID computed from this table's description.
    pub(crate) fn stamp_guid(&mut self, guid: String) {
        self.guid = guid;
    }
}

fn check_variable<M>(v: &Variable<M>, vars: &[Variable<M>]) -> Result<(), TableError> {
    let settable = v.is_settable_known();
    if settable && !v.kind.has_setter() {
        return Err(TableError::MissingSetter(v.name));
    }
    if !settable && v.kind.has_setter() {
        return Err(TableError::UnexpectedSetter {
            variable: v.name,
            causality: v.causality,
        });
    }
    if settable && !v.kind.has_start() {
        return Err(TableError::MissingStart(v.name));
    }
    for &d in v.depends_on {
        let ok = vars.iter().any(|k| k.name == d && k.is_settable_known());
        if !ok {
            return Err(TableError::BadDependency {
                variable: v.name,
                dependency: d,
            });
        }
    }
    match &v.kind {
        Kind::Real(r) => {
            if r.set_derivative.is_some()
                && !(v.causality == Causality::Input && v.variability == Variability::Continuous)
            {
                return Err(TableError::DerivativeHookNotInput(v.name));
            }
            if let Some(s) = r.start {
                if r.min.is_some_and(|lo| s < lo)
                    || r.max.is_some_and(|hi| s > hi)
                    || !s.is_finite()
                {
                    return Err(TableError::BadStart {
                        variable: v.name,
                        start: s.to_string(),
                        reason: "outside [min, max] or not finite",
                    });
                }
            }
        }
        Kind::Integer(i) => {
            if let Some(s) = i.start {
                if i.min.is_some_and(|lo| s < lo) || i.max.is_some_and(|hi| s > hi) {
                    return Err(TableError::BadStart {
                        variable: v.name,
                        start: s.to_string(),
                        reason: "outside [min, max]",
                    });
                }
            }
        }
        Kind::Enumeration(e) => {
            if let Some(s) = e.start {
                if !e.declared_type.contains(s) {
                    return Err(TableError::BadStart {
                        variable: v.name,
                        start: s.to_string(),
                        reason: "not an item value of the enumeration",
                    });
                }
            }
        }
        Kind::Boolean(_) | Kind::String(_) => {}
    }
    Ok(())
}

impl<M: 'static> VariableTable<M> {
    /// All variables in table (= XML) order.
    pub fn variables(&self) -> &'static [Variable<M>] {
        self.vars
    }

    /// Value reference of the variable at table position `index`.
    pub fn value_reference(&self, index: usize) -> u32 {
        self.vrs[index]
    }

    /// Table position of the variable with access type `access` and value reference
    /// `vr`, in O(1).
    #[inline]
    pub fn lookup(&self, access: Access, vr: u32) -> Option<usize> {
        self.by_vr[access as usize].get(vr as usize).copied()
    }

    /// The dispatch entry of the Real with value reference `vr`, in O(1).
    #[inline(always)]
    pub(crate) fn real(&self, vr: u32) -> Option<&RealSlot<M>> {
        self.reals.get(vr as usize)
    }

    /// The variable with this name (linear search; not for hot paths).
    pub fn by_name(&self, name: &str) -> Option<(usize, &'static Variable<M>)> {
        self.vars.iter().enumerate().find(|(_, v)| v.name == name)
    }

    /// Enumeration types in XML order.
    pub fn enum_types(&self) -> &[&'static EnumType] {
        &self.enum_types
    }

    /// All log categories (the layer's, then the model's).
    pub fn log_categories(&self) -> &[LogCategoryDef] {
        &self.categories
    }

    /// Position of a log category.
    pub fn category_index(&self, name: &str) -> Option<usize> {
        self.categories.iter().position(|c| c.name == name)
    }

    /// The GUID (see the module docs).
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// Whether any Real input accepts derivatives (`canInterpolateInputs`).
    pub fn can_interpolate_inputs(&self) -> bool {
        self.vars
            .iter()
            .any(|v| matches!(&v.kind, Kind::Real(r) if r.set_derivative.is_some()))
    }
}
