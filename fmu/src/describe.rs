//! What the variable table says to the outside: the typed `modelDescription.xml`
//! ([`model_description`](fn@model_description)) and the HTML documentation ([`documentation_html`]).
//!
//! # Model structure
//! * `Outputs`: every output, in table order, with the inputs of its `depends_on`
//!   list as dependencies (direct feedthrough at a communication point).
//! * `InitialUnknowns`: every output (their `initial` is calculated) and every
//!   calculated parameter, with the whole `depends_on` list (inputs and parameters,
//!   all of which have `initial = exact`), indices sorted ascending.
//!
//! The Co-Simulation capabilities are those the layer implements: variable
//! communication step size, input interpolation when any input has a derivative hook,
//! no output derivatives, FMU state get/set/serialize, any number of instances, no use
//! of the importer's memory functions, no asynchronous stepping.

use model_description::types::{Causality, Initial, VariableNamingConvention};
use model_description::{
    BaseUnit, BooleanVariable, CoSimulation, DefaultExperiment, DisplayUnit, EnumerationItem,
    EnumerationType, EnumerationVariable, FmiModelDescription, IntegerVariable, LogCategory,
    ModelStructure, RealVariable, ScalarVariable, SimpleType, SimpleTypeKind, StringVariable, Unit,
    Unknown, VariableKind,
};

use crate::model::FmuModel;
use crate::table::{TableError, VariableTable};
use crate::variable::{Kind, Variable};

/// The name of the tool written into `generationTool`.
pub const GENERATION_TOOL: &str = concat!("EigenGyro fmu export layer ", env!("CARGO_PKG_VERSION"));

/// The model description of `table`'s model, with `table.guid()` as GUID.
pub fn model_description<M: FmuModel>(table: &VariableTable<M>) -> FmiModelDescription {
    let info = M::info();
    let vars = table.variables();
    let index_of = |name: &str| -> Option<u32> {
        vars.iter()
            .position(|v| v.name == name)
            .and_then(|i| u32::try_from(i + 1).ok())
    };
    let deps = |v: &Variable<M>, inputs_only: bool| -> Vec<u32> {
        let mut d: Vec<u32> = v
            .depends_on
            .iter()
            .filter(|n| {
                !inputs_only
                    || vars
                        .iter()
                        .any(|k| k.name == **n && k.causality == Causality::Input)
            })
            .filter_map(|n| index_of(n))
            .collect();
        d.sort_unstable();
        d.dedup();
        d
    };
    let mut structure = ModelStructure::default();
    for (i, v) in vars.iter().enumerate() {
        let Ok(index) = u32::try_from(i + 1) else {
            break;
        };
        if v.causality == Causality::Output {
            structure
                .outputs
                .push(Unknown::with_dependencies(index, deps(v, true)));
        }
        let calc_output =
            v.causality == Causality::Output && !matches!(v.initial, Some(Initial::Exact));
        if calc_output || v.causality == Causality::CalculatedParameter {
            structure
                .initial_unknowns
                .push(Unknown::with_dependencies(index, deps(v, false)));
        }
    }
    FmiModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: table.guid().into(),
        description: Some(info.description.into()),
        author: non_empty(info.author),
        version: non_empty(info.version),
        copyright: non_empty(info.copyright),
        license: non_empty(info.license),
        generation_tool: Some(GENERATION_TOOL.into()),
        generation_date_and_time: None,
        variable_naming_convention: VariableNamingConvention::Flat,
        number_of_event_indicators: None,
        model_exchange: None,
        co_simulation: Some(CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: table.can_interpolate_inputs(),
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
            source_files: Vec::new(),
        }),
        unit_definitions: info
            .units
            .iter()
            .map(|u| {
                let [kg, m, s, a, k, mol, cd, rad] = u.exponents;
                Unit {
                    name: u.name.into(),
                    base_unit: Some(BaseUnit {
                        kg,
                        m,
                        s,
                        a,
                        k,
                        mol,
                        cd,
                        rad,
                        factor: u.factor,
                        offset: u.offset,
                    }),
                    display_units: u
                        .display_units
                        .iter()
                        .map(|(n, f, o)| DisplayUnit::new(*n, *f, *o))
                        .collect(),
                }
            })
            .collect(),
        type_definitions: table
            .enum_types()
            .iter()
            .map(|t| SimpleType {
                name: t.name.into(),
                description: t.description.map(Into::into),
                kind: SimpleTypeKind::Enumeration(EnumerationType {
                    quantity: None,
                    items: t
                        .items
                        .iter()
                        .map(|i| EnumerationItem {
                            name: i.name.into(),
                            value: i.value,
                            description: non_empty(i.description),
                        })
                        .collect(),
                }),
            })
            .collect(),
        log_categories: table
            .log_categories()
            .iter()
            .map(|c| LogCategory {
                name: c.name.into(),
                description: non_empty(c.description),
            })
            .collect(),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(info.default_experiment.start_time),
            stop_time: Some(info.default_experiment.stop_time),
            tolerance: Some(info.default_experiment.tolerance),
            step_size: Some(info.default_experiment.step_size),
        }),
        model_variables: vars
            .iter()
            .enumerate()
            .map(|(i, v)| scalar_variable(v, table.value_reference(i)))
            .collect(),
        model_structure: structure,
    }
}

fn non_empty(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| s.to_owned())
}

fn scalar_variable<M>(v: &Variable<M>, vr: u32) -> ScalarVariable {
    let kind = match &v.kind {
        Kind::Real(r) => VariableKind::Real(RealVariable {
            unit: r.unit.map(Into::into),
            display_unit: r.display_unit.map(Into::into),
            min: r.min,
            max: r.max,
            nominal: r.nominal,
            start: r.start,
            ..Default::default()
        }),
        Kind::Integer(i) => VariableKind::Integer(IntegerVariable {
            min: i.min,
            max: i.max,
            start: i.start,
            ..Default::default()
        }),
        Kind::Boolean(b) => VariableKind::Boolean(BooleanVariable {
            start: b.start,
            ..Default::default()
        }),
        Kind::String(s) => VariableKind::String(StringVariable {
            start: s.start.map(Into::into),
            ..Default::default()
        }),
        Kind::Enumeration(e) => VariableKind::Enumeration(EnumerationVariable {
            declared_type: e.declared_type.name.into(),
            start: e.start,
            ..Default::default()
        }),
    };
    let mut sv = ScalarVariable::new(v.name, vr, kind);
    sv.description = v.description.map(Into::into);
    sv.causality = v.causality;
    sv.variability = v.variability;
    sv.initial = v.initial;
    sv
}

/// `modelDescription.xml` of model `M` as text.
pub fn model_description_xml<M: FmuModel>() -> Result<String, TableError> {
    let table = VariableTable::<M>::build()?;
    model_description(&table)
        .to_xml_string()
        .map_err(|e| TableError::Description(e.to_string()))
}

fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn start_text<M>(v: &Variable<M>) -> String {
    match &v.kind {
        Kind::Real(r) => r.start.map(|x| x.to_string()).unwrap_or_default(),
        Kind::Integer(i) => i.start.map(|x| x.to_string()).unwrap_or_default(),
        Kind::Boolean(b) => b.start.map(|x| x.to_string()).unwrap_or_default(),
        Kind::String(s) => s.start.map(|x| format!("\"{x}\"")).unwrap_or_default(),
        Kind::Enumeration(e) => e
            .start
            .map(|s| {
                e.declared_type
                    .items
                    .iter()
                    .find(|i| i.value == s)
                    .map(|i| format!("{} ({s})", i.name))
                    .unwrap_or_else(|| s.to_string())
            })
            .unwrap_or_default(),
    }
}

fn range_text<M>(v: &Variable<M>) -> String {
    let fmt = |lo: Option<String>, hi: Option<String>| match (lo, hi) {
        (None, None) => String::new(),
        (lo, hi) => format!(
            "[{}, {}]",
            lo.unwrap_or_else(|| "−∞".into()),
            hi.unwrap_or_else(|| "∞".into())
        ),
    };
    match &v.kind {
        Kind::Real(r) => fmt(r.min.map(|x| x.to_string()), r.max.map(|x| x.to_string())),
        Kind::Integer(i) => fmt(i.min.map(|x| x.to_string()), i.max.map(|x| x.to_string())),
        _ => String::new(),
    }
}

/// `documentation/index.html` of model `M`: the model's own text, the variable table
/// (value reference, causality, variability, type, unit, display unit, start, range,
/// description), the enumeration types, the log categories, the capabilities and an
/// fmpy example.
pub fn documentation_html<M: FmuModel>() -> Result<String, TableError> {
    use std::fmt::Write as _;
    let table = VariableTable::<M>::build()?;
    let info = M::info();
    let mut h = String::new();
    let w = &mut h;
    // `write!` into a String cannot fail; the results are ignored on purpose below.
    let _ = write!(
        w,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:.2em .5em;text-align:left}}\
         code,pre{{background:#f4f4f4}}</style>\n</head>\n<body>\n<h1>{name}</h1>\n<p>{desc}</p>\n",
        name = esc(info.model_name),
        desc = esc(info.description)
    );
    let _ = writeln!(
        w,
        "<p>FMI 2.0 Co-Simulation FMU, model identifier <code>{}</code>, GUID <code>{}</code>.</p>",
        esc(info.model_identifier),
        esc(table.guid())
    );
    w.push_str("<h2>Model</h2>\n");
    w.push_str(info.documentation_html);
    w.push_str("\n<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>value reference</th><th>causality</th>\
                <th>variability</th><th>type</th><th>unit</th><th>display unit</th><th>start</th>\
                <th>range</th><th>description</th></tr>\n");
    for (i, v) in table.variables().iter().enumerate() {
        let (unit, display) = match &v.kind {
            Kind::Real(r) => (r.unit.unwrap_or(""), r.display_unit.unwrap_or("")),
            Kind::Enumeration(e) => (e.declared_type.name, ""),
            _ => ("", ""),
        };
        let _ = writeln!(
            w,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(v.name),
            table.value_reference(i),
            v.causality,
            v.variability,
            v.kind.type_name(),
            esc(unit),
            esc(display),
            esc(&start_text(v)),
            esc(&range_text(v)),
            esc(v.description.unwrap_or(""))
        );
    }
    w.push_str("</table>\n");
    if !table.enum_types().is_empty() {
        w.push_str("<h2>Enumerations</h2>\n");
        for t in table.enum_types() {
            let _ = writeln!(
                w,
                "<h3><code>{}</code></h3>\n<p>{}</p>\n<table>\n<tr><th>item</th><th>value</th><th>meaning</th></tr>",
                esc(t.name),
                esc(t.description.unwrap_or(""))
            );
            for it in t.items {
                let _ = writeln!(
                    w,
                    "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>",
                    esc(it.name),
                    it.value,
                    esc(it.description)
                );
            }
            w.push_str("</table>\n");
        }
    }
    if !info.units.is_empty() {
        w.push_str("<h2>Units</h2>\n<table>\n<tr><th>unit</th><th>display units (factor, offset)</th></tr>\n");
        for u in info.units {
            let d: Vec<String> = u
                .display_units
                .iter()
                .map(|(n, f, o)| format!("{} ({f}, {o})", esc(n)))
                .collect();
            let _ = writeln!(
                w,
                "<tr><td>{}</td><td>{}</td></tr>",
                esc(u.name),
                d.join(", ")
            );
        }
        w.push_str("</table>\n");
    }
    w.push_str("<h2>Log categories</h2>\n<p>Messages with status warning or worse are always passed to the logger; \
                the others only when logging is on and their category is enabled with <code>fmi2SetDebugLogging</code>.</p>\n<ul>\n");
    for c in table.log_categories() {
        let _ = writeln!(
            w,
            "<li><code>{}</code>: {}</li>",
            esc(c.name),
            esc(c.description)
        );
    }
    w.push_str("</ul>\n");
    let _ = writeln!(
        w,
        "<h2>Capabilities</h2>\n<ul>\n<li>variable communication step size</li>\n<li>input interpolation \
         (<code>fmi2SetRealInputDerivatives</code>, first order): {}</li>\n<li>get, set and serialize the FMU \
         state</li>\n<li>any number of instances per process, on any threads</li>\n<li>no output derivatives, no \
         directional derivatives, no asynchronous steps</li>\n</ul>",
        if table.can_interpolate_inputs() { "yes" } else { "no" }
    );
    let de = info.default_experiment;
    let outputs: Vec<String> = table
        .variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| format!("'{}'", v.name))
        .collect();
    let starts: Vec<String> = info
        .example_start_values
        .iter()
        .map(|(n, val)| format!("'{n}': {val}"))
        .collect();
    let _ = writeln!(
        w,
        "<h2>Using it from fmpy</h2>\n<pre><code>from fmpy import simulate_fmu\n\n\
         result = simulate_fmu(\n    '{id}.fmu',\n    stop_time={stop},\n    output_interval={step},\n    \
         start_values={{{starts}}},\n    output=[{outputs}],\n)\nprint(result[-1])</code></pre>\n</body>\n</html>",
        id = esc(info.model_identifier),
        stop = de.stop_time,
        step = de.step_size,
        starts = esc(&starts.join(", ")),
        outputs = esc(&outputs.join(", "))
    );
    Ok(h)
}

/// The body of a model's describe binary (the cdylib cannot be linked into a binary, so each
/// model compiles its table module into a small binary that prints what the table gives):
/// `xml` prints `modelDescription.xml` after validating it with the typed reader, `html`
/// the documentation page. `cargo xtask fmu` runs it and packages the output.
pub fn describe_main<M: FmuModel>(what: Option<&str>, program: &str) -> std::process::ExitCode {
    let result = match what {
        Some("xml") => model_description_xml::<M>()
            .map_err(|e| e.to_string())
            .and_then(|xml| {
                let md = FmiModelDescription::from_str(&xml).map_err(|e| e.to_string())?;
                md.validate().map_err(|errs| {
                    errs.iter()
                        .map(|e| e.to_string())
                        .collect::<Vec<_>>()
                        .join("\n")
                })?;
                Ok(xml)
            }),
        Some("html") => documentation_html::<M>().map_err(|e| e.to_string()),
        _ => Err(format!("usage: {program} xml|html")),
    };
    match result {
        Ok(text) => {
            print!("{text}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{program}: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
