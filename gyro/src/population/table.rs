//! `devices.csv`: one row per device, written with round-trip number formatting and read
//! back to the same values bit for bit (so shards merge into exactly one run's table).
//!
//! Columns: `index`, `param.<name>` for each spec'd parameter, one per figure of
//! [`Spec::figures`], `pass.<figure>` per criterion, `pass`, `failure`. Numbers are Rust's
//! shortest round-trip form (`{:?}`: `1.0`, `1e-7`, `NaN`, `inf`); flags `true`/`false`; a
//! failed device has empty figure cells and its reason, double-quoted (RFC 4180, line breaks
//! folded to spaces so that every row is one line).

use super::pipeline::Device;
use super::spec::Spec;

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Device index.
    pub index: u64,
    /// Drawn values, in the spec's parameter order.
    pub parameters: Vec<f64>,
    /// Figures in the order of [`Spec::figures`]; `None` for a failed device.
    pub figures: Option<Vec<f64>>,
    /// Each criterion's verdict.
    pub passed: Vec<bool>,
    /// Why the device failed.
    pub failure: Option<String>,
}

impl Row {
    /// The row of an evaluated device.
    pub fn from_device(spec: &Spec, d: &Device) -> Row {
        Row {
            index: d.index,
            parameters: d.parameters.clone(),
            passed: d.passed(spec),
            figures: d.outcome.as_ref().ok().cloned(),
            failure: d
                .outcome
                .as_ref()
                .err()
                .map(|e| e.to_string().replace(['\n', '\r'], " ")),
        }
    }

    /// The device did not fail and meets every criterion.
    pub fn pass(&self) -> bool {
        self.figures.is_some() && self.passed.iter().all(|&p| p)
    }
}

/// A table that does not belong to the spec or is damaged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The header is not the spec's.
    #[error("the header does not match the spec: expected `{expected}`, found `{found}`")]
    Header {
        /// The spec's header.
        expected: String,
        /// The file's.
        found: String,
    },
    /// A row with the wrong number of cells.
    #[error("line {line}: {found} cells, the header has {expected}")]
    Cells {
        /// 1-based line.
        line: usize,
        /// Cells in the header.
        expected: usize,
        /// Cells in the row.
        found: usize,
    },
    /// A cell that does not parse.
    #[error("line {line}, column `{column}`: `{text}` is not {what}")]
    Cell {
        /// 1-based line.
        line: usize,
        /// The column.
        column: String,
        /// The cell.
        text: String,
        /// What it must be.
        what: &'static str,
    },
    /// An unterminated quoted cell.
    #[error("line {line}: unterminated quoted cell")]
    Quote {
        /// 1-based line.
        line: usize,
    },
}

/// The header line (without its line break).
pub fn header(spec: &Spec) -> String {
    let mut cols = vec!["index".to_owned()];
    cols.extend(
        spec.parameters
            .iter()
            .map(|p| format!("param.{}", p.parameter.name)),
    );
    cols.extend(spec.figures().iter().map(|f| f.key.to_owned()));
    cols.extend(
        spec.criteria
            .iter()
            .map(|c| format!("pass.{}", c.figure.key)),
    );
    cols.extend(["pass".to_owned(), "failure".to_owned()]);
    cols.join(",")
}

/// One row as a line, with its line break.
pub fn format_row(spec: &Spec, row: &Row) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = write!(s, "{}", row.index);
    for v in &row.parameters {
        let _ = write!(s, ",{v:?}");
    }
    match &row.figures {
        Some(f) => f.iter().for_each(|v| {
            let _ = write!(s, ",{v:?}");
        }),
        None => spec.figures().iter().for_each(|_| s.push(',')),
    }
    for p in &row.passed {
        let _ = write!(s, ",{p}");
    }
    let _ = write!(s, ",{}", row.pass());
    s.push(',');
    if let Some(f) = &row.failure {
        s.push('"');
        s.push_str(&f.replace('"', "\"\""));
        s.push('"');
    }
    s.push('\n');
    s
}

/// The whole table: header and rows in the order given.
pub fn format_table(spec: &Spec, rows: &[Row]) -> String {
    let mut s = header(spec);
    s.push('\n');
    for r in rows {
        s.push_str(&format_row(spec, r));
    }
    s
}

/// Split one line into cells (RFC 4180 quoting, no line breaks inside cells).
fn cells(line: &str, number: usize) -> Result<Vec<String>, TableError> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, ',') => {
                out.push(std::mem::take(&mut cur));
                at_start = true;
                continue;
            }
            (false, '"') if at_start => quoted = true,
            (true, '"') => {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    cur.push('"');
                } else {
                    quoted = false;
                }
            }
            (_, c) => cur.push(c),
        }
        at_start = false;
    }
    if quoted {
        return Err(TableError::Quote { line: number });
    }
    out.push(cur);
    Ok(out)
}

/// Read a table written for `spec` back into rows.
pub fn parse(spec: &Spec, text: &str) -> Result<Vec<Row>, TableError> {
    let mut lines = text.lines();
    let expected = header(spec);
    let found = lines.next().unwrap_or("");
    if found != expected {
        return Err(TableError::Header {
            expected,
            found: found.to_owned(),
        });
    }
    let names: Vec<&str> = expected.split(',').collect();
    let (np, nf, nc) = (
        spec.parameters.len(),
        spec.figures().len(),
        spec.criteria.len(),
    );
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let number = k + 2;
        let c = cells(line, number)?;
        if c.len() != names.len() {
            return Err(TableError::Cells {
                line: number,
                expected: names.len(),
                found: c.len(),
            });
        }
        let bad = |j: usize, what| TableError::Cell {
            line: number,
            column: names[j].to_owned(),
            text: c[j].clone(),
            what,
        };
        let num = |j: usize| c[j].parse::<f64>().map_err(|_| bad(j, "a number"));
        let flag = |j: usize| match c[j].as_str() {
            "true" => Ok(true),
            "false" => Ok(false),
            _ => Err(bad(j, "true or false")),
        };
        let index = c[0].parse::<u64>().map_err(|_| bad(0, "an index"))?;
        let parameters = (1..=np).map(num).collect::<Result<Vec<_>, _>>()?;
        let failure = Some(c[names.len() - 1].clone()).filter(|f| !f.is_empty());
        let figures = if failure.is_some() {
            None
        } else {
            Some(
                (1 + np..1 + np + nf)
                    .map(num)
                    .collect::<Result<Vec<_>, _>>()?,
            )
        };
        let passed = (1 + np + nf..1 + np + nf + nc)
            .map(flag)
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(Row {
            index,
            parameters,
            figures,
            passed,
            failure,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::population::pipeline::evaluate;

    #[test]
    fn tables_round_trip_bit_for_bit() {
        let spec = Spec::parse(
            "devices = 12\nseed = 5\n[parameters]\nquality_factor = { normal = [300.0, 400.0] }\nsplit_ppm = { uniform = [0, 300] }\n[criteria]\nsplit_after_tuning_ppm = [0, 1]\n",
        )
        .unwrap();
        let rows: Vec<Row> = (0..12)
            .map(|i| Row::from_device(&spec, &evaluate(&spec, i)))
            .collect();
        assert!(rows.iter().any(|r| r.failure.is_some()));
        assert!(rows.iter().any(|r| r.failure.is_none()));
        let text = format_table(&spec, &rows);
        let back = parse(&spec, &text).unwrap();
        assert_eq!(back, rows);
        assert_eq!(format_table(&spec, &back), text);
    }

    #[test]
    fn quoted_cells_and_damage() {
        assert_eq!(
            cells(r#"1,"a, ""b""",c"#, 2).unwrap(),
            ["1", r#"a, "b""#, "c"]
        );
        assert_eq!(cells("1,\"open", 7), Err(TableError::Quote { line: 7 }));
        let spec = Spec::parse("devices = 1\n").unwrap();
        let text = format_table(&spec, &[]);
        assert!(matches!(
            parse(&spec, &format!("{text}1,2\n")),
            Err(TableError::Cells { line: 2, .. })
        ));
        assert!(matches!(
            parse(&spec, "index,x\n"),
            Err(TableError::Header { .. })
        ));
    }
}
