//! The FMU side of the gyro: the model metadata (units, documentation, default
//! experiment) and the [`FmuModel`] implementation over [`gyro::Gyro`]; the variables are
//! [`crate::variables`], generated from the gyro's contract table.
//!
//! Before `fmi2ExitInitializationMode` the parameters and input start values are staged in a
//! [`Config`](gyro::Config) (the library's named configuration); exit validates them and
//! initializes the `Gyro` (calibration, scale factor, locked start). Outputs are computed
//! once per change (a step or an input set) on the first read and cached for the other
//! reads.

use fmu::{
    DefaultExperiment, EnumType, FmuModel, LogCategoryDef, ModelError, ModelInfo, ModelLog,
    StateReader, StateWriter, UnitDef, Variable,
};
use gyro::closed_loop::RTOL_RANGE;
use gyro::contract::CONTRACT;
use gyro::{Config, Gyro, Inputs};

pub use crate::model::EigenGyro;
use crate::variables::{ENUM_TYPES, VARIABLES};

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
(default) the closed-form eigenmode coefficients and tuning gain are applied at initialization, \
quantized to <code>alpha_resolution</code> and <code>tuning_gain_resolution</code> and the gain clipped to \
<code>tuning_gain_limit</code>, and the alpha/tuning inputs are ignored (the applied values are the calculated parameters \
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

impl FmuModel for EigenGyro {
    /// 5: the staged inputs and parameters are saved in the contract table's order; 7: the
    /// second wave's parameters among them; 8: the gyro's state in its format 6 (the second
    /// wave's device and servo with the fast path's run of eligible intervals) and
    /// `max_internal_steps` a work budget in units of work (the versions 6 and 7 of the
    /// branches merged here held other payloads and are refused).
    const STATE_VERSION: u32 = 8;

    fn tolerance_range() -> (f64, f64) {
        (RTOL_RANGE.min, RTOL_RANGE.max)
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn enum_types() -> &'static [&'static EnumType] {
        ENUM_TYPES
    }

    fn new() -> Self {
        EigenGyro::with_defaults()
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        _stop_time: Option<f64>,
    ) -> Result<(), ModelError> {
        if let Some(tol) = tolerance {
            self.set_param(gyro::contract::Numeric::Rtol.entry(), tol)?;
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
        // The outputs are cached at the end: the layer checks them next, and an importer
        // reads them.
        match self.advance(h) {
            Some(Ok(())) => Ok(()),
            Some(Err(e)) => Err(step_failed(t, h, e)),
            None => Err(not_initialized()),
        }
    }

    fn initialized(&self) -> Option<bool> {
        Some(self.gyro.is_some())
    }

    #[inline]
    fn outputs_finite(&self) -> Option<bool> {
        Some(EigenGyro::outputs_finite(self))
    }

    fn save_state(&self, w: &mut StateWriter) {
        // The staged configuration (parameters may still change before initialization):
        // every input and parameter of the contract, in table order.
        for e in CONTRACT.iter().filter(|e| e.is_settable()) {
            w.f64(self.config.value(e.slot));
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
        w.i32(self.max_internal_steps);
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
        for e in CONTRACT.iter().filter(|e| e.is_settable()) {
            let v = r.f64()?;
            config
                .set_entry(e, v)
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
        d_inputs
            .validate_derivatives()
            .map_err(|e| ModelError::CorruptState(e.to_string()))?;
        let max_internal_steps = r.i32()?;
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
            let g =
                Gyro::deserialize(&bytes).map_err(|e| ModelError::CorruptState(e.to_string()))?;
            // The parameters are those the gyro was initialized with, which the FMU shows.
            if *g.config() != config.gyro {
                return Err(ModelError::CorruptState(
                    "the gyro's parameters differ from the saved parameter values".into(),
                ));
            }
            Some(g)
        } else {
            None
        };
        self.config = config;
        self.d_inputs = d_inputs;
        self.max_internal_steps = max_internal_steps;
        self.gyro = gyro;
        self.refresh();
        Ok(())
    }
}

#[cold]
#[inline(never)]
fn not_initialized() -> ModelError {
    ModelError::Other("do_step before initialization".into())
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
