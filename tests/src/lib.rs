//! Test support: the packaged FMUs (`cargo xtask fmu` writes them to `target/fmu/`)
//! met the way an importer meets them, through the project's importer `fmi-host`.
//!
//! `fmi-host` unzips the `.fmu`, parses `modelDescription.xml`, loads the platform
//! binary and resolves the FMI 2.0 functions from C type declarations of its own
//! (`fmi_host::ffi`); it depends on nothing of the export layer in `fmu/`, so these
//! tests see the FMUs only through their C interface. The tests load with
//! [`fmi_host::Fmu::open`], instantiate with [`fmi_host::Fmu::instantiate`] (whose
//! instances store the FMU's log messages) or, to send deliberately bad arguments,
//! by hand with a [`fmi_host::MessageLog`]'s callbacks, and call the FMU either
//! through the typed wrappers or — where a test must see the FMU's own status code,
//! or pass NULL or foreign pointers, wrong value references, out-of-state calls —
//! through the raw function table ([`fmi_host::Fmu::functions`]) on
//! [`fmi_host::Instance::component_ptr`]. [`Raw`] shortens the raw calls the tests
//! make most.

pub mod fuzz;
pub mod serialized;

use std::path::{Path, PathBuf};

use fmi_host::ffi::{
    Fmi2Component, Fmi2Functions, Fmi2Status, Fmi2ValueReference, FMI2_FALSE, FMI2_OK, FMI2_TRUE,
};
use fmi_host::{Echo, Fmu, Instance, InstanceOptions};

/// Where `cargo xtask fmu` writes the packages: `$EIGENGYRO_FMU_DIR` if set, else
/// `fmu/` in the target directory (`$CARGO_TARGET_DIR`, relative to the workspace
/// root, or `target`).
pub fn fmu_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("EIGENGYRO_FMU_DIR") {
        return PathBuf::from(d);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| if p.is_absolute() { p } else { root.join(p) })
        .unwrap_or_else(|| root.join("target"));
    target.join("fmu")
}

/// The package `<identifier>.fmu` (panics, naming the missing file and the command
/// that makes it, if it is not there).
pub fn fmu_path(identifier: &str) -> PathBuf {
    let p = fmu_dir().join(format!("{identifier}.fmu"));
    assert!(
        p.is_file(),
        "{} missing: run `cargo xtask fmu` first",
        p.display()
    );
    p
}

/// Load `<identifier>.fmu` with `fmi-host` (panics with the importer's error).
pub fn open(identifier: &str) -> Fmu {
    let path = fmu_path(identifier);
    Fmu::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Instance options with the FMU's debug logging off (errors are still logged and
/// stored) and nothing echoed.
pub fn quiet() -> InstanceOptions {
    InstanceOptions {
        visible: false,
        logging_on: false,
        echo: Echo::Silent,
    }
}

/// Value reference of a variable by name (panics if there is none).
pub fn vr(fmu: &Fmu, name: &str) -> Fmi2ValueReference {
    fmu.handle(name)
        .map(|h| h.value_reference)
        .unwrap_or_else(|| panic!("no variable `{name}` in the model description"))
}

/// Value references of the FMU's outputs, in description order.
pub fn outputs(fmu: &Fmu) -> Vec<Fmi2ValueReference> {
    fmu.description()
        .outputs()
        .map(|v| v.value_reference)
        .collect()
}

/// An FMI function that takes only the component.
pub type SimpleFn = unsafe extern "C" fn(Fmi2Component) -> Fmi2Status;

/// The raw calls the tests make most, on an instance's component through its FMU's
/// function table: each returns the FMU's own `fmi2Status` and bypasses the state
/// tracking of [`Instance`] (which therefore only frees the component on drop).
pub trait Raw {
    /// `fmi2SetupExperiment` (no tolerance, start 0, no stop time),
    /// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`; each must return
    /// `fmi2OK`.
    fn raw_initialize(&self);
    /// `fmi2SetupExperiment` (no tolerance, start 0, no stop time) and
    /// `fmi2EnterInitializationMode`; each must return `fmi2OK`.
    fn raw_enter_initialization(&self);
    /// `fmi2GetReal` of `vrs`: the status and the values.
    fn raw_get_reals(&self, vrs: &[Fmi2ValueReference]) -> (Fmi2Status, Vec<f64>);
    /// `fmi2SetReal` (`vrs` and `values` of one length).
    fn raw_set_reals(&self, vrs: &[Fmi2ValueReference], values: &[f64]) -> Fmi2Status;
    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    fn raw_step(&self, t: f64, h: f64) -> Fmi2Status;
    /// The function `pick` chooses from this instance's table among those that take
    /// only the component (`|f| f.reset`, `|f| f.terminate`, ...).
    fn raw_call(&self, pick: impl FnOnce(&Fmi2Functions) -> SimpleFn) -> Fmi2Status;
}

impl Raw for Instance {
    fn raw_initialize(&self) {
        self.raw_enter_initialization();
        // SAFETY: the live component of this instance.
        let s = unsafe { (self.functions().exit_initialization_mode)(self.component_ptr()) };
        assert_eq!(s, FMI2_OK);
    }

    fn raw_enter_initialization(&self) {
        let (f, c) = (self.functions(), self.component_ptr());
        // SAFETY: the live component of this instance; plain values.
        unsafe {
            assert_eq!(
                (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                FMI2_OK
            );
            assert_eq!((f.enter_initialization_mode)(c), FMI2_OK);
        }
    }

    fn raw_get_reals(&self, vrs: &[Fmi2ValueReference]) -> (Fmi2Status, Vec<f64>) {
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: the live component; both arrays have `vrs.len()` elements.
        let s = unsafe {
            (self.functions().get_real)(
                self.component_ptr(),
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
            )
        };
        (s, out)
    }

    fn raw_set_reals(&self, vrs: &[Fmi2ValueReference], values: &[f64]) -> Fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: the live component; both arrays have `vrs.len()` elements.
        unsafe {
            (self.functions().set_real)(
                self.component_ptr(),
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        }
    }

    fn raw_step(&self, t: f64, h: f64) -> Fmi2Status {
        // SAFETY: the live component; plain values.
        unsafe { (self.functions().do_step)(self.component_ptr(), t, h, FMI2_TRUE) }
    }

    fn raw_call(&self, pick: impl FnOnce(&Fmi2Functions) -> SimpleFn) -> Fmi2Status {
        let f = pick(self.functions());
        // SAFETY: a function of this instance's library, on its live component.
        unsafe { f(self.component_ptr()) }
    }
}

/// Dynamic symbols defined by a shared library, read with `nm -D --defined-only`.
pub fn defined_dynamic_symbols(lib: &Path) -> Result<Vec<String>, String> {
    let out = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(lib)
        .output()
        .map_err(|e| format!("cannot run nm (binutils): {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "nm failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().last().map(str::to_owned))
        .collect())
}
