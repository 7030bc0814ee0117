//! Absolute transmission between 50 Ω ports, as a network analyzer measures the device
//! (the paper's Fig. 4 before normalization), and the insertion loss that follows from it.
//!
//! # The two-port
//! Port 1 is the drive pair (through `u_in`), port 2 the pickoff pair (through `u_out`) or the
//! differential sense readout (through `s_out`). Each port is the BVD circuit: the motional
//! branch of the resonator, the static capacitance `C₀` of the pair to ground and the
//! feedthrough capacitance `C_f` between the ports (see [`params`](crate::params)). With
//! `D(ω) = K_g − ω² M + jω C` and the port vectors `b = η_d u_in` and `c` (`η_d u_out` or
//! `η_s s_out`), the short-circuit admittances are
//!
//! ```text
//! Y₁₁ = jω bᵀ D⁻¹ b + jω (C₀ + C_fp + C_fs),   Y₂₂ = jω cᵀ D⁻¹ c + jω (C₀ + C_f),
//! Y_t = −Y₂₁ = jω cᵀ D⁻¹ b + jω C_f
//! ```
//!
//! (`Y_t` the current delivered into a grounded port 2 per volt on port 1: the closed loop's
//! pickoff or sense admittance), and between ports terminated in `Z₀ = 50 Ω`, taking the
//! device as reciprocal (`Y₁₂ = Y₂₁`),
//!
//! ```text
//! S₂₁ = 2 Z₀ Y_t / ((1 + Z₀ Y₁₁)(1 + Z₀ Y₂₂) − Z₀² Y_t²) .
//! ```
//!
//! For a single series motional branch (`Y₁₁ = Y₂₂ = Y_t = 1/R_m` at resonance, no
//! capacitances) this is the familiar `S₂₁ = 2 Z₀ / (2 Z₀ + R_m)`: −21.5 dB for the simulated
//! 1082 Ω, −22.9 dB for 1300 Ω (the paper reads ~1300 Ω from its −23 dB). The tuning feedback
//! enters as its stiffness in `K_g`; the feedback loop's return through `C_fp` (a closed-loop
//! effect of the electronics, `1/(1 − ε)`) is not part of the device's two-port. The
//! insertion loss is `IL = −20 log₁₀ |S₂₁|` at the drive resonance.

use crate::device::{DeviceModel, Setting};
use crate::error::GyroError;
use faer::c64;

/// Reference impedance of the network analyzer's ports (Ω).
pub const Z0: f64 = 50.0;

/// `S₂₁` from port 1 (drive pair) to the pickoff and to the sense port at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transmission {
    /// Frequency (Hz).
    pub f_hz: f64,
    /// Drive to pickoff.
    pub drive: c64,
    /// Drive to sense (zero rate).
    pub sense: c64,
}

impl Transmission {
    /// `20 log₁₀ |S₂₁|` of the drive transmission (dB).
    pub fn drive_db(&self) -> f64 {
        db(self.drive.norm())
    }

    /// `20 log₁₀ |S₂₁|` of the sense transmission (dB).
    pub fn sense_db(&self) -> f64 {
        db(self.sense.norm())
    }
}

/// `20 log₁₀ x`, floored at −600 dB for zero.
pub fn db(x: f64) -> f64 {
    20.0 * x.max(1e-30).log10()
}

fn dot_c(a: &[f64], x: &[c64]) -> c64 {
    a.iter()
        .zip(x)
        .fold(c64::new(0.0, 0.0), |acc, (p, q)| acc + *q * *p)
}

/// The two-port `S₂₁` of the module docs between `Z₀` ports.
pub fn s21(y11: c64, y22: c64, yt: c64) -> c64 {
    let one = c64::new(1.0, 0.0);
    let num = yt * (2.0 * Z0);
    let den = (one + y11 * Z0) * (one + y22 * Z0) - yt * yt * (Z0 * Z0);
    num / den
}

/// The transmission of `model` at `setting` (no rate) at `f_hz`.
pub fn transmission(
    model: &DeviceModel,
    setting: &Setting,
    f_hz: f64,
) -> Result<Transmission, GyroError> {
    let r = model.resonator(setting)?;
    let ports = model.ports();
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let jw = c64::new(0.0, w);
    let cplx = |v: &[f64]| -> Vec<c64> { v.iter().map(|&x| c64::new(x, 0.0)).collect() };
    let u_in = model.drive_pair().virtual_electrode(setting.alpha_in);
    let b: Vec<f64> = u_in.iter().map(|x| model.eta_d() * x).collect();
    let x_b = r.solve(w, 0.0, &cplx(&b))?;
    let x_d = r.solve(w, 0.0, &cplx(&r.pickoff))?;
    let x_s = r.solve(w, 0.0, &cplx(&r.sense))?;
    let (c0, cfp, cfs) = (
        ports.static_capacitance,
        ports.feedthrough_pickoff,
        ports.feedthrough_sense,
    );
    let y11 = jw * (dot_c(&b, &x_b) + c64::new(c0 + cfp + cfs, 0.0));
    let y22_d = jw * (dot_c(&r.pickoff, &x_d) + c64::new(c0 + cfp, 0.0));
    let y22_s = jw * (dot_c(&r.sense, &x_s) + c64::new(c0 + cfs, 0.0));
    let yt_d = jw * (dot_c(&r.pickoff, &x_b) + c64::new(cfp, 0.0));
    let yt_s = jw * (dot_c(&r.sense, &x_b) + c64::new(cfs, 0.0));
    Ok(Transmission {
        f_hz,
        drive: s21(y11, y22_d, yt_d),
        sense: s21(y11, y22_s, yt_s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::Gyroscope;
    use crate::params::{DeviceParams, T_REF};

    /// A series branch of `R` between the ports: `2 Z₀/(2 Z₀ + R)`.
    #[test]
    fn series_branch_is_the_textbook_formula() {
        for r in [1082.0, 1300.0, 50.0] {
            let y = c64::new(1.0 / r, 0.0);
            let s = s21(y, y, y);
            assert!((s.re - 2.0 * Z0 / (2.0 * Z0 + r)).abs() < 1e-15 && s.im.abs() < 1e-15);
        }
    }

    /// On the eigenmode without capacitances the drive port is one series branch: at the
    /// drive resonance `|S₂₁| = 2 Z₀/(2 Z₀ + R_m)` to the rounding of the resonance search.
    #[test]
    fn ideal_eigenmode_peak_is_the_series_branch() {
        let p = DeviceParams::ideal();
        let g = Gyroscope::new(p).unwrap();
        let model = g.model(T_REF).unwrap();
        let cal = crate::calibrate::calibrate(&model).unwrap();
        let s = Setting {
            tuning_gain: 0.0,
            ..cal.setting
        };
        let f = cal.fabricated_hz[0];
        let t = transmission(&model, &s, f).unwrap();
        let expect = 2.0 * Z0 / (2.0 * Z0 + p.motional_resistance);
        // At the natural frequency the admittance is real to O(1/Q²).
        assert!(
            (t.drive.norm() / expect - 1.0).abs() < 1e-6,
            "{}",
            t.drive.norm()
        );
        // Far from resonance the feedthrough sets the floor: 2 Z₀ ω C_f (C₀ negligible).
        let q = DeviceParams {
            feedthrough_pickoff: 1e-12,
            ..p
        };
        let model = Gyroscope::new(q).unwrap().model(T_REF).unwrap();
        let far = transmission(&model, &s, 0.5 * f).unwrap();
        let floor = 2.0 * Z0 * std::f64::consts::PI * f * 1e-12;
        let motional = transmission(
            &Gyroscope::new(p).unwrap().model(T_REF).unwrap(),
            &s,
            0.5 * f,
        )
        .unwrap();
        // The motional tail adds ~2 % in phase (below resonance it is capacitive too).
        assert!(far.drive.norm() > 30.0 * motional.drive.norm());
        assert!(
            (far.drive.norm() / floor - 1.0).abs() < 0.05,
            "{}",
            far.drive.norm() / floor
        );
    }
}
