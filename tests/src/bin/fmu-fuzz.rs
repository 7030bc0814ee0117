//! `fmu-fuzz --calls N --seed S [--jobs J] [--max-call-ms M]`: the fuzz test of the
//! packaged FMUs (see `eigengyro_tests::fuzz`), printing the one-line summary and
//! failing if it found a crash, a wrong status, a non-finite value with a success, a
//! failure without a message, or a call of `M` ms or more of processor time (default
//! 1000: the bound the default work budget gives; processor time, because on a loaded
//! machine the wall time of a call also counts the time given to other processes) or of
//! `--max-wall-ms W` wall time (default 10000, for a call that waits without working).
//! `--child --seed S --calls N` is one child process (what a crash report says to replay;
//! `--stats` adds the statuses each function returned; `FMU_FUZZ_TRACE=<instance name>`,
//! e.g. `EigenGyro-240`, writes every call on that instance to standard error).
//! The packages come from `cargo xtask fmu` (`$EIGENGYRO_FMU_DIR` overrides where).

use std::process::ExitCode;
use std::time::Duration;

use eigengyro_tests::fuzz;

fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> Result<T, String> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{name} needs a number")),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("fmu-fuzz: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<ExitCode, String> {
    let calls: u64 = arg(args, "--calls", 100_000)?;
    let seed: u64 = arg(args, "--seed", 1)?;
    if args.iter().any(|a| a == "--child") {
        let tally = fuzz::Session::new(seed)?.run(calls);
        if args.iter().any(|a| a == "--stats") {
            eprint!("{}", tally.status_table());
            eprintln!(
                "slowest: {} {:?} ({})",
                tally.slowest_call, tally.slowest, tally.slowest_args
            );
        }
        println!("{}", fuzz::result_line(&tally));
        return Ok(ExitCode::SUCCESS);
    }
    let jobs: usize = arg(args, "--jobs", 2)?;
    let max_cpu = Duration::from_millis(arg(args, "--max-call-ms", 1000)?);
    let max_wall = Duration::from_millis(arg(args, "--max-wall-ms", 10_000)?);
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this binary: {e}"))?;
    let summary = fuzz::run(&exe, calls, seed, jobs);
    println!("{} seed={seed}", summary.line());
    println!("slowest call: {}", summary.slowest_call);
    Ok(if summary.failed(max_cpu, max_wall) {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}
