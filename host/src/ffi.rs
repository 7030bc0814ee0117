//! The FMI 2.0 C API as Rust types: the platform types of `fmi2TypesPlatform.h`, the
//! callback struct of `fmi2FunctionTypes.h`, and one typed function pointer per
//! common and Co-Simulation function, resolved from a loaded shared library.
//!
//! Which symbols must exist: every common and Co-Simulation function, except the
//! ones the model description says the FMU does not provide —
//! `fmi2GetFMUstate`/`fmi2SetFMUstate`/`fmi2FreeFMUstate` when
//! `canGetAndSetFMUstate="false"`, the three serialization functions when
//! `canSerializeFMUstate="false"`, and `fmi2GetDirectionalDerivative` when
//! `providesDirectionalDerivative="false"`. Those are `Option`s here; an absent
//! optional function makes its wrapper return [`HostError::Unsupported`] instead of
//! failing the load. All required symbols that are missing are reported together.
//!
//! [`HostError::Unsupported`]: crate::HostError::Unsupported

use std::ffi::{c_char, c_int, c_void};

use model_description::CoSimulation;

/// `fmi2Component`: the FMU's opaque instance pointer.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the host's opaque pointer passed back to callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: the FMU's opaque state snapshot.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = u32;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean` (an `int`, `fmi2True` = 1, `fmi2False` = 0).
pub type Fmi2Boolean = c_int;
/// `fmi2String`.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;
/// `fmi2Status` (a C enum: `int`-sized).
pub type Fmi2Status = c_int;
/// `fmi2Type` (a C enum).
pub type Fmi2Type = c_int;
/// `fmi2StatusKind` (a C enum).
pub type Fmi2StatusKind = c_int;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;
/// `fmi2ModelExchange` in `fmi2Type`.
pub const FMI2_MODEL_EXCHANGE: Fmi2Type = 0;
/// `fmi2CoSimulation` in `fmi2Type`.
pub const FMI2_CO_SIMULATION: Fmi2Type = 1;

/// `fmi2OK`.
pub const FMI2_OK: Fmi2Status = 0;
/// `fmi2Warning`.
pub const FMI2_WARNING: Fmi2Status = 1;
/// `fmi2Discard`.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// `fmi2Error`.
pub const FMI2_ERROR: Fmi2Status = 3;
/// `fmi2Fatal`.
pub const FMI2_FATAL: Fmi2Status = 4;
/// `fmi2Pending`.
pub const FMI2_PENDING: Fmi2Status = 5;

/// `fmi2CallbackLogger`: `void (*)(env, instanceName, status, category, message, ...)`.
pub type Fmi2CallbackLogger = unsafe extern "C" fn(
    Fmi2ComponentEnvironment,
    Fmi2String,
    Fmi2Status,
    Fmi2String,
    Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`: `calloc`-like.
pub type Fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`: `free`-like.
pub type Fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`: completion callback of an asynchronous `fmi2DoStep`.
pub type Fmi2StepFinished = unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct Fmi2CallbackFunctions {
    /// `logger`.
    pub logger: Option<Fmi2CallbackLogger>,
    /// `allocateMemory`.
    pub allocate_memory: Option<Fmi2CallbackAllocateMemory>,
    /// `freeMemory`.
    pub free_memory: Option<Fmi2CallbackFreeMemory>,
    /// `stepFinished` (NULL: the host never runs steps asynchronously).
    pub step_finished: Option<Fmi2StepFinished>,
    /// `componentEnvironment`.
    pub component_environment: Fmi2ComponentEnvironment,
}

macro_rules! fmi2_functions {
    (
        required { $( $rname:ident : $rsym:literal => fn($($rarg:ty),*) $(-> $rret:ty)? ; )* }
        optional { $( $oname:ident : $osym:literal if $cond:ident => fn($($oarg:ty),*) $(-> $oret:ty)? ; )* }
    ) => {
        /// Every FMI 2.0 common and Co-Simulation function, resolved from one library.
        ///
        /// The pointers are valid while the library they came from stays loaded;
        /// [`crate::Fmu`] keeps them next to that library behind an `Arc`.
        #[derive(Debug, Clone, Copy)]
        pub struct Fmi2Functions {
            $(
                #[doc = concat!("`", $rsym, "`.")]
                pub $rname: unsafe extern "C" fn($($rarg),*) $(-> $rret)?,
            )*
            $(
                #[doc = concat!("`", $osym, "` (optional: see the module docs).")]
                pub $oname: Option<unsafe extern "C" fn($($oarg),*) $(-> $oret)?>,
            )*
        }

        impl Fmi2Functions {
            /// The exported names of every function in the table: the FMI 2.0 common
            /// and Co-Simulation API (required first, then the optional ones).
            pub const SYMBOLS: &'static [&'static str] = &[$($rsym,)* $($osym,)*];

            /// The optional functions (see the module docs) that the library does not
            /// export, by exported name.
            pub fn absent(&self) -> Vec<&'static str> {
                let mut absent = Vec::new();
                $(
                    if self.$oname.is_none() {
                        absent.push($osym);
                    }
                )*
                absent
            }

            /// Resolve every function from `library`. Required symbols that are
            /// missing are collected and returned together, by name.
            ///
            /// # Safety
            /// `library` must be an FMI 2.0 binary: each exported symbol of these names
            /// must have the FMI 2.0 signature. The returned pointers must not be called
            /// after `library` is unloaded.
            pub unsafe fn resolve(
                library: &libloading::Library,
                capabilities: &CoSimulation,
            ) -> Result<Self, Vec<&'static str>> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the caller guarantees the symbol has this signature.
                    let $rname = unsafe {
                        library.get::<unsafe extern "C" fn($($rarg),*) $(-> $rret)?>(
                            concat!($rsym, "\0").as_bytes(),
                        )
                    }
                    .ok()
                    .map(|s| *s);
                    if $rname.is_none() {
                        missing.push($rsym);
                    }
                )*
                $(
                    // SAFETY: as above.
                    let $oname = unsafe {
                        library.get::<unsafe extern "C" fn($($oarg),*) $(-> $oret)?>(
                            concat!($osym, "\0").as_bytes(),
                        )
                    }
                    .ok()
                    .map(|s| *s);
                    if $oname.is_none() && capabilities.$cond {
                        missing.push($osym);
                    }
                )*
                match ($($rname,)*) {
                    ($(Some($rname),)*) if missing.is_empty() => Ok(Fmi2Functions {
                        $($rname,)*
                        $($oname,)*
                    }),
                    _ => Err(missing),
                }
            }
        }
    };
}

fmi2_functions! {
    required {
        get_types_platform: "fmi2GetTypesPlatform" => fn() -> *const c_char;
        get_version: "fmi2GetVersion" => fn() -> *const c_char;
        set_debug_logging: "fmi2SetDebugLogging"
            => fn(Fmi2Component, Fmi2Boolean, usize, *const Fmi2String) -> Fmi2Status;
        instantiate: "fmi2Instantiate"
            => fn(Fmi2String, Fmi2Type, Fmi2String, Fmi2String,
                  *const Fmi2CallbackFunctions, Fmi2Boolean, Fmi2Boolean) -> Fmi2Component;
        free_instance: "fmi2FreeInstance" => fn(Fmi2Component);
        setup_experiment: "fmi2SetupExperiment"
            => fn(Fmi2Component, Fmi2Boolean, Fmi2Real, Fmi2Real, Fmi2Boolean, Fmi2Real) -> Fmi2Status;
        enter_initialization_mode: "fmi2EnterInitializationMode" => fn(Fmi2Component) -> Fmi2Status;
        exit_initialization_mode: "fmi2ExitInitializationMode" => fn(Fmi2Component) -> Fmi2Status;
        terminate: "fmi2Terminate" => fn(Fmi2Component) -> Fmi2Status;
        reset: "fmi2Reset" => fn(Fmi2Component) -> Fmi2Status;
        get_real: "fmi2GetReal"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *mut Fmi2Real) -> Fmi2Status;
        get_integer: "fmi2GetInteger"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *mut Fmi2Integer) -> Fmi2Status;
        get_boolean: "fmi2GetBoolean"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *mut Fmi2Boolean) -> Fmi2Status;
        get_string: "fmi2GetString"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *mut Fmi2String) -> Fmi2Status;
        set_real: "fmi2SetReal"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2Real) -> Fmi2Status;
        set_integer: "fmi2SetInteger"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2Integer) -> Fmi2Status;
        set_boolean: "fmi2SetBoolean"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2Boolean) -> Fmi2Status;
        set_string: "fmi2SetString"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2String) -> Fmi2Status;
        set_real_input_derivatives: "fmi2SetRealInputDerivatives"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2Integer,
                  *const Fmi2Real) -> Fmi2Status;
        get_real_output_derivatives: "fmi2GetRealOutputDerivatives"
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2Integer,
                  *mut Fmi2Real) -> Fmi2Status;
        do_step: "fmi2DoStep"
            => fn(Fmi2Component, Fmi2Real, Fmi2Real, Fmi2Boolean) -> Fmi2Status;
        cancel_step: "fmi2CancelStep" => fn(Fmi2Component) -> Fmi2Status;
        get_status: "fmi2GetStatus"
            => fn(Fmi2Component, Fmi2StatusKind, *mut Fmi2Status) -> Fmi2Status;
        get_real_status: "fmi2GetRealStatus"
            => fn(Fmi2Component, Fmi2StatusKind, *mut Fmi2Real) -> Fmi2Status;
        get_integer_status: "fmi2GetIntegerStatus"
            => fn(Fmi2Component, Fmi2StatusKind, *mut Fmi2Integer) -> Fmi2Status;
        get_boolean_status: "fmi2GetBooleanStatus"
            => fn(Fmi2Component, Fmi2StatusKind, *mut Fmi2Boolean) -> Fmi2Status;
        get_string_status: "fmi2GetStringStatus"
            => fn(Fmi2Component, Fmi2StatusKind, *mut Fmi2String) -> Fmi2Status;
    }
    optional {
        get_fmu_state: "fmi2GetFMUstate" if can_get_and_set_fmu_state
            => fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2Status;
        set_fmu_state: "fmi2SetFMUstate" if can_get_and_set_fmu_state
            => fn(Fmi2Component, Fmi2FmuState) -> Fmi2Status;
        free_fmu_state: "fmi2FreeFMUstate" if can_get_and_set_fmu_state
            => fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2Status;
        serialized_fmu_state_size: "fmi2SerializedFMUstateSize" if can_serialize_fmu_state
            => fn(Fmi2Component, Fmi2FmuState, *mut usize) -> Fmi2Status;
        serialize_fmu_state: "fmi2SerializeFMUstate" if can_serialize_fmu_state
            => fn(Fmi2Component, Fmi2FmuState, *mut Fmi2Byte, usize) -> Fmi2Status;
        deserialize_fmu_state: "fmi2DeSerializeFMUstate" if can_serialize_fmu_state
            => fn(Fmi2Component, *const Fmi2Byte, usize, *mut Fmi2FmuState) -> Fmi2Status;
        get_directional_derivative: "fmi2GetDirectionalDerivative" if provides_directional_derivative
            => fn(Fmi2Component, *const Fmi2ValueReference, usize, *const Fmi2ValueReference,
                  usize, *const Fmi2Real, *mut Fmi2Real) -> Fmi2Status;
    }
}

#[cfg(test)]
mod tests {
    use super::Fmi2Functions;

    #[test]
    fn the_table_names_the_34_distinct_fmi2_cosimulation_functions() {
        let mut names = Fmi2Functions::SYMBOLS.to_vec();
        assert!(names.iter().all(|n| n.starts_with("fmi2")), "{names:?}");
        names.sort_unstable();
        names.dedup();
        // fmi2FunctionTypes.h declares 25 functions common to both interfaces (10 life
        // cycle and platform, 8 get/set, 6 FMU state, 1 directional derivative) and 9
        // for Co-Simulation (2 input/output derivatives, doStep, cancelStep, 5 status).
        assert_eq!(names.len(), 34);
        for required in ["fmi2Instantiate", "fmi2DoStep", "fmi2GetStringStatus"] {
            assert!(names.contains(&required), "{required}");
        }
    }
}
