//! The short run of the fuzz test (issue 16): 20,000 seeded random calls through the C
//! API of both packaged FMUs (`fmu-fuzz`, one child process per 20,000 calls), with no
//! crash, no status the standard rules out, no non-finite value with a success, no
//! failure without a message and no call of a second or more of processor time (nor ten
//! of wall time). The long run is
//! `cargo xtask fuzz --calls N --seed S`.
//!
//! Needs `cargo xtask fmu` first (`cargo xtask test` runs it).

use std::process::Command;

#[test]
fn twenty_thousand_random_calls_find_nothing() {
    let out = Command::new(env!("CARGO_BIN_EXE_fmu-fuzz"))
        .args(["--calls", "20000", "--seed", "16", "--jobs", "1"])
        .output()
        .expect("run fmu-fuzz");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("fuzz: "))
        .expect("a summary line");
    for field in [
        "crashes=0",
        "wrong_status=0",
        "non_finite_ok=0",
        "unlogged=0",
    ] {
        assert!(line.contains(field), "{field}: {line}");
    }
    let calls: u64 = line
        .split_whitespace()
        .find_map(|f| f.strip_prefix("calls="))
        .and_then(|n| n.parse().ok())
        .expect("calls=");
    assert!(calls >= 20_000, "{line}");
    assert!(out.status.success(), "{line}");
}
