//! Conventional operation: the device on its physical electrode axes (`α_in = α_out = 1`)
//! with the tuning gain that minimizes the split for that feedback direction (see
//! "Conventional operation" in the [module docs](super) for the equation).

use crate::calibrate::{calibrate, calibration_at, Calibration, Resolution};
use crate::device::{DeviceModel, Setting};
use crate::error::GyroError;
use solver::modal::Modes;

/// The conventional calibration of `model`: `α_in = α_out = 1`, the tuning gain
/// `x*/k_ref` of the module docs rounded and clipped by `r`
/// ([`Resolution::tuning_gain`]); `r.alpha` does not apply (no coefficients are set).
pub fn calibrate_conventional(
    model: &DeviceModel,
    r: &Resolution,
) -> Result<Calibration, GyroError> {
    r.validate()?;
    // The gyroscopic pair (drive, sense) exactly as eigenmode operation identifies it.
    let pair = calibrate(model)?;
    let (d, s) = (pair.drive_mode, pair.sense_mode);
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let shapes = modes.shapes();
    let u_in = model.drive_pair().virtual_electrode(1.0);
    let u_out = model.pickoff_pair().virtual_electrode(1.0);
    let proj = |u: &[f64], j: usize| -> f64 { (0..u.len()).map(|i| shapes[(i, j)] * u[i]).sum() };
    let (pd, ps) = (proj(&u_in, d), proj(&u_in, s));
    let (qd, qs) = (proj(&u_out, d), proj(&u_out, s));
    let a = pd * qd - ps * qs;
    let b = pd * qs * ps * qd;
    let den = a * a + 4.0 * b;
    let lam = modes.eigenvalues();
    let x = a * (lam[d] - lam[s]) / den;
    if !(den > 0.0 && x.is_finite()) {
        return Err(GyroError::Unreachable { pair: "pickoff" });
    }
    let setting = Setting {
        alpha_in: 1.0,
        alpha_out: 1.0,
        tuning_gain: r.tuning_gain(x / model.k_ref()),
    };
    calibration_at(model, &modes, (d, s), setting)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DeviceParams, Gyroscope};

    fn split_after_ppm(cal: &Calibration, f0: f64) -> f64 {
        (cal.tuned_hz[1] - cal.tuned_hz[0]).abs() / f0 * 1e6
    }

    /// For the 2-DOF device the residual split is the fabricated one times |sin 2ψ|, and
    /// the closed-form gain is a minimum: detuning it either way widens the split.
    #[test]
    fn conventional_tuning_leaves_the_misalignment_split() {
        for psi in [0.0, 5.0, 10.0, 30.0] {
            let p = DeviceParams {
                misalignment_deg: psi,
                ..Default::default()
            };
            let g = Gyroscope::new(p).unwrap();
            let model = g.model_at_reference().unwrap();
            let cal = calibrate_conventional(&model, &Resolution::EXACT).unwrap();
            assert_eq!((cal.setting.alpha_in, cal.setting.alpha_out), (1.0, 1.0));
            let split = split_after_ppm(&cal, p.f0);
            let fab = (cal.fabricated_hz[1] - cal.fabricated_hz[0]).abs() / p.f0 * 1e6;
            let expect = fab * (2.0 * psi.to_radians()).sin().abs();
            // First order in the split (≈ 1e-4 relative), and rounding for ψ = 0.
            assert!(
                (split - expect).abs() < 1e-3 * fab.max(1.0),
                "ψ {psi}: {split} vs {expect}"
            );
            let modes = Modes::new(model.mass(), model.stiffness()).unwrap();
            for dg in [-1e-6, 1e-6] {
                let off = Setting {
                    tuning_gain: cal.setting.tuning_gain + dg,
                    ..cal.setting
                };
                let c =
                    calibration_at(&model, &modes, (cal.drive_mode, cal.sense_mode), off).unwrap();
                assert!(split_after_ppm(&c, p.f0) > split, "ψ {psi}, dg {dg}");
            }
        }
    }
}
