//! What the report shows ([`Results`]) and its comparison table against the paper
//! ([`table`]: one [`Row`] per figure, each with its [`Tolerance`]).

use solver::allan;

use super::figures::{self, Plan};

/// How a model value is judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// Within `rel` of `target`.
    Relative {
        /// The paper's value.
        target: f64,
        /// Relative tolerance.
        rel: f64,
    },
    /// Below this (in magnitude).
    Below(f64),
}

impl Tolerance {
    /// Whether `v` satisfies it (false for a non-finite `v`).
    pub fn holds(&self, v: f64) -> bool {
        v.is_finite()
            && match *self {
                Tolerance::Relative { target, rel } => (v - target).abs() <= rel * target.abs(),
                Tolerance::Below(x) => v.abs() < x,
            }
    }

    pub fn describe(&self) -> String {
        match *self {
            Tolerance::Relative { target, rel } => format!("{target} ± {} %", rel * 100.0),
            Tolerance::Below(x) => format!("< {x}"),
        }
    }
}

/// Where a table figure comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The figure is (or follows one-to-one from) a parameter the paper gives.
    Input,
    /// A parameter was fitted so that the model shows the paper's figure.
    Calibrated,
    /// The model computes it from other inputs: changing those changes it (a test per row).
    Predicted,
}

impl Kind {
    /// The name in figures.json.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Calibrated => "calibrated",
            Kind::Predicted => "predicted",
        }
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Input, calibrated or predicted.
    pub kind: Kind,
    /// What it is an input from, fitted to, or predicted from.
    pub source: &'static str,
    /// Key in figures.json.
    pub key: &'static str,
    /// Figure name.
    pub figure: &'static str,
    /// The paper's value, as the paper states it.
    pub paper: &'static str,
    /// The model's value.
    pub model: f64,
    /// Unit.
    pub unit: &'static str,
    /// Tolerance (DESIGN.md section 6).
    pub tolerance: Tolerance,
    /// How the model value was obtained.
    pub how: String,
    /// The figure comes from a shortened (`--quick`) run: the tolerance is not claimed.
    pub quick: bool,
}

impl Row {
    /// Whether the model value holds.
    pub fn holds(&self) -> bool {
        self.tolerance.holds(self.model)
    }
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Results {
    pub(super) plan: Plan,
    pub(super) device: gyro::Figures,
    pub(super) sf_closed_form_na_per_dps: f64,
    pub(super) sf_line: figures::ScaleFactorLine,
    pub(super) rate_sweep: figures::RateSweep,
    pub(super) brownian: figures::BrownianRead,
    pub(super) all_noise: figures::AllNoiseRead,
    pub(super) resolution_study: Vec<figures::StudyPoint>,
    pub(super) phase_study: Vec<figures::StudyPoint>,
    pub(super) response: figures::TimeResponse,
    pub(super) fig4: Vec<figures::StateSweep>,
    pub(super) zro: figures::ZroCurve,
    pub(super) thermal: figures::Thermal,
    pub(super) ramps: figures::Ramps,
    pub(super) reduction_curve: Vec<(f64, f64)>,
    pub(super) wall_s: f64,
}

/// The comparison table.
pub fn table(r: &Results) -> Vec<Row> {
    let d = &r.device;
    let q = r.plan.quick;
    let noise_how = |what: &str, s: f64| format!("{what}; {s:.0} s simulated");
    vec![
        Row {
            key: "scale_factor_nA_per_dps",
            kind: Kind::Predicted,
            source: "R_m, Q of the sense mode, A_g, V_d, eta_s/eta_d (inputs) through the closed loop",
            figure: "scale factor (Fig. 5a)",
            paper: "1.62 simulated (1.57 measured)",
            model: r.sf_line.slope,
            unit: "nA/(deg/s)",
            tolerance: Tolerance::Relative { target: 1.62, rel: 0.02 },
            how: format!(
                "slope of the simulated settled in-phase sense current over ±100 deg/s (closed form {:.4}, analysis {:.4})",
                r.sf_closed_form_na_per_dps, d.scale_factor_na_per_dps
            ),
            quick: false,
        },
        Row {
            key: "bandwidth_hz",
            kind: Kind::Predicted,
            source: "Q of the sense mode and f0 (inputs) through the closed loop's rate transfer",
            figure: "mode-matched rate bandwidth",
            paper: "≈ 250 (f0/2Q)",
            model: r.rate_sweep.bandwidth_hz,
            unit: "Hz",
            tolerance: Tolerance::Relative { target: 250.0, rel: 0.03 },
            how: format!(
                "simulated rate-frequency sweep of the closed loop (envelope, sinusoidal rate, single-bin DFT): −3 dB point by bisection, ±0.5 Hz; the analysis of the rate transfer gives {:.2} Hz (the 1 kHz output filter takes ~0.2 % off the gain at 250 Hz)",
                d.bandwidth_hz
            ),
            quick: false,
        },
        Row {
            key: "mechanical_bandwidth_hz",
            kind: Kind::Predicted,
            source: "Q of the drive mode and f0 (inputs)",
            figure: "mechanical bandwidth",
            paper: "500 (f0/Q)",
            model: d.mechanical_bandwidth_hz,
            unit: "Hz",
            tolerance: Tolerance::Relative { target: 500.0, rel: 0.03 },
            how: "analysis: half-power width of the drive admittance".into(),
            quick: false,
        },
        Row {
            key: "brownian_noise_deg_per_h_rthz",
            kind: Kind::Predicted,
            source: "4 k_B T c_s with T, Q, R_m, A_g, V_d (inputs): fluctuation-dissipation",
            figure: "Brownian noise-equivalent rate (one-sided)",
            paper: "24.7",
            model: r.brownian.density_deg_h_rthz,
            unit: "(deg/h)/√Hz",
            tolerance: Tolerance::Relative { target: 24.7, rel: 0.05 },
            how: noise_how(
                &format!(
                    "Brownian noise only: −1/2 line of the ADEV (τ ≥ {} s) at τ = 1 s, N, as √2·N (closed form {:.3})",
                    figures::TAU_MIN_READ, r.brownian.closed_form_deg_h_rthz
                ),
                r.brownian.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "arw_deg_per_rth",
            kind: Kind::Calibrated,
            source: "sense_current_noise fitted to the paper's measured 0.86 deg/sqrt(h) (the Brownian share is predicted)",
            figure: "angle random walk",
            paper: "0.86 (with interface noise)",
            model: r.all_noise.arw_deg_rth,
            unit: "deg/√h",
            tolerance: Tolerance::Relative { target: 0.86, rel: 0.10 },
            how: noise_how(
                &format!(
                    "all default noise: N of the three-term ADEV fit over τ ≥ {} s (plain −1/2 line read: {:.4})",
                    figures::TAU_MIN_READ,
                    allan::units::arw_rad_per_rts_to_deg_per_rth(r.all_noise.line.value)
                ),
                r.all_noise.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "bias_instability_deg_per_h",
            kind: Kind::Calibrated,
            source: "bias_instability fitted as the remainder of the paper's 125 deg/h (the NCO phase noise on the residual quadrature is predicted: noise-budget)",
            figure: "bias instability",
            paper: "125",
            model: r.all_noise.bi_deg_h,
            unit: "deg/h",
            tolerance: Tolerance::Relative { target: 125.0, rel: 0.20 },
            how: noise_how(
                &format!(
                    "all default noise: B of the same fit (plain flat-minimum/0.664 read: {:.1} at τ = {:.3} s)",
                    allan::units::rad_per_s_to_deg_per_h(r.all_noise.floor.bias_instability),
                    r.all_noise.floor.tau
                ),
                r.all_noise.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "quadrature_reduction_db",
            kind: Kind::Calibrated,
            source: "alpha_resolution 1/200 fitted to the paper's ~35 dB (the curve against the resolution is predicted)",
            figure: "quadrature reduction by eigenmode operation",
            paper: "≈ 35",
            model: d.quadrature_reduction_db,
            unit: "dB",
            tolerance: Tolerance::Relative { target: 35.0, rel: 3.0 / 35.0 },
            how: format!(
                "analysis: zero-rate output at α = 1 over its RMS over the quantization cell of the default alpha_resolution ({}) around the closed-form α; exact coefficients give {:.0} dB; the curve against the resolution is in figures.json",
                gyro::electronics::DEFAULT_ALPHA_RESOLUTION, d.quadrature_reduction_exact_db
            ),
            quick: false,
        },
        Row {
            key: "split_as_fabricated_ppm",
            kind: Kind::Input,
            source: "split_ppm = 107 (the paper's measured split)",
            figure: "frequency split as fabricated",
            paper: "107",
            model: d.split_ppm,
            unit: "ppm",
            tolerance: Tolerance::Relative { target: 107.0, rel: 0.01 },
            how: "analysis: modal analysis of (M, K) as fabricated (the 1 % tolerance is ours: the split is an input parameter, so this checks the modal analysis)".into(),
            quick: false,
        },
        Row {
            key: "split_after_tuning_ppm",
            kind: Kind::Predicted,
            source: "the closed-form tuning at the quantized alpha and tuning gain (alpha_resolution, tuning_gain_resolution)",
            figure: "frequency split after tuning",
            paper: "tuned to < 1",
            model: d.split_after_tuning_ppm,
            unit: "ppm",
            tolerance: Tolerance::Below(1.0),
            how: "analysis: modal analysis of the tuned stiffness at the closed-form tuning gain".into(),
            quick: false,
        },
        Row {
            key: "tcf_ppm_per_K",
            kind: Kind::Input,
            source: "tcf_ppm_per_K = -12 (the paper's measured TCF)",
            figure: "temperature coefficient of frequency",
            paper: "−12",
            model: d.tcf_ppm_per_k,
            unit: "ppm/K",
            tolerance: Tolerance::Relative { target: -12.0, rel: 0.01 },
            how: format!(
                "analysis: drive-mode frequency at T ± 10 K (least-squares slope over −40…100 °C: {:.3}; 1 % is ours, DESIGN states −12 exactly)",
                r.thermal.summary.tcf_ppm_per_k
            ),
            quick: false,
        },
        Row {
            key: "motional_resistance_ohm",
            kind: Kind::Input,
            source: "motional_resistance = 1082 (the paper's simulated value), read back through the tuning loop",
            figure: "motional resistance",
            paper: "1082 simulated (≈ 1300 measured)",
            model: d.motional_resistance_ohm,
            unit: "Ω",
            tolerance: Tolerance::Relative { target: 1082.0, rel: 0.01 },
            how: "analysis: 1/|Y_d| of the drive port at the calibrated drive resonance (1 % is ours: against the paper's simulated value)".into(),
            quick: false,
        },
        Row {
            key: "drive_s21_peak_db",
            kind: Kind::Predicted,
            source: "R_m, C0, the feedthrough and the 50 ohm ports of the network analyzer",
            figure: "drive transmission at resonance (Fig. 4)",
            paper: "≈ −23 (measured, R_m ≈ 1300)",
            model: d.drive_s21_peak_db,
            unit: "dB",
            tolerance: Tolerance::Relative { target: -21.5, rel: 0.02 },
            how: "analysis: |S21| between 50 Ω ports at the drive resonance (2 Z0/(2 Z0 + R_m) = −21.5 dB for the simulated 1082 Ω; the paper_measured preset gives −22.9)".into(),
            quick: false,
        },
        Row {
            key: "split_ppm_variation",
            kind: Kind::Calibrated,
            source: "split_tc2_ppm_per_K2 fitted to the paper's 6 ppm over −40…100 °C",
            figure: "split variation over −40…100 °C (Fig. 6)",
            paper: "6",
            model: r.thermal.summary.split_ppm_variation,
            unit: "ppm",
            tolerance: Tolerance::Relative { target: 6.0, rel: 0.25 },
            how: "modal analysis of the device every 5 K".into(),
            quick: false,
        },
        Row {
            key: "q_variation_pct",
            kind: Kind::Calibrated,
            source: "q_tc_ppm_per_K fitted to the paper's 2.2 %",
            figure: "Q variation over −40…100 °C (Fig. 6)",
            paper: "2.2",
            model: r.thermal.summary.q_variation_pct,
            unit: "%",
            tolerance: Tolerance::Relative { target: 2.2, rel: 0.5 / 2.2 },
            how: "modal damping of the device every 5 K".into(),
            quick: false,
        },
        Row {
            key: "split_ppm_max_servo_on",
            kind: Kind::Predicted,
            source: "the mode-matching servo (beyond the paper) against Fig. 6's split curve",
            figure: "split through a −40 → +85 °C ramp with the servo",
            paper: "— (the paper tuned by hand)",
            model: r.ramps.on.split_ppm_max,
            unit: "ppm",
            tolerance: Tolerance::Below(0.1),
            how: format!(
                "closed loop through the ramp over {:.0} s (fixed gain: {:.2} ppm)",
                r.ramps.duration_s, r.ramps.off.split_ppm_max
            ),
            quick: q,
        },
    ]
}
