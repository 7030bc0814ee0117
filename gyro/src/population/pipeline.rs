//! One device of a population: draw, calibrate, analyze, optionally run noisy, judge (the
//! steps of the [module docs](super)).

use super::conventional::calibrate_conventional;
use super::figures::{Figure, NoiseFigures, Source};
use super::spec::{Operation, Spec};
use super::stream::device_rng;
use crate::analysis::analyze_calibrated;
use crate::calibrate::{calibrate_for, Calibration};
use crate::closed_loop::{Fidelity, Gyro};
use crate::config::Config;
use crate::device::Gyroscope;
use crate::error::GyroError;
use crate::zero_rate;
use rand::RngCore;
use solver::allan::{units, AllanError};

/// Why a device has no figures.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeviceError {
    /// The drawn parameters, the calibration, the analysis or the noisy run failed.
    #[error(transparent)]
    Gyro(#[from] GyroError),
    /// The Allan deviation of the noisy run could not be read.
    #[error("Allan fit of the noisy run: {0}")]
    Allan(#[from] AllanError),
}

/// One evaluated device.
#[derive(Debug, Clone, PartialEq)]
pub struct Device {
    /// Its index in the study.
    pub index: u64,
    /// The drawn values, in the order of the spec's parameters.
    pub parameters: Vec<f64>,
    /// The figures in the order of [`Spec::figures`], or why there are none.
    pub outcome: Result<Vec<f64>, DeviceError>,
}

impl Device {
    /// Each criterion's verdict, in the spec's order (all false for a failed device).
    pub fn passed(&self, spec: &Spec) -> Vec<bool> {
        let figures = spec.figures();
        spec.criteria
            .iter()
            .map(|c| match &self.outcome {
                Ok(values) => figures
                    .iter()
                    .position(|f| f.key == c.figure.key)
                    .is_some_and(|k| c.passes(values[k])),
                Err(_) => false,
            })
            .collect()
    }
}

/// The noise seed of device `index`: the first value of its stream after the parameters,
/// shifted to 53 bits (the largest seed the noise sources take).
fn noise_seed(rng: &mut impl RngCore) -> u64 {
    rng.next_u64() >> 11
}

/// Evaluate device `index` of `spec` (any index: the result depends on `(seed, index)` and
/// the spec alone).
pub fn evaluate(spec: &Spec, index: u64) -> Device {
    let mut rng = device_rng(spec.seed, index);
    let parameters: Vec<f64> = spec
        .parameters
        .iter()
        .map(|p| p.distribution.sample(&mut rng))
        .collect();
    let seed = noise_seed(&mut rng);
    let outcome = figures(spec, &parameters, seed);
    Device {
        index,
        parameters,
        outcome,
    }
}

/// The configuration of a device with the drawn `values`.
pub fn device_config(spec: &Spec, values: &[f64]) -> Result<Config, GyroError> {
    let mut config = Config::default();
    for (p, &v) in spec.parameters.iter().zip(values) {
        config.set(p.parameter.name, v)?;
    }
    config.validate()?;
    Ok(config)
}

fn figures(spec: &Spec, values: &[f64], noise_seed: u64) -> Result<Vec<f64>, DeviceError> {
    let config = device_config(spec, values)?;
    let gyro = Gyroscope::new(*config.device())?;
    let conditions = config.conditions();
    let model = gyro.model(conditions.temperature)?;
    let resolution = config.electronics().resolution();
    let cal = match spec.operation {
        Operation::Eigenmode => calibrate_for(&model, &resolution)?,
        Operation::Conventional => calibrate_conventional(&model, &resolution)?,
    };
    let analysis = analyze_calibrated(&gyro, &model, &cal, &conditions)?;
    let noise = if spec.noise_seconds > 0.0 {
        Some(noisy_run(spec, &config, &cal, noise_seed)?)
    } else {
        None
    };
    Ok(spec
        .figures()
        .iter()
        .map(|f: &&Figure| match (f.source, &noise) {
            (Source::Analysis(get), _) => get(&analysis),
            (Source::Noise(get), Some(n)) => get(n),
            (Source::Noise(_), None) => f64::NAN,
        })
        .collect())
}

/// The noisy zero-rate run of a device at its calibration: envelope fidelity, every noise
/// source on at its configured level, seeded with `seed`. Eigenmode operation lets the
/// closed loop calibrate itself (`auto_align`, the same [`calibrate_for`] as the analysis);
/// conventional operation sets `α_in = α_out = 1` exactly (no coefficient quantization: the
/// physical electrodes) and the conventional tuning gain as inputs.
fn noisy_run(
    spec: &Spec,
    config: &Config,
    cal: &Calibration,
    seed: u64,
) -> Result<NoiseFigures, DeviceError> {
    let mut gc = config.gyro.clone();
    gc.fidelity = Fidelity::Envelope;
    gc.noise.enabled = true;
    gc.noise.seed = seed;
    let mut inputs = config.inputs;
    inputs.rate = 0.0;
    match spec.operation {
        Operation::Eigenmode => gc.electronics.auto_align = true,
        Operation::Conventional => {
            gc.electronics.auto_align = false;
            gc.electronics.alpha_resolution = 0.0;
            inputs.alpha_in = cal.setting.alpha_in;
            inputs.alpha_out = cal.setting.alpha_out;
            inputs.tuning_gain = cal.setting.tuning_gain;
        }
    }
    let mut g = Gyro::new(gc, inputs)?;
    let rate = zero_rate::rate_series(&mut g, spec.noise_seconds, |_| {})?;
    let fit = zero_rate::fit(&zero_rate::adev(&rate)?)?;
    Ok(NoiseFigures {
        arw_deg_per_rt_h: units::arw_rad_per_rts_to_deg_per_rth(fit.arw),
        bias_instability_deg_per_h: units::rad_per_s_to_deg_per_h(fit.bias_instability),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::analyze;
    use crate::population::figures::FIGURES;

    fn spec(text: &str) -> Spec {
        Spec::parse(text).unwrap()
    }

    fn value(spec: &Spec, d: &Device, key: &str) -> f64 {
        let k = spec.figures().iter().position(|f| f.key == key).unwrap();
        d.outcome.as_ref().unwrap()[k]
    }

    /// With nothing drawn the device is the default one, and its figures are `analyze`'s,
    /// bit for bit (the default interface applies the closed-form gain as it is).
    #[test]
    fn the_default_device_reports_the_analysis_figures() {
        let s = spec("devices = 1\n");
        let d = evaluate(&s, 0);
        let c = Config::default();
        let f = analyze(&Gyroscope::new(*c.device()).unwrap(), &c.conditions()).unwrap();
        let got = d.outcome.unwrap();
        for (fig, v) in FIGURES.iter().zip(&got) {
            let Source::Analysis(get) = fig.source else {
                unreachable!("no noise figures without noise_seconds")
            };
            assert_eq!(v.to_bits(), get(&f).to_bits(), "{}", fig.key);
        }
    }

    /// At a 10° misalignment eigenmode operation matches the modes; conventional operation
    /// cannot (≈ 107 ppm · sin 20° = 37 ppm remain) and has no quadrature reduction.
    #[test]
    fn conventional_operation_leaves_the_split_of_a_misaligned_device() {
        // Exact coefficients (the default grid of 1/200 leaves its own 0.03 ppm).
        let text = "devices = 1\n[parameters]\nmisalignment_deg = 10\nalpha_resolution = 0\n";
        let e = spec(text);
        let c = spec(&format!("operation = \"conventional\"\n{text}"));
        let (de, dc) = (evaluate(&e, 0), evaluate(&c, 0));
        let split_e = value(&e, &de, "split_after_tuning_ppm");
        let split_c = value(&c, &dc, "split_after_tuning_ppm");
        assert!(split_e < 1e-3, "eigenmode {split_e}");
        assert!(
            split_c > 1.0 && (split_c - 36.6).abs() < 0.5,
            "conventional {split_c}"
        );
        assert_eq!(value(&c, &dc, "quadrature_reduction_db"), 0.0);
        assert_eq!(value(&c, &dc, "best_alpha_in"), 1.0);
        assert!(value(&e, &de, "quadrature_reduction_db") > 100.0);
    }

    /// A drawn device whose parameters are invalid is a failure with the typed error, not a
    /// panic; its neighbours are unaffected.
    #[test]
    fn invalid_draws_fail_with_their_reason() {
        let s = spec(
            "devices = 40\nseed = 3\n[parameters]\nquality_factor = { normal = [10.0, 20.0] }\n",
        );
        let devices: Vec<Device> = (0..40).map(|i| evaluate(&s, i)).collect();
        let negative: Vec<&Device> = devices.iter().filter(|d| d.parameters[0] <= 0.0).collect();
        assert!(!negative.is_empty(), "some drawn Q <= 0");
        assert!(
            devices.iter().any(|d| d.outcome.is_ok()),
            "some devices work"
        );
        for d in negative {
            let e = d.outcome.as_ref().unwrap_err();
            assert!(
                matches!(e, DeviceError::Gyro(GyroError::OutOfRange { name, .. }) if *name == "quality_factor"),
                "{e}"
            );
            assert!(e.to_string().contains("quality_factor"), "{e}");
            assert!(d.passed(&s).iter().all(|p| !p));
        }
    }

    /// Any device recomputed alone equals itself in a sequence.
    #[test]
    fn a_device_depends_on_seed_and_index_alone() {
        let s = spec("devices = 5\nseed = 9\n[parameters]\nsplit_ppm = { normal = [107.0, 40.0] }\nmisalignment_deg = { uniform = [0, 45] }\n");
        let all: Vec<Device> = (0..5).map(|i| evaluate(&s, i)).collect();
        assert_eq!(evaluate(&s, 3), all[3]);
        assert_ne!(all[0].parameters, all[1].parameters);
    }

    /// Quantized and clipped tuning: a coarse gain step leaves a split, and a limit below
    /// the needed gain pins the gain at the limit.
    #[test]
    fn the_tuning_resolution_and_limit_apply() {
        // Exact coefficients and gain but for the step or the limit under test.
        let base = "devices = 1\n[parameters]\nmisalignment_deg = 0\nalpha_resolution = 0\n";
        let exact_gain = "tuning_gain_resolution = 0\n";
        let exact = spec(&format!("{base}{exact_gain}"));
        let coarse = spec(&format!("{base}tuning_gain_resolution = 1e-4\n"));
        let limited = spec(&format!("{base}{exact_gain}tuning_gain_limit = 1e-4\n"));
        let g = |s: &Spec| value(s, &evaluate(s, 0), "tuning_gain_for_match");
        let split = |s: &Spec| value(s, &evaluate(s, 0), "split_after_tuning_ppm");
        // Default device: g = −2ρ ≈ −2.14e-4.
        assert!((g(&exact) + 2.14e-4).abs() < 1e-6, "{}", g(&exact));
        assert_eq!(g(&coarse), -2e-4);
        assert_eq!(g(&limited), -1e-4);
        assert!(split(&exact) < 1e-3);
        // Each 1e-4 of gain is ≈ 50 ppm of split.
        assert!((split(&coarse) - 7.0).abs() < 1.0, "{}", split(&coarse));
        assert!((split(&limited) - 57.0).abs() < 1.0, "{}", split(&limited));
    }

    /// A short noisy run adds ARW and bias instability of the default device's order.
    #[test]
    fn a_noisy_run_reads_arw_and_bias_instability() {
        let s = spec("devices = 1\nnoise_seconds = 10\n");
        let d = evaluate(&s, 0);
        let arw = value(&s, &d, "arw_deg_per_rt_h");
        let bi = value(&s, &d, "bias_instability_deg_per_h");
        // The defaults give 0.9 deg/√h (the report reads it from an hour); ten seconds
        // read it to ~10 %: 30 % is a wide margin, a factor off would not pass.
        assert!((arw / 0.9 - 1.0).abs() < 0.3, "arw {arw}");
        assert!(bi.is_finite() && bi >= 0.0, "bi {bi}");
    }
}
