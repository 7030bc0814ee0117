//! The fuzz test of issue 16: seeded random call sequences through the real C ABI of
//! both packaged FMUs (`EigenGyro.fmu`, `VehicleYaw.fmu`, loaded by `fmi-host`), every
//! function with valid and invalid arguments and value references, NaN, infinite and
//! extreme values, FMU states got, set, freed, serialized and deserialized from good,
//! truncated, bit-flipped and crafted buffers, freed and forged instances, calls out of
//! order; each status judged by an FMI 2.0 state table of the fuzzer's own
//! ([`standard`]), Reals checked finite whenever a call succeeds, each call timed.
//!
//! [`run`] splits the calls over child processes (one seed each, derived from the run's
//! seed), so that a crash or a hang is caught and counted instead of ending the run;
//! a child is the same binary with `--child` and runs [`Session`]. The binary is
//! `fmu-fuzz` (`cargo xtask fuzz --calls N --seed S`; a short run is a test).

mod iface;
mod rng;
mod session;
mod standard;

use std::io::Read as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub use session::{Session, Tally};

/// Calls per child process.
pub const CALLS_PER_CHILD: u64 = 20_000;

/// A child that runs longer than this is killed and counted as a crash (a hang).
pub const CHILD_TIMEOUT: Duration = Duration::from_secs(600);

/// The seed of child `i` of a run with seed `seed` (SplitMix64 of both).
pub fn child_seed(seed: u64, i: u64) -> u64 {
    rng::Rng::new(seed ^ i.wrapping_mul(0xD6E8_FEB8_6659_FD93)).next_u64()
}

/// The line a child prints last: its tally.
pub fn result_line(t: &Tally) -> String {
    format!(
        "RESULT calls={} wrong_status={} non_finite_ok={} unlogged={} slowest_ns={} slowest={} slowest_cpu_ns={} slowest_args={}",
        t.calls,
        t.wrong_status,
        t.non_finite_ok,
        t.unlogged,
        t.slowest.as_nanos(),
        t.slowest_call,
        t.slowest_cpu.as_nanos(),
        t.slowest_args
    )
}

/// A run's totals.
#[derive(Debug, Default, Clone)]
pub struct Summary {
    /// FMI calls made (by the children that finished).
    pub calls: u64,
    /// Children that crashed, hung or did not report.
    pub crashes: u64,
    /// See [`Tally::wrong_status`].
    pub wrong_status: u64,
    /// See [`Tally::non_finite_ok`].
    pub non_finite_ok: u64,
    /// See [`Tally::unlogged`].
    pub unlogged: u64,
    /// The slowest call (wall time).
    pub slowest: Duration,
    /// Which function that was, on what.
    pub slowest_call: String,
    /// The most processor time of one call.
    pub slowest_cpu: Duration,
    /// Child processes run.
    pub processes: u64,
}

impl Summary {
    /// The one-line summary.
    pub fn line(&self) -> String {
        format!(
            "fuzz: calls={} crashes={} wrong_status={} non_finite_ok={} unlogged={} slowest_call_ms={:.1} slowest_call_cpu_ms={:.1} processes={}",
            self.calls,
            self.crashes,
            self.wrong_status,
            self.non_finite_ok,
            self.unlogged,
            self.slowest.as_secs_f64() * 1e3,
            self.slowest_cpu.as_secs_f64() * 1e3,
            self.processes
        )
    }

    /// Whether anything was found, or a call took `max_cpu` of processor time or
    /// `max_wall` of wall time (or more).
    pub fn failed(&self, max_cpu: Duration, max_wall: Duration) -> bool {
        self.crashes + self.wrong_status + self.non_finite_ok + self.unlogged > 0
            || self.slowest_cpu >= max_cpu
            || self.slowest >= max_wall
    }

    /// Add a child's `RESULT` line; `false` if it is not one.
    fn add(&mut self, line: &str) -> bool {
        let (fields, args) = line.split_once(" slowest_args=").unwrap_or((line, ""));
        let mut calls = None;
        let (mut wall, mut name) = (Duration::ZERO, "");
        for field in fields.split_whitespace().skip(1) {
            let Some((k, v)) = field.split_once('=') else {
                continue;
            };
            let n = v.parse::<u64>().unwrap_or(0);
            match k {
                "calls" => calls = v.parse::<u64>().ok(),
                "wrong_status" => self.wrong_status += n,
                "non_finite_ok" => self.non_finite_ok += n,
                "unlogged" => self.unlogged += n,
                "slowest_ns" => wall = Duration::from_nanos(n),
                "slowest" => name = v,
                "slowest_cpu_ns" => {
                    self.slowest_cpu = self.slowest_cpu.max(Duration::from_nanos(n))
                }
                _ => {}
            }
        }
        if wall > self.slowest {
            self.slowest = wall;
            self.slowest_call = format!("{name} {args}");
        }
        self.calls += calls.unwrap_or(0);
        calls.is_some()
    }

    /// Add another summary's findings.
    fn merge(&mut self, other: Summary) {
        self.calls += other.calls;
        self.crashes += other.crashes;
        self.wrong_status += other.wrong_status;
        self.non_finite_ok += other.non_finite_ok;
        self.unlogged += other.unlogged;
        self.processes += other.processes;
        self.slowest_cpu = self.slowest_cpu.max(other.slowest_cpu);
        if other.slowest > self.slowest {
            self.slowest = other.slowest;
            self.slowest_call = other.slowest_call;
        }
    }
}

/// One child: `exe --child --seed s --calls n`, its tally line parsed; `false` if it
/// crashed, hung or reported nothing.
fn run_child(exe: &Path, seed: u64, calls: u64, into: &mut Summary) -> bool {
    let child = Command::new(exe)
        .args([
            "--child",
            "--seed",
            &seed.to_string(),
            "--calls",
            &calls.to_string(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn();
    let Ok(mut child) = child else {
        eprintln!("fuzz: cannot start {}", exe.display());
        return false;
    };
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) if start.elapsed() > CHILD_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                eprintln!("fuzz: seed {seed} hung (killed after {CHILD_TIMEOUT:?})");
                break None;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(_) => break None,
        }
    };
    let mut out = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = o.read_to_string(&mut out);
    }
    let reported = out
        .lines()
        .rev()
        .find(|l| l.starts_with("RESULT "))
        .is_some_and(|l| into.add(l));
    match status {
        Some(s) if s.success() && reported => true,
        Some(s) => {
            eprintln!(
                "fuzz: seed {seed} crashed ({s}); replay: {} --child --seed {seed} --calls {calls}",
                exe.display()
            );
            false
        }
        None => false,
    }
}

/// `calls` calls from `seed` in children of `exe` (this binary), `jobs` at a time.
pub fn run(exe: &Path, calls: u64, seed: u64, jobs: usize) -> Summary {
    let n = calls.div_ceil(CALLS_PER_CHILD).max(1);
    let next = std::sync::atomic::AtomicU64::new(0);
    let total = std::sync::Mutex::new(Summary::default());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let c = CALLS_PER_CHILD.min(calls - i * CALLS_PER_CHILD.min(calls));
                let mut part = Summary {
                    processes: 1,
                    ..Summary::default()
                };
                if !run_child(exe, child_seed(seed, i), c.max(1), &mut part) {
                    part.crashes = 1;
                }
                total.lock().unwrap_or_else(|e| e.into_inner()).merge(part);
            });
        }
    });
    total.into_inner().unwrap_or_else(|e| e.into_inner())
}
