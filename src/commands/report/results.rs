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
    /// At least this.
    AtLeast(f64),
    /// Below this (in magnitude).
    Below(f64),
}

impl Tolerance {
    /// Whether `v` satisfies it (false for a non-finite `v`).
    pub fn holds(&self, v: f64) -> bool {
        v.is_finite()
            && match *self {
                Tolerance::Relative { target, rel } => (v - target).abs() <= rel * target.abs(),
                Tolerance::AtLeast(x) => v >= x,
                Tolerance::Below(x) => v.abs() < x,
            }
    }

    pub fn describe(&self) -> String {
        match *self {
            Tolerance::Relative { target, rel } => format!("{target} ± {} %", rel * 100.0),
            Tolerance::AtLeast(x) => format!("≥ {x}"),
            Tolerance::Below(x) => format!("< {x}"),
        }
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone)]
pub struct Row {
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
            figure: "quadrature reduction by eigenmode operation",
            paper: "≈ 35",
            model: d.quadrature_reduction_db,
            unit: "dB",
            tolerance: Tolerance::AtLeast(35.0),
            how: "analysis: zero-rate output at α = 1 over that at the closed-form α (exact coefficients; the study lists finite resolutions)".into(),
            quick: false,
        },
        Row {
            key: "split_as_fabricated_ppm",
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
            figure: "temperature coefficient of frequency",
            paper: "−12",
            model: d.tcf_ppm_per_k,
            unit: "ppm/K",
            tolerance: Tolerance::Relative { target: -12.0, rel: 0.01 },
            how: format!(
                "analysis: drive-mode frequency at T ± 10 K (least-squares slope over −40…100 °C: {:.3}; 1 % is ours, DESIGN states −12 exactly)",
                r.thermal.tcf_fit_ppm_per_k
            ),
            quick: false,
        },
        Row {
            key: "motional_resistance_ohm",
            figure: "motional resistance",
            paper: "1082 simulated (≈ 1300 measured)",
            model: d.motional_resistance_ohm,
            unit: "Ω",
            tolerance: Tolerance::Relative { target: 1082.0, rel: 0.01 },
            how: "analysis: 1/|Y_d| of the drive port at the calibrated drive resonance (1 % is ours: against the paper's simulated value)".into(),
            quick: false,
        },
    ]
}
