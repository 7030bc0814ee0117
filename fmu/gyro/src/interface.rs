//! The FMU side of the gyro: the variable table, the model metadata and the
//! [`FmuModel`] implementation over [`gyro::Gyro`].
//!
//! Before `fmi2ExitInitializationMode` the parameters and input start values are staged in a
//! [`Config`] (the library's named configuration); exit validates them and initializes the
//! `Gyro` (calibration, scale factor, locked start). Outputs are computed once per change (a
//! step or an input set) on the first read and cached for the other reads. The names, units and defaults are the
//! interface contract of DESIGN.md section 7; a test checks this table against the library's
//! own parameter table (`gyro::config::PARAMETERS`) so both mean the same.

use fmu::types::Variability;
use fmu::{
    DefaultExperiment, EnumItem, EnumType, FmuModel, LogCategoryDef, ModelError, ModelInfo,
    ModelLog, StateReader, StateWriter, UnitDef, Variable,
};
use gyro::{Config, Fidelity, Gyro, Input, Inputs, Outputs};
use std::cell::Cell;

/// The exported model.
#[derive(Debug, Clone)]
pub struct EigenGyro {
    config: Config,
    /// Input derivatives staged before initialization.
    d_inputs: Inputs,
    /// `Some` after initialization.
    gyro: Option<Gyro>,
    /// Outputs at the current time, computed on the first get after a change (a step or an
    /// input set), so an importer pays for them once per communication point; a get reads
    /// one field of them in place.
    outputs: Cell<Outputs>,
    /// Whether `outputs` are those of the current state and inputs.
    outputs_fresh: Cell<bool>,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

static UNITS: &[UnitDef] = &[
    UnitDef::si("rad/s", [0, 0, -1, 0, 0, 0, 0, 1])
        .with_display(&[("deg/s", DEG, 0.0), ("deg/h", DEG * 3600.0, 0.0)]),
    UnitDef::si("K", [0, 0, 0, 0, 1, 0, 0, 0]).with_display(&[("degC", 1.0, -273.15)]),
    UnitDef::si("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    UnitDef::si("A", [0, 0, 0, 1, 0, 0, 0, 0]).with_display(&[("nA", 1e9, 0.0)]),
    UnitDef::si("A.s/rad", [0, 0, 1, 1, 0, 0, 0, -1]).with_display(&[(
        "nA/(deg/s)",
        1e9 / DEG,
        0.0,
    )]),
    UnitDef::si("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    UnitDef::si("Ohm", [1, 2, -3, -2, 0, 0, 0, 0]),
    UnitDef::si("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    UnitDef {
        name: "deg",
        exponents: [0, 0, 0, 0, 0, 0, 0, 1],
        factor: 1.0 / DEG,
        offset: 0.0,
        display_units: &[],
    },
    UnitDef {
        name: "rad2/Hz",
        exponents: [0, 0, 1, 0, 0, 0, 0, 2],
        factor: 1.0,
        offset: 0.0,
        display_units: &[],
    },
    UnitDef::si("F", [-1, -2, 4, 2, 0, 0, 0, 0]),
    UnitDef {
        name: "ppm/K2",
        exponents: [0, 0, 0, 0, -2, 0, 0, 0],
        factor: 1e-6,
        offset: 0.0,
        display_units: &[],
    },
    UnitDef {
        name: "ppm/K",
        exponents: [0, 0, 0, 0, -1, 0, 0, 0],
        factor: 1e-6,
        offset: 0.0,
        display_units: &[],
    },
];

static FIDELITY: EnumType = EnumType {
    name: "Fidelity",
    description: Some("Resonator model of the closed loop"),
    items: &[
        EnumItem {
            name: "envelope",
            value: 1,
            description:
                "averaged complex amplitudes in the NCO frame (fast; hours of simulated time)",
        },
        EnumItem {
            name: "carrier",
            value: 2,
            description: "the full real model at the 3.15 MHz carrier (the reference; slow)",
        },
    ],
};

static MODE_MATCHING: EnumType = EnumType {
    name: "ModeMatching",
    description: Some("Mode-matching servo of the tuning gain"),
    items: &[
        EnumItem {
            name: "off",
            value: 1,
            description: "the tuning gain stays as calibrated (or as the input sets it)",
        },
        EnumItem {
            name: "servo",
            value: 2,
            description: "a pilot tone and a lock-in on the rate channel keep the modes matched (pilot-tone method, Ezekwe and Boser 2008)",
        },
    ],
};

static PRESET: EnumType = EnumType {
    name: "Preset",
    description: Some("Device preset: the paper's simulated or measured device"),
    items: &[
        EnumItem {
            name: "paper_simulated",
            value: 1,
            description: "the paper's simulated device: motional_resistance 1082 ohm (COMSOL), sense_coupling_ratio 2 (scale factor 1.62 nA/(deg/s) with equal Q)",
        },
        EnumItem {
            name: "paper_measured",
            value: 2,
            description: "the measured device: motional_resistance 1300 ohm (Fig. 4's -23 dB), sense_coupling_ratio 2.3675 fitted to the measured 1.57 nA/(deg/s)",
        },
    ],
};

static ENUM_TYPES: &[&EnumType] = &[&FIDELITY, &MODE_MATCHING, &PRESET];

static INFO: ModelInfo = ModelInfo {
    model_name: "EigenGyro",
    model_identifier: "EigenGyro",
    description: "Mode-matched piezoelectric MEMS gyroscope in eigenmode operation: 2-DOF resonator, drive PLL, displacement-feedback tuning, sense demodulation",
    author: "EigenGyro project",
    version: env!("CARGO_PKG_VERSION"),
    license: "MIT OR Apache-2.0",
    copyright: "",
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 0.1,
        tolerance: 1e-8,
        step_size: 1e-3,
    },
    units: UNITS,
    log_categories: &[LogCategoryDef {
        name: "logCalibration",
        description: "Calibration at initialization: applied coefficients, scale factor, lock frequency",
    }],
    documentation_html: DOC_HTML,
    example_start_values: &[("split_ppm", "107.0"), ("fidelity", "1")],
};

const DOC_HTML: &str = "<p>A 2-DOF Coriolis vibratory gyroscope (a 3.15 MHz AlN-on-Si annulus) with stiffness \
mismatch and cross-coupling, read and driven through virtual electrodes <code>u(alpha) = (alpha e_a + (1-alpha) e_b) \
/ sqrt(2 alpha (alpha-1)(1-cos theta) + 1)</code>:</p>\n<pre>\nm q'' + (C + Omega G) q' + K q = eta_d V u_in,   \
G = 2 m A_g [[0,-1],[1,0]]\ni_d = eta_d u_out . q',   i_s = eta_s s_out . q'\n</pre>\n<p>The electronics are \
those of the paper's Fig. 8: an NCO drives <code>V = drive_voltage cos(phi)</code>; a PLL (PI on the pickoff \
phase, bandwidth <code>pll_bandwidth_hz</code>) keeps it on the drive resonance; the pickoff current integrated \
and scaled by <code>tuning_gain</code> is fed back (an added stiffness <code>-g k u_in u_out^T</code>; positive \
softens); the sense current is demodulated (phase <code>sense_phase_deg</code>), low-pass filtered \
(2nd-order Butterworth, <code>lpf_cutoff_hz</code>) and divided by the scale factor calibrated at \
initialization: <code>rate_estimate</code>, <code>quadrature_estimate</code>. With <code>auto_align</code> \
(default) the closed-form eigenmode coefficients and tuning gain are applied at initialization and the \
alpha/tuning inputs are ignored (the applied values are the calculated parameters \
<code>applied_alpha_in</code>, <code>applied_alpha_out</code>, <code>applied_tuning_gain</code>). With \
<code>start_locked</code> (default) the gyro starts at its steady operating point. <code>fidelity</code> \
selects the averaged envelope model (default, fast) or the full 3.15 MHz carrier model.</p>\n<p><code>noise</code> \
(off by default) turns on seeded noise: Brownian force noise of one-sided PSD 4 k_B T C on the modes, the \
sense amplifier's input current noise <code>sense_current_noise</code> (A/sqrt(Hz), one-sided; the default gives \
an angle random walk of 0.86 deg/sqrt(h)), a flicker bias <code>bias_instability</code> (default 125 deg/h) and \
1/f demodulation phase noise <code>nco_phase_noise</code>, which turns residual quadrature into bias flicker. \
White sources are drawn on a fixed grid (<code>noise_sample_rate</code>, 10 kHz) as interval averages; the same \
<code>seed</code> gives the same outputs bit for bit on any communication steps over that grid, and the \
generator state is part of the FMU state. Sample <code>rate_estimate</code> at 0.1 ms or faster (or average it) \
for Allan deviations: coarser point samples alias the 1 kHz filter band.</p>";

/// Shorthand for the table entries.
type V = Variable<EigenGyro>;

const FIXED: Variability = Variability::Fixed;

impl EigenGyro {
    /// The outputs at the current time (all zero before initialization).
    #[inline]
    fn outputs(&self) -> Outputs {
        if !self.outputs_fresh.get() {
            self.outputs.set(
                self.gyro
                    .as_ref()
                    .map_or_else(Outputs::default, Gyro::outputs),
            );
            self.outputs_fresh.set(true);
        }
        // Inlined into each getter, this copy is a load of the one field it reads.
        self.outputs.get()
    }

    /// The inputs in effect (the gyro's after initialization, the staged ones before).
    fn inputs(&self) -> Inputs {
        self.gyro
            .as_ref()
            .map_or(self.config.inputs, |g| *g.inputs())
    }

    /// Forget the cached outputs (the state or an input changed).
    #[inline]
    fn refresh(&mut self) {
        self.outputs_fresh.set(false);
    }

    /// Set one input: staged before initialization; on the gyro after (validated, leaving
    /// everything unchanged on error). Setting an input clears its derivative only.
    /// Inlined into each input's setter, where `which` is a constant.
    #[inline]
    fn set_input(&mut self, name: &'static str, v: f64, which: Input) -> Result<(), ModelError> {
        match &mut self.gyro {
            None => self.stage_input(name, v, which),
            Some(g) => match g.set_input(which, v) {
                Ok(()) => {
                    self.refresh();
                    Ok(())
                }
                Err(e) => Err(invalid_input(name, v, e)),
            },
        }
    }

    /// [`set_input`](Self::set_input) before initialization (out of line: not the
    /// stepping loop's path).
    #[inline(never)]
    fn stage_input(&mut self, name: &'static str, v: f64, which: Input) -> Result<(), ModelError> {
        let mut staged = self.config.inputs;
        *staged.field_mut(which) = v;
        staged.validate().map_err(|e| invalid_input(name, v, e))?;
        self.config.inputs = staged;
        *self.d_inputs.field_mut(which) = 0.0;
        Ok(())
    }

    #[inline]
    fn set_input_derivative(&mut self, v: f64, which: Input) {
        match &mut self.gyro {
            None => *self.d_inputs.field_mut(which) = v,
            // Finite by the layer's checks; a failure leaves the derivative unchanged.
            Some(g) => {
                let _ = g.set_input_derivative(which, v);
            }
        }
    }

    /// A configuration entry by its contract name (parameters are set before
    /// initialization only; the layer enforces that).
    fn set_param(&mut self, name: &'static str, v: f64) -> Result<(), ModelError> {
        self.config
            .set(name, v)
            .map_err(|e| ModelError::invalid(name, v, e.to_string()))
    }

    fn param(&self, name: &'static str) -> f64 {
        self.config.get(name).unwrap_or(f64::NAN)
    }

    fn applied(&self) -> gyro::Setting {
        self.gyro.as_ref().map_or(
            gyro::Setting {
                alpha_in: self.config.inputs.alpha_in,
                alpha_out: self.config.inputs.alpha_out,
                tuning_gain: self.config.inputs.tuning_gain,
            },
            |g| g.calibration().setting,
        )
    }
}

macro_rules! input {
    ($name:literal, $field:ident, $which:ident, $start:expr, $unit:literal, $display:literal, $desc:literal) => {
        V::real($name, |m| m.inputs().$field)
            .input()
            .set_real(|m, v| m.set_input($name, v, Input::$which))
            .set_derivative(|m, v| m.set_input_derivative(v, Input::$which))
            .start($start)
            .unit($unit)
            .display_unit($display)
            .description($desc)
    };
    ($name:literal, $field:ident, $which:ident, $start:expr, $unit:literal, $desc:literal) => {
        V::real($name, |m| m.inputs().$field)
            .input()
            .set_real(|m, v| m.set_input($name, v, Input::$which))
            .set_derivative(|m, v| m.set_input_derivative(v, Input::$which))
            .start($start)
            .unit($unit)
            .description($desc)
    };
    ($name:literal, $field:ident, $which:ident, $start:expr, $desc:literal) => {
        V::real($name, |m| m.inputs().$field)
            .input()
            .set_real(|m, v| m.set_input($name, v, Input::$which))
            .set_derivative(|m, v| m.set_input_derivative(v, Input::$which))
            .start($start)
            .description($desc)
    };
}

macro_rules! param {
    ($name:literal, $start:expr, $unit:literal, $desc:literal) => {
        V::real($name, |m| m.param($name))
            .parameter(FIXED)
            .set_real(|m, v| m.set_param($name, v))
            .start($start)
            .unit($unit)
            .description($desc)
    };
    ($name:literal, $start:expr, $desc:literal) => {
        V::real($name, |m| m.param($name))
            .parameter(FIXED)
            .set_real(|m, v| m.set_param($name, v))
            .start($start)
            .description($desc)
    };
}

macro_rules! flag {
    ($name:literal, $start:expr, $desc:literal) => {
        V::boolean($name, |m| m.param($name) != 0.0)
            .parameter(FIXED)
            .set_boolean(|m, v| m.set_param($name, if v { 1.0 } else { 0.0 }))
            .start_bool($start)
            .description($desc)
    };
}

macro_rules! output {
    ($name:literal, $field:ident, $unit:literal, $display:literal, $desc:literal) => {
        V::real($name, |m| m.outputs().$field)
            .output()
            .unit($unit)
            .display_unit($display)
            .description($desc)
    };
    ($name:literal, $field:ident, $unit:literal, $desc:literal) => {
        V::real($name, |m| m.outputs().$field)
            .output()
            .unit($unit)
            .description($desc)
    };
}

const DEVICE_PARAMS: &[&str] = &[
    "f0",
    "quality_factor",
    "split_ppm",
    "misalignment_deg",
    "q_mismatch_ppm",
    "cross_damping_ppm",
    "angular_gain",
    "effective_mass",
    "motional_resistance",
    "sense_coupling_ratio",
    "electrode_pair_angle_deg",
    "tcf_ppm_per_K",
    "q_difference_pct",
    "feedthrough_pickoff",
    "auto_align",
    "alpha_resolution",
    "tuning_gain_resolution",
];

const SPLIT_KNOWNS: &[&str] = &["alpha_in", "alpha_out", "tuning_gain", "temperature"];

static VARIABLES: &[Variable<EigenGyro>] = &[
    input!("rate", rate, Rate, 0.0, "rad/s", "deg/s", "rotation rate about the sensitive axis"),
    input!("alpha_in", alpha_in, AlphaIn, 1.0, "eigenmode coefficient, drive pair (ignored with auto_align)"),
    input!("alpha_out", alpha_out, AlphaOut, 1.0, "eigenmode coefficient, pickoff and sense pairs (ignored with auto_align)"),
    input!("tuning_gain", tuning_gain, TuningGain, 0.0, "displacement-feedback coefficient relative to k; positive softens (ignored with auto_align)"),
    input!("temperature", temperature, Temperature, 300.0, "K", "degC", "die temperature"),
    input!("drive_voltage", drive_voltage, DriveVoltage, 0.09, "V", "NCO drive amplitude (peak)"),
    output!("rate_estimate", rate_estimate, "rad/s", "deg/s", "calibrated rate output: in-phase sense current over the scale factor"),
    output!("quadrature_estimate", quadrature_estimate, "rad/s", "deg/s", "quadrature sense current in rate units"),
    output!("i_drive", i_drive, "A", "nA", "instantaneous pickoff current at the communication point"),
    output!("i_sense", i_sense, "A", "nA", "instantaneous sense current at the communication point"),
    output!("i_drive_amplitude", i_drive_amplitude, "A", "nA", "demodulated, filtered pickoff current amplitude"),
    output!("i_sense_inphase", i_sense_inphase, "A", "nA", "demodulated, filtered in-phase sense current"),
    output!("i_sense_quadrature", i_sense_quadrature, "A", "nA", "demodulated, filtered quadrature sense current"),
    output!("drive_frequency", drive_frequency, "Hz", "NCO (drive) frequency"),
    V::real("frequency_split", |m| m.outputs().frequency_split)
        .output()
        .unit("Hz")
        .depends_on(SPLIT_KNOWNS)
        .description("drive-sense natural frequency split of the tuned device (modal analysis)"),
    V::boolean("pll_locked", |m| m.outputs().pll_locked)
        .output()
        .description("drive loop locked (phase error below 0.1 rad, amplitude above half its calibrated value)"),
    param!("f0", 3.15e6, "Hz", "nominal resonance frequency at 300 K"),
    param!("quality_factor", 6300.0, "mean quality factor of the two modes at 300 K"),
    param!("split_ppm", 107.0, "as-fabricated frequency split (f2-f1)/f0 in ppm"),
    param!("misalignment_deg", 10.0, "deg", "angle of eigenmode 1 from electrode axis e_a (modal plane)"),
    param!("q_mismatch_ppm", 0.0, "damping mismatch 2 dc/c along the electrode axes in ppm (positive: axis a has the higher Q)"),
    param!("cross_damping_ppm", 0.0, "cross-damping c12/c in ppm"),
    param!("angular_gain", 0.876, "angular gain A_g of the Coriolis coupling"),
    param!("effective_mass", 20e-9, "kg", "effective modal mass"),
    param!("motional_resistance", 1082.0, "Ohm", "motional resistance of one electrode pair"),
    param!("sense_coupling_ratio", 2.0, "sense to drive transduction ratio eta_s/eta_d"),
    param!("electrode_pair_angle_deg", 90.0, "deg", "angle between the electrodes of a pair (modal plane)"),
    param!("tcf_ppm_per_K", -12.0, "ppm/K", "temperature coefficient of frequency"),
    param!("pll_bandwidth_hz", 50.0, "Hz", "closed-loop bandwidth of the drive PLL"),
    param!("lpf_cutoff_hz", 1000.0, "Hz", "cutoff of the demodulator low-pass filters (2nd-order Butterworth)"),
    param!("sense_phase_deg", 0.0, "deg", "phase shift of the sense demodulation"),
    flag!("start_locked", true, "start at the steady operating point (PLL locked, envelopes settled)"),
    flag!("auto_align", true, "apply the closed-form eigenmode coefficients and tuning gain at initialization"),
    param!("alpha_resolution", gyro::electronics::DEFAULT_ALPHA_RESOLUTION, "step of the eigenmode coefficients (0 = exact), like the paper's potentiometers; the default 1/200 is fitted to the paper's ~35 dB quadrature reduction"),
    V::enumeration("fidelity", &FIDELITY, |m| match m.config.gyro.fidelity {
        Fidelity::Envelope => 1,
        Fidelity::Carrier => 2,
    })
    .parameter(FIXED)
    .set_integer(|m, v| match v {
        1 | 2 => m.set_param("fidelity", f64::from(v - 1)),
        _ => Err(ModelError::invalid("fidelity", v, "not a Fidelity item (1 envelope, 2 carrier)")),
    })
    .start_int(1)
    .description("resonator model: envelope (averaged, fast) or carrier (full 3.15 MHz)"),
    param!("rtol", 1e-8, "relative tolerance of the integration (the importer's tolerance overrides it when given)"),
    flag!("noise", false, "noise sources on: Brownian force, sense current, flicker bias, NCO phase noise"),
    V::integer("seed", |m| m.param("seed") as i32)
        .parameter(FIXED)
        .set_integer(|m, v| {
            if v < 0 {
                return Err(ModelError::invalid("seed", v, "must be >= 0"));
            }
            m.set_param("seed", f64::from(v))
        })
        .int_range(0, i32::MAX)
        .start_int(1)
        .description("seed of every noise source (the same seed gives the same output bit for bit)"),
    flag!("brownian_noise", true, "Brownian (thermomechanical) force noise 4 k_B T C on the modes (with noise on)"),
    param!("sense_current_noise", gyro::noise_model::DEFAULT_SENSE_CURRENT_NOISE, "sense-amplifier input current noise density in A/sqrt(Hz), one-sided (0 = off; the default gives the paper's ARW of 0.86 deg/sqrt(h))"),
    V::real("bias_instability", |m| m.param("bias_instability"))
        .parameter(FIXED)
        .set_real(|m, v| m.set_param("bias_instability", v))
        .start(gyro::noise_model::DEFAULT_BIAS_INSTABILITY)
        .unit("rad/s")
        .display_unit("deg/h")
        .description("flicker (1/f) bias of the sense channel as an IEEE 952 bias-instability coefficient (0 = off; default 125 deg/h)"),
    param!("nco_phase_noise", gyro::noise_model::DEFAULT_NCO_PHASE_NOISE, "rad2/Hz", "1/f demodulation phase noise: one-sided phase PSD at 1 Hz offset (0 = off)"),
    param!("noise_sample_rate", gyro::noise_model::DEFAULT_NOISE_SAMPLE_RATE, "Hz", "sampling rate of the white noise sources (the PSD is exact well below it)"),
    V::real("applied_alpha_in", |m| m.applied().alpha_in)
        .calculated_parameter()
        .depends_on(&["alpha_in", "f0", "split_ppm", "misalignment_deg", "electrode_pair_angle_deg", "auto_align", "alpha_resolution"])
        .description("drive-pair coefficient in use (closed form with auto_align)"),
    V::real("applied_alpha_out", |m| m.applied().alpha_out)
        .calculated_parameter()
        .depends_on(&["alpha_out", "f0", "split_ppm", "misalignment_deg", "electrode_pair_angle_deg", "auto_align", "alpha_resolution"])
        .description("pickoff/sense-pair coefficient in use (closed form with auto_align)"),
    V::real("applied_tuning_gain", |m| m.applied().tuning_gain)
        .calculated_parameter()
        .depends_on(&["tuning_gain", "f0", "split_ppm", "misalignment_deg", "electrode_pair_angle_deg", "auto_align", "alpha_resolution"])
        .description("tuning gain in use (closed form with auto_align)"),
    V::real("scale_factor", |m| m.gyro.as_ref().map_or(0.0, |g| g.calibration().scale_factor))
        .calculated_parameter()
        .unit("A.s/rad")
        .display_unit("nA/(deg/s)")
        .depends_on(DEVICE_PARAMS)
        .description("in-phase sense current per rad/s, calibrated at initialization at the operating point"),
    param!("tcf2_ppm_per_K2", 0.0, "ppm/K2", "mean quadratic temperature coefficient of frequency"),
    param!("split_tc_ppm_per_K", 0.0, "ppm/K", "linear temperature coefficient of the split (ppm of f0 per K)"),
    param!("split_tc2_ppm_per_K2", gyro::params::DEFAULT_SPLIT_TC2, "ppm/K2", "quadratic temperature coefficient of the split (default fitted to Fig. 6: 6 ppm over -40..+100 degC, largest at 300 K)"),
    param!("q_tc_ppm_per_K", gyro::params::DEFAULT_Q_TC, "ppm/K", "temperature coefficient of both modes' Q (default fitted to Fig. 6: 2.2 % over -40..+100 degC)"),
    param!("q_difference_pct", gyro::params::DEFAULT_Q_DIFFERENCE_PCT, "(Q1 - Q2)/Q of the eigenmodes in percent (default fitted to Fig. 6's 3.2 %; eigenmode 1, the drive mode, the higher)"),
    param!("damping_axis_offset_deg", 0.0, "deg", "angle of the modal damping axes from the eigen axes (0: the damping follows the eigenmodes; non-zero: a cross-damping study)"),
    param!("static_capacitance", gyro::params::DEFAULT_STATIC_CAPACITANCE, "F", "BVD static capacitance C0 of one electrode pair (an estimate from the paper's geometry, not measured)"),
    param!("feedthrough_sense", gyro::params::DEFAULT_FEEDTHROUGH_SENSE, "F", "drive-to-sense feedthrough capacitance (a stated level; zero-rate output in quadrature, and in phase through the tuning feedback voltage)"),
    param!("tuning_gain_resolution", gyro::electronics::DEFAULT_TUNING_GAIN_RESOLUTION, "step of the tuning gain (0 = exact; default 2^-27, a 28-bit coefficient over +-0.5: a stated level)"),
    param!("feedthrough_pickoff", gyro::params::DEFAULT_FEEDTHROUGH_PICKOFF, "F", "drive-to-pickoff feedthrough capacitance (a stated level)"),
    V::enumeration("preset", &PRESET, |m| i32::from(m.config.gyro.device.preset_of().index()) + 1)
        .parameter(FIXED)
        .set_integer(|m, v| match v {
            1 | 2 => m.set_param("preset", f64::from(v - 1)),
            _ => Err(ModelError::invalid("preset", v, "not a Preset item (1 paper_simulated, 2 paper_measured)")),
        })
        .start_int(1)
        .description("device preset; setting it writes motional_resistance and sense_coupling_ratio (set those after it to override)"),
    V::enumeration("mode_matching", &MODE_MATCHING, |m| i32::from(m.config.gyro.servo.mode.index()) + 1)
        .parameter(FIXED)
        .set_integer(|m, v| match v {
            1 | 2 => m.set_param("mode_matching", f64::from(v - 1)),
            _ => Err(ModelError::invalid("mode_matching", v, "not a ModeMatching item (1 off, 2 servo)")),
        })
        .start_int(1)
        .description("mode-matching servo: off, or servo (pilot tone at servo_pilot_hz, lock-in on the rate channel, integrator on the tuning gain; envelope fidelity)"),
    param!("servo_pilot_hz", 20.0, "Hz", "modulation frequency of the servo's pilot tone"),
    param!("servo_pilot_amplitude", 1e-7, "amplitude of the servo's pilot stiffness relative to k (1e-7: 65 deg/s in the quadrature channel)"),
    param!("servo_bandwidth_hz", 2.0, "Hz", "closed-loop bandwidth of the mode-matching servo (below a quarter of the pilot frequency)"),
    output!("rate_estimate_mean", rate_estimate_mean, "rad/s", "deg/s", "mean of rate_estimate over the last communication step (exact integral: no aliasing of the filter band when sampled once per step)"),
    V::real("servo_state", |m| m.outputs().servo_state)
        .output()
        .description("mode-matching servo state: its correction to the tuning gain (0 when off)"),
    V::real("servo_tuning_gain", |m| m.outputs().servo_tuning_gain)
        .output()
        .description("tuning gain in use (calibrated or input, plus the servo's correction, on the tuning-gain grid)"),
    output!("servo_error", servo_error, "rad/s", "deg/s", "servo lock-in output over the last step in rate units, proportional to the drive-sense detuning (0 when off)"),
];

impl FmuModel for EigenGyro {
    const STATE_VERSION: u32 = 4;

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
        EigenGyro {
            config: Config::default(),
            d_inputs: Inputs::ZERO,
            gyro: None,
            outputs: Cell::new(Outputs::default()),
            outputs_fresh: Cell::new(false),
        }
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        _stop_time: Option<f64>,
    ) -> Result<(), ModelError> {
        if let Some(tol) = tolerance {
            self.set_param("rtol", tol)?;
        }
        if start_time != 0.0 {
            // The gyro's clock starts at 0; the layer keeps the FMI time. Nothing in the
            // model depends on absolute time.
        }
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        self.config
            .validate()
            .map_err(|e| ModelError::InvalidParameters(e.to_string()))?;
        let mut g = Gyro::new(self.config.gyro.clone(), self.config.inputs)
            .map_err(|e| ModelError::InvalidParameters(e.to_string()))?;
        g.set_input_derivatives(self.d_inputs)
            .map_err(|e| ModelError::InvalidParameters(e.to_string()))?;
        let c = *g.calibration();
        log.info("logCalibration", || {
            format!(
                "alpha_in {:.10}, alpha_out {:.10}, tuning gain {:.6e}, scale factor {:.6} nA/(deg/s), drive resonance {:.3} Hz",
                c.setting.alpha_in,
                c.setting.alpha_out,
                c.setting.tuning_gain,
                c.scale_factor * 1e9 / DEG,
                c.omega_lock / std::f64::consts::TAU
            )
        });
        self.gyro = Some(g);
        self.refresh();
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64, _log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        let Some(g) = self.gyro.as_mut() else {
            return Err(ModelError::Other("do_step before initialization".into()));
        };
        match g.advance(h) {
            Ok(()) => {
                self.refresh();
                Ok(())
            }
            Err(e) => Err(step_failed(t, h, e)),
        }
    }

    fn save_state(&self, w: &mut StateWriter) {
        // The staged configuration (parameters may still change before initialization).
        for p in gyro::config::PARAMETERS {
            w.f64((p.get)(&self.config));
        }
        let d = self.d_inputs;
        w.f64s(&[
            d.rate,
            d.alpha_in,
            d.alpha_out,
            d.tuning_gain,
            d.temperature,
            d.drive_voltage,
        ]);
        match &self.gyro {
            None => w.bool(false),
            Some(g) => {
                w.bool(true);
                let bytes = g.serialize();
                w.u64(bytes.len() as u64);
                for b in bytes {
                    w.u8(b);
                }
            }
        }
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), ModelError> {
        let mut config = Config::default();
        for p in gyro::config::PARAMETERS {
            let v = r.f64()?;
            config
                .set(p.name, v)
                .map_err(|e| ModelError::CorruptState(e.to_string()))?;
        }
        let d = r.f64s_exact(6)?;
        let d_inputs = Inputs {
            rate: d[0],
            alpha_in: d[1],
            alpha_out: d[2],
            tuning_gain: d[3],
            temperature: d[4],
            drive_voltage: d[5],
        };
        let gyro = if r.bool()? {
            let n = r.u64()?;
            if n > r.remaining() as u64 {
                return Err(ModelError::CorruptState(format!(
                    "gyro state of {n} bytes, only {} left",
                    r.remaining()
                )));
            }
            let mut bytes = Vec::with_capacity(n as usize);
            for _ in 0..n {
                bytes.push(r.u8()?);
            }
            Some(Gyro::deserialize(&bytes).map_err(|e| ModelError::CorruptState(e.to_string()))?)
        } else {
            None
        };
        self.config = config;
        self.d_inputs = d_inputs;
        self.gyro = gyro;
        self.refresh();
        Ok(())
    }
}

#[cold]
#[inline(never)]
fn step_failed(t: f64, h: f64, e: gyro::GyroError) -> ModelError {
    ModelError::StepFailed {
        t,
        h,
        reached: t,
        reason: e.to_string(),
    }
}

#[cold]
#[inline(never)]
fn invalid_input(name: &'static str, v: f64, e: gyro::GyroError) -> ModelError {
    ModelError::invalid(name, v, e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyro::config::{Kind, Role, PARAMETERS};

    /// The FMU table and the library's parameter table name the same things with the same
    /// kinds, and the FMU's start values are the library's defaults.
    #[test]
    fn table_matches_the_library_parameters() {
        let defaults = Config::default();
        let m = EigenGyro::new();
        for p in PARAMETERS {
            let v = VARIABLES
                .iter()
                .find(|v| v.name == p.name)
                .unwrap_or_else(|| panic!("{} missing from the FMU table", p.name));
            let expect = (p.get)(&defaults);
            match (&v.kind, p.kind) {
                (fmu::Kind::Real(r), Kind::Real) => {
                    assert_eq!(r.start, Some(expect), "{}", p.name);
                    assert_eq!((r.get)(&m), expect, "{}", p.name);
                }
                (fmu::Kind::Integer(i), Kind::Integer) => {
                    assert_eq!(i.start.map(f64::from), Some(expect), "{}", p.name);
                    assert_eq!(f64::from((i.get)(&m)), expect, "{}", p.name);
                }
                (fmu::Kind::Boolean(b), Kind::Boolean) => {
                    assert_eq!(b.start, Some(expect != 0.0), "{}", p.name);
                }
                (fmu::Kind::Enumeration(e), Kind::Enumeration(items)) => {
                    assert_eq!(e.start.map(|s| s - 1), Some(expect as i32), "{}", p.name);
                    let fmu_items: Vec<&str> =
                        e.declared_type.items.iter().map(|i| i.name).collect();
                    assert_eq!(fmu_items, items.to_vec());
                }
                (k, kind) => panic!("{}: FMU kind {k:?} vs library {kind:?}", p.name),
            }
            let is_input = matches!(p.role, Role::Input);
            assert_eq!(
                v.causality == fmu::types::Causality::Input,
                is_input,
                "{}",
                p.name
            );
        }
    }
}
