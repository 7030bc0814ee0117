//! The HTML documentation page of a checked variable table (`documentation/index.html`
//! of the FMU archive).

use model_description::types::Causality;

use crate::model::FmuModel;
use crate::table::VariableTable;
use crate::variable::{Kind, Variable};

/// `documentation/index.html` of `table`'s model: the model's own text, the variable
/// table (value reference, causality, variability, type, unit, display unit, start,
/// range, description), the enumeration types, the log categories, the capabilities and
/// an fmpy example.
pub fn documentation_page<M: FmuModel>(table: &VariableTable<M>) -> String {
    use std::fmt::Write as _;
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
    w.push_str(
        "<h2>Refused values and errors</h2>\n<ul>\n<li>A value that <code>fmi2SetReal</code>, \
         <code>fmi2SetInteger</code>, <code>fmi2SetBoolean</code> or <code>fmi2SetString</code> refuses \
         (not finite, outside the variable's range, not an item of its enumeration, rejected by the model) \
         returns <code>fmi2Discard</code> with a message naming the variable, the value and the rule. \
         Nothing of that call is applied (the old values stay) and the instance stays in its state: every \
         call allowed before it is still allowed (other values, the getters, <code>fmi2DoStep</code>, the \
         FMU-state functions, <code>fmi2Terminate</code>, <code>fmi2Reset</code>).</li>\n<li>A tolerance \
         of <code>fmi2SetupExperiment</code> outside the supported range is clamped into it, and a NaN \
         tolerance ignored, with <code>fmi2Warning</code>.</li>\n<li>A step the model cannot finish within \
         its work budget (see the parameters) returns <code>fmi2Discard</code>; \
         <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> gives the time reached.</li>\n<li>A call \
         in a state that does not allow it, an unknown value reference or a bad argument returns \
         <code>fmi2Error</code>; then only the getters, the FMU-state functions (to roll back), \
         <code>fmi2Reset</code> and <code>fmi2FreeInstance</code> are allowed.</li>\n</ul>\n",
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
    h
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
