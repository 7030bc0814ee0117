//! Project tasks, run as `cargo xtask <task>` (the alias lives in `.cargo/config.toml`).
//!
//! - `demo`: the README's first command — one release build of the FMU crates and the CLI
//!   (so the crates they share are compiled once), the packages as for `fmu`, then the
//!   built `target/release/eigengyro demo` (the lane change VehicleYaw → EigenGyro through
//!   the `fmi-host` master), writing `target/demo/lane_change.csv` and `lane_change.png`
//!   and printing the summary. Arguments after `demo` go to `eigengyro demo` (e.g.
//!   `--set EigenGyro.split_ppm=50`).
//! - `test`: the README's test command — `cargo fmt --check`, the import-circle check
//!   (`imports`), `cargo clippy` with warnings as errors, then the FMU packages (`fmu`),
//!   then every test of the default workspace members (the integration tests load the
//!   packaged FMUs), then the Python tests: fmpy on the packaged FMUs (`tests/python`)
//!   and the `eigengyro` wheel, built by maturin in release into the venv
//!   (`python/tests`, against the CLI).
//! - `imports [DIR]`: no module of a workspace crate imports from a module that imports
//!   it back ([`imports`]); every crate `cargo metadata` lists for the workspace at `DIR`
//!   (default: this one), failing with each circle and where its edges are written.
//! - `fmu`: build the FMU crates (release) and write `target/fmu/<Id>.fmu` for each
//!   entry of [`FMUS`]: `modelDescription.xml` and `documentation/index.html` printed by
//!   the model's describe binary from its variable table, and the shared library as
//!   `binaries/linux64/<Id>.so`; then `target/fmu/LaneChange.ssp`, an SSP 1.0 archive
//!   connecting `VehicleYaw.yaw_rate` to `EigenGyro.rate` ([`ssp`]).
//! - `fuzz --calls N --seed S [--jobs J]`: the packages as for `fmu`, then the fuzz test
//!   of issue 16 (`fmu-fuzz` of the tests crate): N seeded random calls through the C API
//!   of both FMUs in child processes, printing the one-line summary (`calls`, `crashes`,
//!   `wrong_status`, `non_finite_ok`, `unlogged`, `slowest_call_ms` (wall time),
//!   `slowest_call_cpu_ms`); fails on any finding or a call of a second or more of
//!   processor time. `cargo xtask test` runs 20,000 calls as a test.
//! - `report`: the release build of the CLI, then `target/release/eigengyro report --out
//!   target/report` (the paper-reproduction report: `index.html`, its PNG figures,
//!   `figures.json`); `--quick` and `--seed N` are passed through.

mod imports;
mod ssp;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("fmu") => fmu(),
        Some("demo") => demo(&args[1..]),
        Some("report") => report(&args[1..]),
        Some("fuzz") => fuzz(&args[1..]),
        Some("imports") => match args.get(1) {
            Some(dir) => imports::check(Path::new(dir)),
            None => imports::check(&workspace_root()),
        },
        Some("-h") | Some("--help") | None => {
            print_help();
            Ok(())
        }
        Some(other) => Err(format!("unknown task `{other}`; run `cargo xtask --help`")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("xtask: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn print_help() {
    println!(
        "usage: cargo xtask <task>\n\n\
         tasks:\n  \
         demo    package the FMUs, run the lane change through our master (release) and\n          \
                 write target/demo/lane_change.{{csv,png}}; later arguments go to\n          \
                 `eigengyro demo` (see `cargo run -- demo --help`)\n  \
         test    fmt check, import circles, clippy (warnings are errors), package the FMUs,\n          \
                 all Rust tests, then the Python tests (a venv under target/venv from PyPI:\n          \
                 fmpy, and the eigengyro wheel built by maturin)\n  \
         fmu     build and package the FMUs and LaneChange.ssp into target/fmu/\n  \
         fuzz    package the FMUs, then `--calls N --seed S` random calls through their C API\n          \
                 (child processes; one summary line, failing on any finding)\n  \
         imports fail on import circles between the modules of any workspace crate\n          \
                 (use trees, crate::/super::/self:: paths; test modules left out);\n          \
                 `imports DIR` checks the workspace at DIR\n  \
         report  the paper-reproduction report (release): target/report/index.html with\n          \
                 PNG figures and figures.json; `--quick` for short runs, `--seed N`"
    );
}

/// Run `cargo <args>` in the workspace root, failing with the command line on a non-zero exit.
fn cargo(args: &[&str]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    run(Command::new(cargo).args(args).current_dir(workspace_root()))
}

fn workspace_root() -> std::path::PathBuf {
    let manifest = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or(manifest)
}

/// `cargo xtask fuzz`: the packages, then `fmu-fuzz` with the given arguments.
fn fuzz(args: &[String]) -> Result<(), String> {
    fmu()?;
    let mut run = vec![
        "run",
        "--quiet",
        "-p",
        "eigengyro-tests",
        "--bin",
        "fmu-fuzz",
        "--",
    ];
    run.extend(args.iter().map(String::as_str));
    cargo(&run)
}

fn test() -> Result<(), String> {
    cargo(&["fmt", "--all", "--check"])?;
    imports::check(&workspace_root())?;
    // The default members and the fixture crate (not a default member: it is test data).
    let members = ["--workspace", "--exclude", "solver-bench"];
    let mut clippy = vec!["clippy", "--all-targets"];
    clippy.extend(members);
    clippy.extend(["--", "-D", "warnings"]);
    cargo(&clippy)?;
    fmu()?;
    let mut test = vec!["test"];
    test.extend(members);
    cargo(&test)?;
    python_tests()?;
    Ok(())
}

/// The Python packages the fmpy and wheel tests need, pinned.
const PYTHON_REQUIREMENTS: &[&str] = &[
    "fmpy==0.3.32",
    "pytest==9.0.2",
    "numpy==2.4.6",
    "maturin==1.16.0",
    "dask[distributed]==2026.11.0",
];

/// Run `tests/python` with pytest in a virtual environment under `target/venv`, created and
/// filled from PyPI on first use (reused while its requirements stamp matches).
fn python_tests() -> Result<(), String> {
    let venv = target_dir().join("venv");
    let python = venv.join("bin").join("python");
    let stamp = venv.join("eigengyro-requirements.txt");
    let wanted = PYTHON_REQUIREMENTS.join("\n");
    let fresh = std::fs::read_to_string(&stamp).is_ok_and(|s| s == wanted) && python.exists();
    if !fresh {
        let sys_python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_owned());
        run(Command::new(&sys_python)
            .args(["-m", "venv", "--clear"])
            .arg(&venv))?;
        run(pip_install(&python).args(PYTHON_REQUIREMENTS))?;
        std::fs::write(&stamp, &wanted)
            .map_err(|e| format!("cannot write {}: {e}", stamp.display()))?;
    }
    python_wheel(&python)?;
    let tests = workspace_root().join("tests").join("python");
    run(Command::new(&python)
        .args(["-m", "pytest", "-q"])
        .arg(&tests)
        .arg(workspace_root().join("python").join("tests"))
        .env(
            "EIGENGYRO_BIN",
            target_dir().join("debug").join("eigengyro"),
        )
        .env(
            "EIGENGYRO_FMU",
            target_dir().join("fmu").join("EigenGyro.fmu"),
        )
        .env("EIGENGYRO_SSP", target_dir().join("fmu").join(SSP_NAME)))
}

/// `python -m pip install --quiet --disable-pip-version-check`, to be given what to install.
fn pip_install(python: &Path) -> Command {
    let mut cmd = Command::new(python);
    cmd.args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
    ]);
    cmd
}

/// Build the `eigengyro` wheel (python/) with maturin in release into `target/wheels` and
/// install it into the venv of `python`. The extension is built in the workspace's target
/// directory with the release profile, so the library's units are the ones the FMU build
/// just compiled (only pyo3 and the extension crate itself are new).
fn python_wheel(python: &Path) -> Result<(), String> {
    let wheels = target_dir().join("wheels");
    if wheels.exists() {
        std::fs::remove_dir_all(&wheels)
            .map_err(|e| format!("cannot clear {}: {e}", wheels.display()))?;
    }
    let started = std::time::Instant::now();
    run(Command::new(python)
        .args([
            "-m",
            "maturin",
            "build",
            "--release",
            "--quiet",
            "--manifest-path",
        ])
        .arg(workspace_root().join("python").join("Cargo.toml"))
        .arg("--out")
        .arg(&wheels)
        .arg("--interpreter")
        .arg(python))?;
    let wheel = std::fs::read_dir(&wheels)
        .map_err(|e| format!("cannot read {}: {e}", wheels.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .ok_or_else(|| format!("maturin wrote no wheel into {}", wheels.display()))?;
    run(pip_install(python)
        .args(["--no-deps", "--force-reinstall"])
        .arg(&wheel))?;
    eprintln!(
        "xtask: wheel {} built and installed in {:.1} s",
        wheel.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Run a command, failing with its command line on a non-zero exit.
fn run(cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask: {cmd:?}");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed ({status})"))
    }
}

/// One FMU to package: its cargo package, its model identifier (library name, `.fmu`
/// name) and the binary that prints its `modelDescription.xml` and documentation.
struct FmuSpec {
    package: &'static str,
    identifier: &'static str,
    describe_bin: &'static str,
}

/// The FMUs `cargo xtask fmu` builds; a new model is one more entry.
const FMUS: &[FmuSpec] = &[
    FmuSpec {
        package: "eigengyro-fmu",
        identifier: "EigenGyro",
        describe_bin: "eigengyro-describe",
    },
    FmuSpec {
        package: "vehicle-yaw-fmu",
        identifier: "VehicleYaw",
        describe_bin: "vehicle-yaw-describe",
    },
];

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| {
            if p.is_absolute() {
                p
            } else {
                workspace_root().join(p)
            }
        })
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// `cargo xtask fmu`: build the FMUs and package them.
fn fmu() -> Result<(), String> {
    build_and_package(&[])
}

/// One `cargo build --release` of every FMU crate (its cdylib and describe binary) and of
/// `also` (e.g. the CLI), so that the crates they share are compiled once, with one
/// unified feature set; then the FMU archives and the SSP from what was built.
fn build_and_package(also: &[&str]) -> Result<(), String> {
    let packages: Vec<&str> = FMUS
        .iter()
        .map(|f| f.package)
        .chain(also.iter().copied())
        .collect();
    release_build(&packages)?;
    package()
}

/// `cargo build --release -p P` for every `P` of `packages`, in one invocation.
fn release_build(packages: &[&str]) -> Result<(), String> {
    let mut args = vec!["build", "--release"];
    for p in packages {
        args.extend(["-p", p]);
    }
    cargo(&args)
}

/// The FMU archives and `LaneChange.ssp`, from the release build in the target directory.
fn package() -> Result<(), String> {
    let release = target_dir().join("release");
    let out_dir = target_dir().join("fmu");
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let mut packaged = Vec::new();
    for f in FMUS {
        let describe = release.join(f.describe_bin);
        let xml = run_capture(&describe, "xml")?;
        let html = run_capture(&describe, "html")?;
        let lib = release.join(format!("lib{}.so", f.identifier));
        let so = std::fs::read(&lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
        let path = out_dir.join(format!("{}.fmu", f.identifier));
        write_fmu(&path, f.identifier, &xml, &html, &so)?;
        eprintln!("xtask: wrote {}", path.display());
        let description = model_description::FmiModelDescription::from_bytes(&xml)
            .map_err(|e| format!("{}: modelDescription.xml does not parse: {e}", f.identifier))?;
        let archive =
            std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        packaged.push((f.identifier, description, archive));
    }
    let path = out_dir.join(SSP_NAME);
    lane_change_ssp(&path, &packaged)?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(())
}

/// The SSP archive `cargo xtask fmu` writes next to the FMUs.
const SSP_NAME: &str = "LaneChange.ssp";

/// `LaneChange.ssp`: VehicleYaw's yaw rate into EigenGyro's `rate`, both FMUs under
/// `resources/`. `packaged` holds `(identifier, description, .fmu bytes)`.
fn lane_change_ssp(
    path: &Path,
    packaged: &[(&str, model_description::FmiModelDescription, Vec<u8>)],
) -> Result<(), String> {
    let get = |id: &str| {
        packaged
            .iter()
            .find(|p| p.0 == id)
            .ok_or_else(|| format!("{id} was not packaged; {SSP_NAME} needs it"))
    };
    let (vehicle, gyro) = (get("VehicleYaw")?, get("EigenGyro")?);
    let (vehicle_src, gyro_src) = ("resources/VehicleYaw.fmu", "resources/EigenGyro.fmu");
    let components = [
        ssp::Component {
            name: "VehicleYaw",
            source: vehicle_src,
            description: &vehicle.1,
            connectors: &["yaw_rate", "lateral_acceleration", "steering_angle"],
        },
        ssp::Component {
            name: "EigenGyro",
            source: gyro_src,
            description: &gyro.1,
            connectors: &["rate", "rate_estimate", "quadrature_estimate"],
        },
    ];
    let connections = [ssp::Connection {
        start: ("VehicleYaw", "yaw_rate"),
        end: ("EigenGyro", "rate"),
    }];
    // The vehicle's own default experiment covers the whole manoeuvre.
    let default_experiment = vehicle
        .1
        .default_experiment
        .as_ref()
        .and_then(|d| d.start_time.zip(d.stop_time))
        .map(|(start_time, stop_time)| ssp::DefaultExperiment {
            start_time,
            stop_time,
        });
    let ssd = ssp::system_structure(&ssp::SystemStructure {
        name: "LaneChange",
        description: "A car's yaw rate (VehicleYaw, double lane change) measured by the EigenGyro MEMS gyroscope",
        generation_tool: concat!("EigenGyro xtask ", env!("CARGO_PKG_VERSION")),
        components: &components,
        connections: &connections,
        default_experiment,
    })
    .map_err(|e| e.to_string())?;
    ssp::write_ssp(
        path,
        &ssd,
        &[(vehicle_src, &vehicle.2), (gyro_src, &gyro.2)],
    )
    .map_err(|e| e.to_string())
}

/// `cargo xtask demo [ARGS]`: the FMUs and the CLI in one release build, the packages,
/// then the built `eigengyro demo`.
fn demo(args: &[String]) -> Result<(), String> {
    build_and_package(&[CLI])?;
    let fmu_dir = target_dir().join("fmu");
    let out = target_dir().join("demo");
    let (fmu_dir, out) = (fmu_dir.display().to_string(), out.display().to_string());
    let mut sub = vec!["demo", "--fmu-dir", &fmu_dir, "--out", &out];
    sub.extend(args.iter().map(String::as_str));
    run_cli(&sub)
}

/// The CLI's package (and binary) name.
const CLI: &str = "eigengyro";

/// The release build of the CLI, run directly (it was built by the task already).
fn run_cli(args: &[&str]) -> Result<(), String> {
    let exe = target_dir()
        .join("release")
        .join(format!("{CLI}{}", std::env::consts::EXE_SUFFIX));
    run(Command::new(exe).args(args).current_dir(workspace_root()))
}

/// `cargo xtask report [--quick] [--seed N]`: `eigengyro report` in release into
/// `target/report`.
fn report(args: &[String]) -> Result<(), String> {
    let mut pass = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => pass.push(a.clone()),
            "--seed" => {
                let v = it
                    .next()
                    .ok_or_else(|| "`--seed` needs a value".to_owned())?;
                pass.extend([a.clone(), v.clone()]);
            }
            other => {
                return Err(format!(
                    "report: unknown argument `{other}` (accepted: --quick, --seed N)"
                ))
            }
        }
    }
    release_build(&[CLI])?;
    let out = target_dir().join("report").display().to_string();
    let mut sub = vec!["report", "--out", &out];
    sub.extend(pass.iter().map(String::as_str));
    run_cli(&sub)
}

fn run_capture(exe: &Path, arg: &str) -> Result<Vec<u8>, String> {
    let out = Command::new(exe)
        .arg(arg)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(format!(
            "`{} {arg}` failed ({}): {}",
            exe.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(out.stdout)
}

/// Write the archive to a temporary name and rename it, so a reader never sees a
/// half-written `.fmu`.
fn write_fmu(
    path: &Path,
    identifier: &str,
    xml: &[u8],
    html: &[u8],
    so: &[u8],
) -> Result<(), String> {
    let tmp = path.with_extension("fmu.part");
    let err = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", tmp.display());
    let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml),
        (format!("binaries/linux64/{identifier}.so"), so),
        ("documentation/index.html".into(), html),
    ];
    for (name, data) in entries {
        zip.start_file(name, opts).map_err(|e| err(&e))?;
        zip.write_all(data).map_err(|e| err(&e))?;
    }
    zip.finish().map_err(|e| err(&e))?;
    std::fs::rename(&tmp, path)
        .map_err(|e| format!("cannot rename {} to {}: {e}", tmp.display(), path.display()))
}
