//! `eigengyro population`: Monte-Carlo yield studies ([`gyro::population`]) on a pool
//! of worker threads, sharded runs and their merge, and sweeps of one parameter.
//!
//! - `population SPEC --out DIR [--devices N] [--threads T] [--shard K/M] [--json]` writes
//!   `DIR/devices.csv` (one row per device, in index order), `DIR/summary.json`,
//!   `DIR/spec.toml` (the spec as read) and `DIR/hist_<figure>.png` (each figure's
//!   histogram with its criterion marked). `--shard K/M` (1-based K) evaluates the K-th of M
//!   contiguous index ranges; its `summary.json` also holds a `shard` object
//!   (`index`, `count`, `first`, `end`, `devices_total`).
//! - `population merge DIR... --out DIR [--json]` checks that the shards share one spec and
//!   cover every index once, and writes what one unsharded run writes (`devices.csv`
//!   byte-identical; in `summary.json` `wall_seconds` is the shards' sum, `threads` their
//!   largest, `devices_per_second` the devices over the summed wall time).
//! - `population SPEC --out DIR --sweep NAME=V1,V2,...` runs the spec with `NAME` fixed at
//!   each value, with eigenmode and with conventional operation, and writes `DIR/sweep.csv`,
//!   `DIR/sweep.json` and `DIR/yield_vs_NAME.png`.
//!
//! The rows do not depend on `--threads` or on sharding: device `i` is a function of the
//! spec and `(seed, i)` alone, and the rows are collected in index order.

mod error;
mod evaluate;
mod histogram;
mod sweep;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use gyro::population::summary::{summarize, Timing};
use gyro::population::table::{self, Row};
use gyro::population::Spec;
use serde_json::Value;

use super::CmdResult;
use error::{io, read, write, PopulationError};
use evaluate::evaluate_range;

/// Arguments of `population`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Sub>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Merge the output directories of `--shard K/M` runs into what one run writes.
    Merge {
        /// The shards' output directories (any order).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// The population spec (TOML).
    #[arg(required = true)]
    spec: Option<PathBuf>,
    /// Output directory.
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Number of devices (overrides the spec's `devices`).
    #[arg(long)]
    devices: Option<u64>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluate only the K-th of M contiguous index ranges (1-based K), e.g. `2/4`.
    #[arg(long, value_name = "K/M", value_parser = parse_shard)]
    shard: Option<Shard>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Run the spec with parameter NAME fixed at each value, eigenmode and conventional,
    /// and write the yields (`sweep.csv`, `sweep.json`, `yield_vs_NAME.png`).
    #[arg(long, value_name = "NAME=V1,V2,...")]
    sweep: Option<String>,
}

/// The K-th (1-based) of M shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Its index range of a study of `n` devices.
    pub fn range(&self, n: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((u128::from(n) * u128::from(k)) / u128::from(self.count)) as u64;
        at(self.index - 1)..at(self.index)
    }
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    let bad = || format!("`{s}` is not K/M with 1 <= K <= M");
    let (k, m) = s.split_once('/').ok_or_else(bad)?;
    let (index, count) = (
        k.trim().parse::<u64>().map_err(|_| bad())?,
        m.trim().parse::<u64>().map_err(|_| bad())?,
    );
    if index == 0 || index > count {
        return Err(bad());
    }
    Ok(Shard { index, count })
}

/// Run `population`.
pub fn run(a: &Args) -> CmdResult {
    match &a.command {
        Some(Sub::Merge { dirs, out, json }) => Ok(merge(dirs, out, *json)?),
        None => Ok(study(&a.run)?),
    }
}

/// Parse the spec file, with `--devices` applied.
fn load(path: &Path, devices: Option<u64>) -> Result<(Spec, String), PopulationError> {
    let text = read(path)?;
    let mut spec = Spec::parse(&text).map_err(|source| PopulationError::Spec {
        path: path.to_path_buf(),
        source,
    })?;
    if let Some(n) = devices {
        if n == 0 {
            return Err(PopulationError::NoDevices);
        }
        spec.devices = n;
    }
    Ok((spec, text))
}

/// A pool of `threads` workers (default: the machine's cores).
fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, PopulationError> {
    let n = match threads {
        Some(0) => return Err(PopulationError::NoThreads),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    Ok(rayon::ThreadPoolBuilder::new().num_threads(n).build()?)
}

fn study(a: &RunArgs) -> Result<(), PopulationError> {
    let (Some(spec_path), Some(out)) = (&a.spec, &a.out) else {
        unreachable!("clap requires SPEC and --out without a subcommand")
    };
    let (spec, text) = load(spec_path, a.devices)?;
    let pool = pool(a.threads)?;
    if let Some(s) = &a.sweep {
        return sweep::run(&spec, s, out, &pool, a.json);
    }
    let shard = a.shard.unwrap_or(Shard { index: 1, count: 1 });
    let range = shard.range(spec.devices);
    let (first, end) = (range.start, range.end);
    let (rows, timing) = evaluate_range(&spec, range, &pool, "population");
    let shard_json = a.shard.map(|s| {
        serde_json::json!({
            "index": s.index,
            "count": s.count,
            "first": first,
            "end": end,
            "devices_total": spec.devices,
        })
    });
    write_outputs(out, &spec, &text, &rows, timing, shard_json, a.json)
}

/// Write `devices.csv`, `spec.toml`, `summary.json` (with `shard` when given) and the
/// histograms to `dir`; print the summary as JSON with `json`, else one line.
fn write_outputs(
    dir: &Path,
    spec: &Spec,
    spec_text: &str,
    rows: &[Row],
    timing: Timing,
    shard: Option<Value>,
    json: bool,
) -> Result<(), PopulationError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    write(&dir.join("devices.csv"), &table::format_table(spec, rows))?;
    write(&dir.join("spec.toml"), spec_text)?;
    let summary = summarize(spec, rows, timing);
    let mut j = summary.to_json();
    if let (Some(s), Some(obj)) = (shard, j.as_object_mut()) {
        obj.insert("shard".into(), s);
    }
    let pretty = serde_json::to_string_pretty(&j)?;
    write(&dir.join("summary.json"), &format!("{pretty}\n"))?;
    histogram::draw_all(dir, spec, rows)?;
    if json {
        println!("{pretty}");
    } else {
        eprintln!(
            "population: {} devices ({} failed), yield {:.2} %, {:.0} devices/s on {} threads; wrote {}",
            summary.devices,
            summary.failed,
            100.0 * summary.yield_fraction,
            summary.devices_per_second,
            timing.threads,
            dir.display()
        );
    }
    Ok(())
}

/// One shard's directory, read back.
struct ShardDir {
    dir: PathBuf,
    spec_text: String,
    first: u64,
    end: u64,
    total: u64,
    wall_seconds: f64,
    threads: usize,
}

fn read_shard(dir: &Path) -> Result<ShardDir, PopulationError> {
    let path = dir.join("summary.json");
    let text = read(&path)?;
    let bad = |what| PopulationError::Summary {
        path: path.clone(),
        what,
    };
    let j: Value = serde_json::from_str(&text).map_err(|_| bad("not JSON"))?;
    let u = |v: &Value, what| v.as_u64().ok_or_else(|| bad(what));
    let devices = u(&j["devices"], "no `devices`")?;
    let (first, end, total) = match j.get("shard") {
        Some(s) => (
            u(&s["first"], "no `shard.first`")?,
            u(&s["end"], "no `shard.end`")?,
            u(&s["devices_total"], "no `shard.devices_total`")?,
        ),
        None => (0, devices, devices),
    };
    if end < first || end - first != devices {
        return Err(bad("`shard` range and `devices` disagree"));
    }
    Ok(ShardDir {
        dir: dir.to_path_buf(),
        spec_text: read(&dir.join("spec.toml"))?,
        first,
        end,
        total,
        wall_seconds: j["wall_seconds"]
            .as_f64()
            .ok_or_else(|| bad("no `wall_seconds`"))?,
        threads: u(&j["threads"], "no `threads`")? as usize,
    })
}

fn merge(dirs: &[PathBuf], out: &Path, json: bool) -> Result<(), PopulationError> {
    let mut shards = dirs
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>, _>>()?;
    shards.sort_by_key(|s| s.first);
    let head = &shards[0];
    let fail = |s: &ShardDir, what| PopulationError::Merge {
        path: s.dir.clone(),
        what,
    };
    let mut next = 0;
    for s in &shards {
        if s.spec_text != head.spec_text {
            return Err(fail(s, "its spec.toml differs from the others'"));
        }
        if s.total != head.total {
            return Err(fail(s, "it belongs to a study of another size"));
        }
        if s.first != next {
            return Err(fail(
                s,
                if s.first < next {
                    "its devices overlap another shard's"
                } else {
                    "the devices before its first one are in no shard"
                },
            ));
        }
        next = s.end;
    }
    if next != head.total {
        let last = &shards[shards.len() - 1];
        return Err(fail(last, "the devices after its last one are in no shard"));
    }
    let spec_path = head.dir.join("spec.toml");
    let mut spec = Spec::parse(&head.spec_text).map_err(|source| PopulationError::Spec {
        path: spec_path,
        source,
    })?;
    spec.devices = head.total;
    let mut rows = Vec::with_capacity(head.total as usize);
    for s in &shards {
        let path = s.dir.join("devices.csv");
        let part = table::parse(&spec, &read(&path)?).map_err(|source| PopulationError::Table {
            path: path.clone(),
            source,
        })?;
        if !part.iter().map(|r| r.index).eq(s.first..s.end) {
            return Err(fail(
                s,
                "its devices.csv does not hold its index range in order",
            ));
        }
        rows.extend(part);
    }
    let timing = Timing {
        wall_seconds: shards.iter().map(|s| s.wall_seconds).sum(),
        threads: shards.iter().map(|s| s.threads).max().unwrap_or(1),
    };
    write_outputs(out, &spec, &head.spec_text, &rows, timing, None, json)
}

#[cfg(test)]
mod shard_tests {
    use super::*;

    #[test]
    fn shards_split_the_indices_contiguously() {
        let s = |k, m| Shard { index: k, count: m };
        assert_eq!(s(1, 1).range(10), 0..10);
        let parts: Vec<_> = (1..=3).map(|k| s(k, 3).range(10)).collect();
        assert_eq!(parts, [0..3, 3..6, 6..10]);
        assert_eq!(s(2, 4).range(1), 0..0);
        assert_eq!(parse_shard("2/4"), Ok(s(2, 4)));
        assert!(parse_shard("0/4").is_err());
        assert!(parse_shard("5/4").is_err());
        assert!(parse_shard("x").is_err());
    }
}
