//! The closed loop's outputs at the current time ([`Gyro::outputs`]): the estimates from the
//! state, and the currents from the mechanical phasors at the device matrices in use.

use super::gyro::Gyro;
use super::io::{Fidelity, Outputs};
use super::model::{envelope_velocity, NoiseTerms, C};
use crate::electronics::{idx, nco_sin_cos, Loop};
use std::f64::consts::TAU;

impl Gyro {
    /// The outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        let y = &self.state;
        let sf = self.cal.scale_factor;
        // The setting in use, formed once: the cache's check and the output both need it.
        let setting = self.applied();
        let (id_i, id_q) = (y[idx::DRIVE], y[idx::DRIVE + 1]);
        let (is_i, is_q) = (y[idx::SENSE], y[idx::SENSE + 1]);
        // No overflow or underflow at the scale of a current (hypot's guard is not needed).
        let amp = (id_i * id_i + id_q * id_q).sqrt();
        // The fast step computed it for its bound, at the drive pair it left.
        let theta = self.fast.theta_memo().unwrap_or_else(|| Loop::theta(y));
        debug_assert_eq!(theta.to_bits(), Loop::theta(y).to_bits());
        let mut out = Outputs {
            rate_estimate: (is_i - self.cal.bias_current) / sf,
            quadrature_estimate: is_q / sf,
            rate_estimate_mean: (self.step_mean[0] - self.cal.bias_current) / sf,
            i_drive_amplitude: amp,
            i_sense_inphase: is_i,
            i_sense_quadrature: is_q,
            pll_locked: theta.abs() < 0.1 && amp > 0.5 * self.cal.drive_amplitude,
            servo_state: self.servo.gain,
            servo_tuning_gain: setting.tuning_gain,
            servo_error: self.servo.error / sf,
            ..Outputs::default()
        };
        let owned;
        let cache = match &self.mech_cache {
            // `mech_cache_holds(&self.inputs)` with the setting above.
            Some(c) if c.temperature == self.inputs.temperature && c.setting == setting => c,
            _ => match self.mech_for(&self.inputs) {
                Ok(c) => {
                    owned = c;
                    &owned
                }
                Err(_) => return out,
            },
        };
        if self.varying_mech().is_err() {
            return out;
        }
        let mech = &cache.mech;
        let noise = match self.bank() {
            Some(b) => NoiseTerms::new(&cache.force_l, &b.held(), sf),
            None => NoiseTerms::default(),
        };
        let omega = self.electronics.omega_at(y, theta);
        out.drive_frequency = omega / TAU;
        out.frequency_split = cache.split_hz;
        match self.config.fidelity {
            Fidelity::Envelope => {
                let pc = match self.cal.servo {
                    Some(_) => pilot_cos(self.servo.phase),
                    None => 0.0,
                };
                let (vel, _) = envelope_velocity(mech, &self.inputs, omega, y, noise.force, pc);
                let (s, c) = nco_sin_cos(self.phase_anchor);
                let rot = C::new(c, s);
                let vd = (self.inputs.drive_voltage, self.d_inputs.drive_voltage);
                let (id, is) = mech.envelope_currents(vel, omega, vd.0, vd.1);
                out.i_drive = (id * rot).re;
                out.i_sense = ((is + noise.current) * rot).re;
            }
            Fidelity::Carrier => {
                let v = [y[idx::MECH + 2], y[idx::MECH + 3]];
                let (sp, cp) = nco_sin_cos(self.phase_anchor);
                let n = noise.current;
                // The drive pair's voltage rate and the currents with their feedthrough, as
                // in the carrier right-hand side.
                let dv = self.d_inputs.drive_voltage * cp - self.inputs.drive_voltage * omega * sp;
                let id = (mech.cd[0] * v[0] + mech.cd[1] * v[1] + mech.cfp * dv) * mech.loop_gain;
                out.i_drive = id;
                out.i_sense = mech.cs[0] * v[0]
                    + mech.cs[1] * v[1]
                    + mech.cfs * (dv + mech.k_fb * id)
                    + (n.re * cp - n.im * sp);
            }
        }
        out
    }
}

/// `cos` of the servo pilot's phase, out of line: inlined, the compiler computed it on every
/// call, with or without the servo, and then chose 0 without it.
#[inline(never)]
fn pilot_cos(phase: f64) -> f64 {
    phase.cos()
}
