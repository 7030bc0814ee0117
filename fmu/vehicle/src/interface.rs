//! The FMU side of the vehicle: the variable table, the model metadata and the
//! [`FmuModel`] implementation over [`physics::Vehicle`](crate::physics::Vehicle).
//!
//! Before `fmi2ExitInitializationMode` the parameters are staged in plain structs;
//! exit validates them and builds the integrating [`Vehicle`]. Outputs are computed
//! from the current state and input at every get, so a new steering input is visible at
//! once in the outputs with direct feedthrough (`steering_angle`,
//! `lateral_acceleration`).

use fmu::types::Variability;
use fmu::{
    DefaultExperiment, EnumItem, EnumType, FmuModel, LogCategoryDef, ModelError, ModelInfo,
    ModelLog, StateReader, StateWriter, UnitDef, Variable,
};
use solver::ode::StepMemory;

use crate::physics::{InputRamp, Scenario, Steering, Vehicle, VehicleError, VehicleParams};

/// The exported model.
#[derive(Debug, Clone)]
pub struct VehicleYaw {
    params: VehicleParams,
    steering: Steering,
    input: InputRamp,
    rtol: f64,
    start_time: f64,
    /// The budget of one `fmi2DoStep` (the parameter `max_internal_steps`).
    max_internal_steps: i32,
    /// `Some` after initialization.
    sim: Option<Vehicle>,
}

/// Default of `max_internal_steps`: an integrator step of this 4-state system takes well
/// under a microsecond, so a step that runs out of it returns within a fraction of a
/// second.
const DEFAULT_MAX_INTERNAL_STEPS: i32 = 200_000;

const DEG: f64 = 180.0 / std::f64::consts::PI;

static UNITS: &[UnitDef] = &[
    UnitDef::si("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    UnitDef::si("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    UnitDef::si("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    UnitDef::si("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    UnitDef::si("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    UnitDef::si("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
    UnitDef::si("m/s", [0, 1, -1, 0, 0, 0, 0, 0]).with_display(&[("km/h", 3.6, 0.0)]),
    UnitDef::si("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]).with_display(&[("g", 1.0 / 9.80665, 0.0)]),
    UnitDef::si("N/rad", [1, 1, -2, 0, 0, 0, 0, -1]),
    UnitDef::si("rad", [0, 0, 0, 0, 0, 0, 0, 1]).with_display(&[("deg", DEG, 0.0)]),
    UnitDef::si("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]).with_display(&[("deg/s", DEG, 0.0)]),
    UnitDef::si("rad.s2/m2", [0, -2, 2, 0, 0, 0, 0, 1]).with_display(&[(
        "deg/g",
        DEG * 9.80665,
        0.0,
    )]),
];

static SCENARIO: EnumType = EnumType {
    name: "SteeringScenario",
    description: Some("Steering-wheel input of the scenario (added to steering_input)"),
    items: &[
        EnumItem {
            name: "external",
            value: 1,
            description: "no scenario: only steering_input steers",
        },
        EnumItem {
            name: "step_steer",
            value: 2,
            description: "steering_amplitude from steering_start_time on",
        },
        EnumItem {
            name: "sine_steer",
            value: 3,
            description: "steering_amplitude · sin(2π steering_frequency (t − steering_start_time))",
        },
        EnumItem {
            name: "double_lane_change",
            value: 4,
            description: "ISO 3888-style: one sine period out, lane_change_dwell straight, the mirrored period back",
        },
    ],
};

static ENUM_TYPES: &[&EnumType] = &[&SCENARIO];

static INFO: ModelInfo = ModelInfo {
    model_name: "VehicleYaw",
    model_identifier: "VehicleYaw",
    description: "Linear single-track (bicycle) model of a car's yaw and lateral dynamics driven by a steering scenario",
    author: "EigenGyro project",
    version: env!("CARGO_PKG_VERSION"),
    license: "MIT OR Apache-2.0",
    copyright: "",
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 8.0,
        tolerance: 1e-8,
        step_size: 0.01,
    },
    units: UNITS,
    log_categories: &[LogCategoryDef {
        name: "logEvents",
        description: "Steering events (scenario breakpoints) crossed during a step",
    }],
    documentation_html: DOC_HTML,
    example_start_values: &[("scenario", "4"), ("speed", "25.0"), ("steering_amplitude", "0.5")],
};

const DOC_HTML: &str = "<p>A car at constant forward speed <i>u</i>, modelled as a linear single-track \
(bicycle) model with linear tyres. States: lateral velocity <i>v<sub>y</sub></i>, yaw rate <i>r</i>, yaw \
angle <i>&psi;</i> and lateral position <i>Y</i>.</p>\n<pre>\nF_yf = C_f (delta - (v_y + a r)/u)\nF_yr = C_r \
(-(v_y - b r)/u)\nm (v_y' + u r) = F_yf + F_yr\nI_z r' = a F_yf - b F_yr\npsi' = r,  Y' = v_y + u psi\na_y = \
(F_yf + F_yr)/m\n</pre>\n<p>The road-wheel angle is <code>delta = (scenario(t) + steering_input(t)) / \
steering_ratio</code>. The steady-state yaw-rate gain is <code>r/delta = u / (L (1 + K u&sup2;))</code> with \
the understeer gradient <code>K = m (b C_r - a C_f) / (L&sup2; C_f C_r)</code>, <code>L = a + b</code>; both are \
exposed as calculated parameters. The model is integrated with an 8th-order Dormand&ndash;Prince method \
(relative tolerance <code>rtol</code>, or the importer's tolerance), split exactly at the scenario's \
breakpoints. <code>steering_input</code> is held over a step, or extrapolated linearly when a first \
derivative is given with <code>fmi2SetRealInputDerivatives</code>.</p>";

/// A parameter setter that stores the value: the layer has checked it against the
/// variable's declared `[min, max]` (FMI 2.0 bounds are inclusive, so a quantity that
/// must be > 0 declares the smallest physically meaningful positive value as `min`), and
/// the declared range is all that is enforced.
macro_rules! param_setter {
    ($fn:ident, $($field:ident).+) => {
        fn $fn(m: &mut VehicleYaw, v: f64) -> Result<(), ModelError> {
            m.$($field).+ = v;
            Ok(())
        }
    };
}

param_setter!(set_mass, params.mass);
param_setter!(set_inertia, params.yaw_inertia);
param_setter!(set_a, params.cg_to_front_axle);
param_setter!(set_b, params.cg_to_rear_axle);
param_setter!(set_cf, params.cornering_stiffness_front);
param_setter!(set_cr, params.cornering_stiffness_rear);
param_setter!(set_speed, params.speed);
param_setter!(set_ratio, params.steering_ratio);
param_setter!(set_amplitude, steering.amplitude);
param_setter!(set_start, steering.start_time);
param_setter!(set_frequency, steering.frequency);
param_setter!(set_dwell, steering.dwell);

/// Accepted `rtol`; the importer's tolerance is clamped into it ([`FmuModel::tolerance_range`]).
const RTOL_RANGE: (f64, f64) = (1e-14, 1e-2);

fn set_rtol(m: &mut VehicleYaw, v: f64) -> Result<(), ModelError> {
    let (lo, hi) = RTOL_RANGE;
    if !(lo..=hi).contains(&v) {
        return Err(ModelError::invalid(
            "rtol",
            v,
            format!("must be in [{lo}, {hi}]"),
        ));
    }
    m.rtol = v;
    Ok(())
}

fn set_scenario(m: &mut VehicleYaw, v: i32) -> Result<(), ModelError> {
    let s = Scenario::from_value(v)
        .ok_or_else(|| ModelError::invalid("scenario", v, "not a SteeringScenario item"))?;
    m.steering.scenario = s;
    Ok(())
}

impl VehicleYaw {
    fn now(&self) -> f64 {
        self.sim.as_ref().map_or(self.start_time, |s| s.t)
    }

    fn state(&self) -> [f64; 4] {
        self.sim.as_ref().map_or([0.0; 4], |s| s.x)
    }

    fn input_ramp(&self) -> InputRamp {
        self.sim.as_ref().map_or(self.input, |s| s.input)
    }

    fn input_mut(&mut self) -> &mut InputRamp {
        match &mut self.sim {
            Some(s) => &mut s.input,
            None => &mut self.input,
        }
    }

    fn steering_input(&self) -> f64 {
        self.input_ramp().at(self.now())
    }

    fn steering_angle(&self) -> f64 {
        let t = self.now();
        (self.steering.wheel_angle(t) + self.input_ramp().at(t)) / self.params.steering_ratio
    }

    fn lateral_acceleration(&self) -> f64 {
        let x = self.state();
        let (fyf, fyr) = self.params.axle_forces(x[0], x[1], self.steering_angle());
        (fyf + fyr) / self.params.mass
    }
}

fn set_steering_input(m: &mut VehicleYaw, v: f64) -> Result<(), ModelError> {
    // With the scenario's largest angle on top, the tyre forces must stay finite.
    let delta = (v.abs() + m.steering.amplitude.abs()) / m.params.steering_ratio;
    m.params
        .check_steering("steering_input", v, delta)
        .map_err(|e| ModelError::invalid("steering_input", v, e.to_string()))?;
    let t = m.now();
    let inp = m.input_mut();
    inp.value = v;
    inp.since = t;
    Ok(())
}

fn set_steering_rate(m: &mut VehicleYaw, rate: f64) {
    let t = m.now();
    let inp = m.input_mut();
    inp.value = inp.at(t);
    inp.since = t;
    inp.rate = rate;
}

const STEERING_KNOWNS: &[&str] = &[
    "steering_input",
    "steering_ratio",
    "scenario",
    "steering_amplitude",
    "steering_start_time",
    "steering_frequency",
    "lane_change_dwell",
];
const ACCEL_KNOWNS: &[&str] = &[
    "steering_input",
    "steering_ratio",
    "scenario",
    "steering_amplitude",
    "steering_start_time",
    "steering_frequency",
    "lane_change_dwell",
    "mass",
    "cornering_stiffness_front",
];
const GRADIENT_KNOWNS: &[&str] = &[
    "mass",
    "cg_to_front_axle",
    "cg_to_rear_axle",
    "cornering_stiffness_front",
    "cornering_stiffness_rear",
];
const GAIN_KNOWNS: &[&str] = &[
    "mass",
    "cg_to_front_axle",
    "cg_to_rear_axle",
    "cornering_stiffness_front",
    "cornering_stiffness_rear",
    "speed",
];

const FIXED: Variability = Variability::Fixed;

/// Shorthand for the table entries.
type V = Variable<VehicleYaw>;

/// The variables. Each settable Real declares the range it accepts (enforced by the
/// layer, so exactly what is declared): for a car and far beyond it (a 1 kg model to a
/// 1000 t vehicle, 1 cm to 100 m axle distances, 1 N/rad to 1e8 N/rad per axle, 0.1 m/s
/// to 200 m/s, steering ratios 1 to 100, wheel angles within ±20 rad (the scenario) and
/// ±100 rad (the input), 1 mHz to 100 Hz steering); within them the model stays finite,
/// and the quantities the model divides by (mass, inertia, speed, ratio, axle distances,
/// stiffnesses, frequency) have a positive lower bound instead of the `min = 0` they
/// cannot take.
static VARIABLES: &[Variable<VehicleYaw>] = &[
    V::real("mass", |m| m.params.mass)
        .parameter(FIXED)
        .set_real(set_mass)
        .start(1500.0)
        .unit("kg")
        .min(1.0)
        .max(1e6)
        .description("vehicle mass m"),
    V::real("yaw_inertia", |m| m.params.yaw_inertia)
        .parameter(FIXED)
        .set_real(set_inertia)
        .start(2500.0)
        .unit("kg.m2")
        .min(1.0)
        .max(1e8)
        .description("yaw moment of inertia I_z about the centre of mass"),
    V::real("cg_to_front_axle", |m| m.params.cg_to_front_axle)
        .parameter(FIXED)
        .set_real(set_a)
        .start(1.2)
        .unit("m")
        .min(0.01)
        .max(100.0)
        .description("distance a from the centre of mass to the front axle"),
    V::real("cg_to_rear_axle", |m| m.params.cg_to_rear_axle)
        .parameter(FIXED)
        .set_real(set_b)
        .start(1.6)
        .unit("m")
        .min(0.01)
        .max(100.0)
        .description("distance b from the centre of mass to the rear axle"),
    V::real("cornering_stiffness_front", |m| m.params.cornering_stiffness_front)
        .parameter(FIXED)
        .set_real(set_cf)
        .start(80_000.0)
        .unit("N/rad")
        .min(1.0)
        .max(1e8)
        .description("front axle cornering stiffness C_f (both tyres)"),
    V::real("cornering_stiffness_rear", |m| m.params.cornering_stiffness_rear)
        .parameter(FIXED)
        .set_real(set_cr)
        .start(90_000.0)
        .unit("N/rad")
        .min(1.0)
        .max(1e8)
        .description("rear axle cornering stiffness C_r (both tyres)"),
    V::real("speed", |m| m.params.speed)
        .parameter(FIXED)
        .set_real(set_speed)
        .start(20.0)
        .unit("m/s")
        .display_unit("km/h")
        .min(0.1)
        .max(200.0)
        .description("constant forward speed u"),
    V::real("steering_ratio", |m| m.params.steering_ratio)
        .parameter(FIXED)
        .set_real(set_ratio)
        .start(16.0)
        .min(1.0)
        .max(100.0)
        .description("steering-wheel angle per road-wheel angle"),
    V::enumeration("scenario", &SCENARIO, |m| m.steering.scenario as i32)
        .parameter(FIXED)
        .set_integer(set_scenario)
        .start_int(Scenario::DoubleLaneChange as i32)
        .description("steering scenario"),
    V::real("steering_amplitude", |m| m.steering.amplitude)
        .parameter(FIXED)
        .set_real(set_amplitude)
        .start(0.5235987755982988)
        .unit("rad")
        .display_unit("deg")
        .min(-20.0)
        .max(20.0)
        .description("steering-wheel amplitude A of the scenario"),
    V::real("steering_start_time", |m| m.steering.start_time)
        .parameter(FIXED)
        .set_real(set_start)
        .start(1.0)
        .unit("s")
        .min(-1e9)
        .max(1e9)
        .description("time t0 at which the scenario starts"),
    V::real("steering_frequency", |m| m.steering.frequency)
        .parameter(FIXED)
        .set_real(set_frequency)
        .start(0.5)
        .unit("Hz")
        .min(1e-3)
        .max(100.0)
        .description("sine-steer frequency f; one lane change lasts 1/f"),
    V::real("lane_change_dwell", |m| m.steering.dwell)
        .parameter(FIXED)
        .set_real(set_dwell)
        .start(1.0)
        .unit("s")
        .min(0.0)
        .max(1e6)
        .description("straight driving between the two lane changes"),
    V::real("rtol", |m| m.rtol)
        .parameter(FIXED)
        .set_real(set_rtol)
        .start(1e-8)
        .min(RTOL_RANGE.0)
        .max(RTOL_RANGE.1)
        .description("relative tolerance of the integrator (the importer's tolerance overrides it when given)"),
    V::max_internal_steps(
        |m| m.max_internal_steps,
        |m, v| {
            m.max_internal_steps = v;
            Ok(())
        },
        DEFAULT_MAX_INTERNAL_STEPS,
        "work budget of one fmi2DoStep, in internal steps: one internal step is the work of 12 right-hand-side evaluations (an attempted integrator step), and each integrator call (one per piece between steering breakpoints) costs 4 evaluations more; a step that needs more returns fmi2Discard at the last accepted internal step (fmi2LastSuccessfulTime): the same step stops at the same point on any machine, and the default keeps a call under about 0.1 s on a 2020s x86-64 core",
    ),
    V::real("steering_input", VehicleYaw::steering_input)
        .input()
        .set_real(set_steering_input)
        .set_derivative(set_steering_rate)
        .start(0.0)
        .unit("rad")
        .display_unit("deg")
        .min(-100.0)
        .max(100.0)
        .description("external steering-wheel angle, added to the scenario's"),
    V::real("yaw_rate", |m| m.state()[1])
        .output()
        .unit("rad/s")
        .display_unit("deg/s")
        .description("yaw rate r"),
    V::real("lateral_acceleration", VehicleYaw::lateral_acceleration)
        .output()
        .unit("m/s2")
        .display_unit("g")
        .depends_on(ACCEL_KNOWNS)
        .description("lateral acceleration a_y = v_y' + u r at the centre of mass"),
    V::real("steering_angle", VehicleYaw::steering_angle)
        .output()
        .unit("rad")
        .display_unit("deg")
        .depends_on(STEERING_KNOWNS)
        .description("road-wheel steering angle delta"),
    V::real("lateral_velocity", |m| m.state()[0])
        .output()
        .unit("m/s")
        .description("lateral velocity v_y in body axes"),
    V::real("sideslip_angle", |m| m.state()[0] / m.params.speed)
        .output()
        .unit("rad")
        .display_unit("deg")
        .depends_on(&["speed"])
        .description("body sideslip angle beta = v_y / u"),
    V::real("yaw_angle", |m| m.state()[2])
        .output()
        .unit("rad")
        .display_unit("deg")
        .description("yaw (heading) angle psi"),
    V::real("lateral_position", |m| m.state()[3])
        .output()
        .unit("m")
        .description("lateral position Y of the centre of mass in the road frame"),
    V::real("understeer_gradient", |m| m.params.understeer_gradient())
        .calculated_parameter()
        .unit("rad.s2/m2")
        .depends_on(GRADIENT_KNOWNS)
        .description("K = m (b C_r - a C_f) / (L^2 C_f C_r); > 0 understeer"),
    V::real("yaw_rate_gain", |m| m.params.yaw_rate_gain())
        .calculated_parameter()
        .unit("1/s")
        .depends_on(GAIN_KNOWNS)
        .description("steady-state yaw rate per road-wheel angle, u / (L (1 + K u^2))"),
];

fn model_error(e: VehicleError) -> ModelError {
    match &e {
        VehicleError::InvalidParameter {
            name,
            value,
            reason,
        } => ModelError::InvalidParameters(format!("{name} = {value}: {reason}")),
        VehicleError::InvalidState { .. } => ModelError::CorruptState(e.to_string()),
        VehicleError::WorkLimit { .. } | VehicleError::Integration(_) => {
            ModelError::Other(e.to_string())
        }
    }
}

impl FmuModel for VehicleYaw {
    const STATE_VERSION: u32 = 2;

    fn tolerance_range() -> (f64, f64) {
        RTOL_RANGE
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn enum_types() -> &'static [&'static EnumType] {
        ENUM_TYPES
    }

    fn new() -> Self {
        VehicleYaw {
            params: VehicleParams::default(),
            steering: Steering::default(),
            input: InputRamp::default(),
            rtol: 1e-8,
            start_time: 0.0,
            max_internal_steps: DEFAULT_MAX_INTERNAL_STEPS,
            sim: None,
        }
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        _stop_time: Option<f64>,
    ) -> Result<(), ModelError> {
        if let Some(tol) = tolerance {
            set_rtol(self, tol)?;
        }
        self.start_time = start_time;
        self.input.since = start_time;
        Ok(())
    }

    fn exit_initialization(&mut self, _log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        let mut v = Vehicle::new(self.params, self.steering, self.rtol, self.start_time)
            .map_err(model_error)?;
        v.input = self.input;
        self.sim = Some(v);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        let Some(sim) = self.sim.as_mut() else {
            return Err(ModelError::Other("do_step before initialization".into()));
        };
        // The layer checked that t is the current time within rounding; take it exactly.
        sim.t = t;
        match sim.advance_within(t + h, self.max_internal_steps as u64) {
            Ok(crossed) => {
                if crossed > 0 {
                    log.info("logEvents", || {
                        format!("{crossed} steering event(s) in the step [{t}, {}]", t + h)
                    });
                }
                Ok(())
            }
            Err(e) => Err(ModelError::StepFailed {
                t,
                h,
                reached: sim.t,
                reason: e.to_string(),
            }),
        }
    }

    fn initialized(&self) -> Option<bool> {
        Some(self.sim.is_some())
    }

    fn save_state(&self, w: &mut StateWriter) {
        let p = &self.params;
        for x in [
            p.mass,
            p.yaw_inertia,
            p.cg_to_front_axle,
            p.cg_to_rear_axle,
            p.cornering_stiffness_front,
            p.cornering_stiffness_rear,
            p.speed,
            p.steering_ratio,
        ] {
            w.f64(x);
        }
        let s = &self.steering;
        w.i32(s.scenario as i32);
        for x in [s.amplitude, s.start_time, s.frequency, s.dwell] {
            w.f64(x);
        }
        write_ramp(w, &self.input);
        w.f64(self.rtol);
        w.f64(self.start_time);
        w.i32(self.max_internal_steps);
        match &self.sim {
            None => w.bool(false),
            Some(v) => {
                w.bool(true);
                write_ramp(w, &v.input);
                w.f64(v.t);
                w.f64s(&v.x);
                let m = v.step_memory();
                w.opt_f64(m.h_next);
                w.f64(m.h_prev);
                w.f64(m.err_prev);
            }
        }
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), ModelError> {
        let mut f = || r.f64();
        let params = VehicleParams {
            mass: f()?,
            yaw_inertia: f()?,
            cg_to_front_axle: f()?,
            cg_to_rear_axle: f()?,
            cornering_stiffness_front: f()?,
            cornering_stiffness_rear: f()?,
            speed: f()?,
            steering_ratio: f()?,
        };
        let sv = r.i32()?;
        let scenario = Scenario::from_value(sv)
            .ok_or_else(|| ModelError::CorruptState(format!("scenario value {sv}")))?;
        let steering = Steering {
            scenario,
            amplitude: r.f64()?,
            start_time: r.f64()?,
            frequency: r.f64()?,
            dwell: r.f64()?,
        };
        let input = read_ramp(r)?;
        let rtol = r.f64()?;
        let start_time = r.f64()?;
        let max_internal_steps = r.i32()?;
        for (name, value) in input
            .named()
            .into_iter()
            .chain([("start_time", start_time)])
        {
            if !value.is_finite() {
                return Err(ModelError::CorruptState(format!(
                    "{name} = {value}: must be finite"
                )));
            }
        }
        let sim = if r.bool()? {
            let vin = read_ramp(r)?;
            let t = r.f64()?;
            let xs = r.f64s_exact(4)?;
            let x = [xs[0], xs[1], xs[2], xs[3]];
            let memory = StepMemory {
                h_next: r.opt_f64()?,
                h_prev: r.f64()?,
                err_prev: r.f64()?,
            };
            Some(
                Vehicle::from_parts(params, steering, vin, t, x, rtol, memory)
                    .map_err(|e| ModelError::CorruptState(e.to_string()))?,
            )
        } else {
            None
        };
        *self = VehicleYaw {
            params,
            steering,
            input,
            rtol,
            start_time,
            max_internal_steps,
            sim,
        };
        Ok(())
    }
}

fn write_ramp(w: &mut StateWriter, r: &InputRamp) {
    w.f64(r.value);
    w.f64(r.rate);
    w.f64(r.since);
}

fn read_ramp(r: &mut StateReader<'_>) -> Result<InputRamp, ModelError> {
    Ok(InputRamp {
        value: r.f64()?,
        rate: r.f64()?,
        since: r.f64()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu::{Instance, VariableTable};
    use model_description::FmiModelDescription;

    fn instance() -> Instance<VehicleYaw> {
        let guid = VariableTable::<VehicleYaw>::build()
            .unwrap()
            .guid()
            .to_owned();
        Instance::new("v", 1, &guid, None, false).unwrap()
    }

    #[test]
    fn generated_description_validates_and_round_trips() {
        let xml = fmu::model_description_xml::<VehicleYaw>().unwrap();
        let md = FmiModelDescription::from_str(&xml).unwrap();
        md.validate().unwrap_or_else(|e| panic!("{e:#?}"));
        assert_eq!(
            FmiModelDescription::from_str(&md.to_xml_string().unwrap()).unwrap(),
            md
        );
        let yaw = md.variable_by_name("yaw_rate").unwrap();
        assert_eq!(
            yaw.as_real().unwrap().display_unit.as_deref(),
            Some("deg/s")
        );
        assert_eq!(md.outputs().count(), 7);
    }

    #[test]
    fn getters_return_the_table_start_values_after_instantiation() {
        let mut inst = instance();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        for (i, v) in VARIABLES.iter().enumerate() {
            let vr = inst.table().value_reference(i);
            match &v.kind {
                fmu::Kind::Real(r) => {
                    if let Some(s) = r.start {
                        let mut out = [0.0];
                        inst.get_real(&[vr], &mut out).unwrap();
                        assert_eq!(out[0], s, "{}", v.name);
                    }
                }
                fmu::Kind::Enumeration(e) => {
                    let mut out = [0];
                    inst.get_integer(&[vr], &mut out).unwrap();
                    assert_eq!(Some(out[0]), e.start, "{}", v.name);
                }
                fmu::Kind::Integer(i) => {
                    let mut out = [0];
                    inst.get_integer(&[vr], &mut out).unwrap();
                    assert_eq!(Some(out[0]), i.start, "{}", v.name);
                }
                _ => unreachable!("VehicleYaw has Real, Integer and Enumeration variables only"),
            }
        }
    }

    #[test]
    fn calculated_parameters_follow_the_physics() {
        let m = VehicleYaw::new();
        let get = |name: &str| {
            let v = VARIABLES.iter().find(|v| v.name == name).unwrap();
            match &v.kind {
                fmu::Kind::Real(r) => (r.get)(&m),
                _ => unreachable!(),
            }
        };
        assert_eq!(get("understeer_gradient"), m.params.understeer_gradient());
        assert_eq!(get("yaw_rate_gain"), m.params.yaw_rate_gain());
    }

    #[test]
    fn serialized_state_restores_bit_identical_continuation() {
        let mut a = instance();
        a.setup_experiment(None, 0.0, None).unwrap();
        a.enter_initialization_mode().unwrap();
        a.exit_initialization_mode().unwrap();
        let h = 0.01;
        for k in 0..150 {
            a.do_step(k as f64 * h, h).unwrap();
        }
        let snap = a.get_fmu_state().unwrap();
        let bytes = a
            .serialize_fmu_state(fmu::Function::SerializeFmuState, &snap)
            .unwrap();
        let mut b = instance();
        let restored = b.deserialize_fmu_state(&bytes).unwrap();
        b.set_fmu_state(&restored).unwrap();
        let vr_yaw = 1; // the second Real output is not needed: compare all Reals
        let _ = vr_yaw;
        let n_real = VARIABLES
            .iter()
            .filter(|v| matches!(v.kind, fmu::Kind::Real(_)))
            .count() as u32;
        let vrs: Vec<u32> = (0..n_real).collect();
        for k in 150..400 {
            a.do_step(k as f64 * h, h).unwrap();
            b.do_step(k as f64 * h, h).unwrap();
        }
        let (mut ya, mut yb) = (vec![0.0; vrs.len()], vec![0.0; vrs.len()]);
        a.get_real(&vrs, &mut ya).unwrap();
        b.get_real(&vrs, &mut yb).unwrap();
        assert_eq!(
            ya.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            yb.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }
}
