//! The per-device figures by name: the scalar figures of `eigengyro analyze --json` (its
//! keys; the two-element `eigenfrequencies_hz` as `eigenfrequency_1_hz` and
//! `eigenfrequency_2_hz`) and the two noise figures of a noisy run.

use crate::analysis::Figures;

/// ARW and bias instability read from a device's noisy run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseFigures {
    /// Angle random walk (deg/√h).
    pub arw_deg_per_rt_h: f64,
    /// Bias instability (deg/h).
    pub bias_instability_deg_per_h: f64,
}

/// Where a figure's value comes from.
#[derive(Debug, Clone, Copy)]
pub enum Source {
    /// The analysis ([`Figures`]).
    Analysis(fn(&Figures) -> f64),
    /// The noisy run ([`NoiseFigures`]; only with `noise_seconds > 0`).
    Noise(fn(&NoiseFigures) -> f64),
}

/// One figure.
#[derive(Debug, Clone, Copy)]
pub struct Figure {
    /// Its name (the `analyze --json` key, a criterion's key, a `devices.csv` column).
    pub key: &'static str,
    /// Unit, for plots (`""` for dimensionless).
    pub unit: &'static str,
    /// How to read it.
    pub source: Source,
}

impl Figure {
    /// Whether the figure needs a noisy run.
    pub fn needs_noise(&self) -> bool {
        matches!(self.source, Source::Noise(_))
    }
}

macro_rules! analysis {
    ($key:literal, $unit:literal, |$f:ident| $e:expr) => {
        Figure {
            key: $key,
            unit: $unit,
            source: Source::Analysis(|$f| $e),
        }
    };
}

/// Every figure, in the order of the `analyze --json` keys, then the noise figures.
pub const FIGURES: &[Figure] = &[
    analysis!("eigenfrequency_1_hz", "Hz", |f| f.eigenfrequencies_hz[0]),
    analysis!("eigenfrequency_2_hz", "Hz", |f| f.eigenfrequencies_hz[1]),
    analysis!("eigen_axis_deg", "deg", |f| f.eigen_axis_deg),
    analysis!("split_ppm", "ppm", |f| f.split_ppm),
    analysis!("best_alpha_in", "", |f| f.best_alpha_in),
    analysis!("best_alpha_out", "", |f| f.best_alpha_out),
    analysis!("tuning_gain_for_match", "", |f| f.tuning_gain_for_match),
    analysis!("split_after_tuning_ppm", "ppm", |f| f
        .split_after_tuning_ppm),
    analysis!("quadrature_reduction_db", "dB", |f| f
        .quadrature_reduction_db),
    analysis!("scale_factor_nA_per_dps", "nA/(deg/s)", |f| f
        .scale_factor_na_per_dps),
    analysis!("bandwidth_hz", "Hz", |f| f.bandwidth_hz),
    analysis!("scale_factor_fabricated_nA_per_dps", "nA/(deg/s)", |f| {
        f.scale_factor_fabricated_na_per_dps
    }),
    analysis!("mechanical_bandwidth_hz", "Hz", |f| f
        .mechanical_bandwidth_hz),
    analysis!("motional_resistance_ohm", "Ohm", |f| f
        .motional_resistance_ohm),
    analysis!("tcf_ppm_per_K", "ppm/K", |f| f.tcf_ppm_per_k),
    analysis!("in_phase_error_dps", "deg/s", |f| f.in_phase_error_dps),
    analysis!("quadrature_error_dps", "deg/s", |f| f.quadrature_error_dps),
    analysis!("quadrature_reduction_exact_db", "dB", |f| f
        .quadrature_reduction_exact_db),
    analysis!("quadrature_reduction_applied_db", "dB", |f| f
        .quadrature_reduction_applied_db),
    analysis!("drive_s21_peak_db", "dB", |f| f.drive_s21_peak_db),
    analysis!("kinetic_energy_nJ", "nJ", |f| f.kinetic_energy * 1e9),
    Figure {
        key: "arw_deg_per_rt_h",
        unit: "deg/sqrt(h)",
        source: Source::Noise(|n| n.arw_deg_per_rt_h),
    },
    Figure {
        key: "bias_instability_deg_per_h",
        unit: "deg/h",
        source: Source::Noise(|n| n.bias_instability_deg_per_h),
    },
];

/// The scalar `analyze --json` entries of `f` by key, in order (the two eigenfrequencies
/// excluded: `analyze --json` gives them as one array, `eigenfrequencies_hz`).
pub fn analysis_entries(f: &Figures) -> impl Iterator<Item = (&'static str, f64)> + '_ {
    FIGURES.iter().filter_map(move |fig| match fig.source {
        Source::Analysis(get) if !fig.key.starts_with("eigenfrequency_") => Some((fig.key, get(f))),
        _ => None,
    })
}

/// The figure named `key`.
pub fn figure(key: &str) -> Option<&'static Figure> {
    FIGURES.iter().find(|f| f.key == key)
}

/// Every figure name, comma-separated (for messages).
pub fn known() -> String {
    FIGURES.iter().map(|f| f.key).collect::<Vec<_>>().join(", ")
}
