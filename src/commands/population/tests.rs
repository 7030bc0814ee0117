//! `eigengyro population` end to end, in process (the command line parsed by the CLI's own
//! parser): determinism across thread counts and shards, the merge and its refusals, spec
//! errors, failed rows, sweeps.

use std::path::Path;

use clap::Parser as _;
use serde_json::Value;

use crate::{Cli, Command};

/// 24 devices of the issue's spread, with a motional resistance wide enough that some drawn
/// devices are invalid (R <= 0): failed rows.
const SPEC: &str = r#"devices = 24
seed = 11
[parameters]
split_ppm = { normal = [107.0, 40.0] }
misalignment_deg = { uniform = [0.0, 45.0] }
quality_factor = { lognormal = [6300.0, 0.05] }
motional_resistance = { normal = [1082.0, 600.0] }
alpha_resolution = 0.008
[criteria]
split_after_tuning_ppm = [0.0, 1.0]
quadrature_reduction_db = [30.0, 1e9]
"#;

fn population(args: &[&str]) -> Result<(), String> {
    let mut argv = vec!["eigengyro", "population"];
    argv.extend_from_slice(args);
    let cli = Cli::try_parse_from(argv).map_err(|e| e.to_string())?;
    let Command::Population(a) = cli.command else {
        unreachable!("parsed as population")
    };
    super::run(&a).map_err(|e| e.to_string())
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&read(&dir.join("summary.json"))).unwrap()
}

/// The summary without what describes how it was computed.
fn content(mut v: Value) -> Value {
    for k in ["devices_per_second", "threads", "wall_seconds", "shard"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn threads_and_shards_give_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let s = spec.to_str().unwrap();
    let out = |name: &str| dir.path().join(name);
    let o1 = out("one");
    population(&[s, "--out", o1.to_str().unwrap(), "--threads", "1"]).unwrap();
    let o2 = out("two");
    population(&[s, "--out", o2.to_str().unwrap(), "--threads", "2"]).unwrap();
    let table = read(&o1.join("devices.csv"));
    assert_eq!(table, read(&o2.join("devices.csv")));
    assert_eq!(table.lines().count(), 25);
    assert!(
        table.starts_with("index,param.quality_factor,param.split_ppm,"),
        "{table}"
    );
    let failed: Vec<&str> = table.lines().filter(|l| l.ends_with('"')).collect();
    assert!(!failed.is_empty(), "some devices fail");
    assert!(
        failed.iter().all(|l| l.contains("motional_resistance")),
        "{failed:?}"
    );
    let s1 = summary(&o1);
    assert_eq!(s1["devices"], 24);
    assert_eq!(s1["threads"], 1);
    assert_eq!(s1["failed"].as_u64(), Some(failed.len() as u64));
    assert_eq!(content(s1.clone()), content(summary(&o2)));
    for key in ["split_after_tuning_ppm", "quadrature_reduction_db"] {
        assert!(o1.join(format!("hist_{key}.png")).exists(), "{key}");
        assert!(s1["yield_by_criterion"][key].is_number(), "{key}");
    }
    assert_eq!(read(&o1.join("spec.toml")), SPEC);

    // Three shards (given out of order) merge into the one run's table.
    let shards: Vec<String> = (1..=3)
        .map(|k| {
            let o = out(&format!("shard{k}"));
            let shard = format!("{k}/3");
            population(&[
                s,
                "--out",
                o.to_str().unwrap(),
                "--shard",
                &shard,
                "--threads",
                "1",
            ])
            .unwrap();
            assert_eq!(summary(&o)["shard"]["index"], k);
            o.to_str().unwrap().to_owned()
        })
        .collect();
    let merged = out("merged");
    let m = merged.to_str().unwrap();
    population(&["merge", &shards[2], &shards[0], &shards[1], "--out", m]).unwrap();
    assert_eq!(read(&merged.join("devices.csv")), table);
    assert_eq!(content(summary(&merged)), content(s1));

    // A missing or repeated shard is refused.
    let e = population(&["merge", &shards[0], &shards[2], "--out", m]).unwrap_err();
    assert!(e.contains("in no shard"), "{e}");
    let e = population(&[
        "merge", &shards[0], &shards[0], &shards[1], &shards[2], "--out", m,
    ])
    .unwrap_err();
    assert!(e.contains("overlap"), "{e}");
}

#[test]
fn spec_errors_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("bad.toml");
    std::fs::write(&spec, "devices = 3\n[parameters]\nquality = 1\n").unwrap();
    let out = dir.path().join("out");
    let e = population(&[spec.to_str().unwrap(), "--out", out.to_str().unwrap()]).unwrap_err();
    assert!(
        e.contains("bad.toml: line 3: unknown parameter `quality`"),
        "{e}"
    );
    let e = population(&[spec.to_str().unwrap(), "--out", "x", "--shard", "4/3"]).unwrap_err();
    assert!(e.contains("K/M"), "{e}");
}

#[test]
fn sweeps_write_the_yield_for_both_operations() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(&spec, SPEC.replace("devices = 24", "devices = 6")).unwrap();
    let out = dir.path().join("sweep");
    population(&[
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--sweep",
        "alpha_resolution=0,0.05",
    ])
    .unwrap();
    let csv = read(&out.join("sweep.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "alpha_resolution,operation,devices,failed,yield,yield.split_after_tuning_ppm,yield.quadrature_reduction_db");
    assert_eq!(lines.len(), 5);
    assert!(lines[1].starts_with("0.0,eigenmode,6,"), "{}", lines[1]);
    assert!(lines[2].starts_with("0.0,conventional,6,"), "{}", lines[2]);
    // Without eigenmode operation there is no quadrature reduction to meet the 30 dB.
    assert!(lines[2].ends_with(",0.0"), "{}", lines[2]);
    assert!(out.join("yield_vs_alpha_resolution.png").exists());
    let e = population(&[
        spec.to_str().unwrap(),
        "--out",
        "x",
        "--sweep",
        "alpha_in=0,1",
    ])
    .unwrap_err();
    assert!(e.contains("alpha_in"), "{e}");
}
