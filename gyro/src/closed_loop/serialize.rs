//! Saving and restoring a [`Gyro`] ([`Gyro::serialize`], [`Gyro::deserialize`]): every field a
//! continuation depends on, in the byte format of [`serial`](crate::serial).

use super::fast::{Dwell, FastPath, Key};
use super::gyro::{Calibrated, Gyro, NoiseSlot, ServoState};
use super::io::{Fidelity, GyroConfig, Input, Inputs, RTOL_RANGE};
use super::model::{state_dim, CARRIER_DIM, ENVELOPE_DIM};
use super::work::Work;
use crate::device::{Gyroscope, Setting};
use crate::electronics::{Electronics, PllGains};
use crate::error::{GyroError, StateFault};
use crate::noise_model::{NoiseBank, NoiseConfig};
use crate::params::DeviceParams;
use crate::serial::{bad, Reader, Writer};
use crate::servo::{ModeMatching, ServoConfig, ServoDesign};
use solver::ode::exponential::{ExponentialEuler, ExponentialStats, Operator};
use solver::ode::{Dop853, Integrator, Options, StepMemory, Tolerance};

impl Gyro {
    /// The whole state as bytes (for `fmi2SerializeFMUstate`): configuration, calibration,
    /// inputs and their derivatives, time, NCO phase anchor, state vector, the adaptive
    /// integrator's step-size memory and tolerances, and the exponential propagator's
    /// operator, `φ`s and counters, the fast path's run of eligible intervals — everything a continuation depends on, so continuing a
    /// [`deserialize`](Self::deserialize)d copy is bit-identical. Format: see
    /// `gyro/src/serial.rs` (magic, version, length, little-endian fields, FNV-1a checksum).
    /// Work counters of the adaptive integrator are not saved (they restart at zero).
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = Writer::default();
        let d = &self.config.device;
        w.f64s(&[
            d.f0,
            d.quality_factor,
            d.split_ppm,
            d.misalignment_deg,
            d.q_mismatch_ppm,
            d.cross_damping_ppm,
            d.angular_gain,
            d.effective_mass,
            d.motional_resistance,
            d.sense_coupling_ratio,
            d.electrode_pair_angle_deg,
            d.tcf_ppm_per_k,
            d.tcf2_ppm_per_k2,
            d.split_tc_ppm_per_k,
            d.split_tc2_ppm_per_k2,
            d.q_tc_ppm_per_k,
            d.q_difference_pct,
            d.damping_axis_offset_deg,
            d.static_capacitance,
            d.feedthrough_sense,
            d.feedthrough_pickoff,
        ]);
        let e = &self.config.electronics;
        w.f64s(&[e.pll_bandwidth_hz, e.lpf_cutoff_hz, e.sense_phase_deg]);
        w.u8(u8::from(e.start_locked));
        w.u8(u8::from(e.auto_align));
        w.f64s(&[
            e.alpha_resolution,
            e.tuning_gain_resolution,
            e.tuning_gain_limit,
        ]);
        w.u8(self.config.fidelity.index());
        w.f64(self.config.rtol);
        let nz = &self.config.noise;
        w.u8(u8::from(nz.enabled));
        w.u64(nz.seed);
        w.u8(u8::from(nz.brownian));
        w.f64s(&[
            nz.sense_current_noise,
            nz.bias_instability,
            nz.nco_phase_noise,
            nz.sample_rate_hz,
        ]);
        let sv = &self.config.servo;
        w.u8(sv.mode.index());
        w.f64s(&[sv.pilot_hz, sv.pilot_amplitude, sv.bandwidth_hz]);
        let c = &self.cal;
        w.f64s(&[
            c.setting.alpha_in,
            c.setting.alpha_out,
            c.setting.tuning_gain,
            c.scale_factor,
            c.omega_lock,
            c.omega_center,
            c.gains.kp,
            c.gains.ki,
            c.drive_amplitude,
            c.bias_current,
        ]);
        // The servo's constants when it runs (its mode says whether they follow).
        if let Some(d) = &c.servo {
            w.f64s(&[d.omega_p, d.amplitude, d.ref_phase, d.omega_hp, d.gain]);
        }
        w.f64s(&self.inputs.values());
        w.f64s(&self.d_inputs.values());
        w.f64(self.time);
        w.f64(self.phase_anchor);
        w.f64s(&self.step_mean);
        w.f64s(&[self.servo.gain, self.servo.error, self.servo.phase]);
        w.f64s(&self.state);
        let m = self.integrator.memory();
        w.u8(u8::from(m.h_next.is_some()));
        w.f64(m.h_next.unwrap_or(0.0));
        w.f64(m.h_prev);
        w.f64(m.err_prev);
        let n = state_dim(self.config.fidelity);
        let atol = &self.integrator.options().atol;
        for i in 0..n {
            w.f64(atol.get(i));
        }
        w.u8(u8::from(self.exponential));
        let p = &self.propagator;
        w.f64s(p.atol());
        w.f64(p.rtol());
        w.u32(p.cooldown);
        w.u64(p.stats.exponential_steps);
        w.u64(p.stats.refreshes);
        w.u64(p.stats.fallbacks);
        w.f64(p.operator.h);
        for m in [&p.operator.l, &p.operator.p1, &p.operator.p2] {
            for col in m.iter() {
                w.f64s(col);
            }
        }
        let dw = &self.fast.dwell;
        w.u8(u8::from(dw.key.is_some()));
        let k = dw.key.unwrap_or(Key::NONE);
        w.f64s(&[
            k.temperature,
            k.setting.alpha_in,
            k.setting.alpha_out,
            k.setting.tuning_gain,
            k.drive_voltage,
            k.rate_ref,
            k.h,
        ]);
        w.u32(dw.count);
        if let Some(b) = self.bank() {
            let mut words = Vec::with_capacity(b.state_len());
            b.save(&mut words);
            w.u32(words.len() as u32);
            for x in words {
                w.u64(x);
            }
        }
        w.finish()
    }

    /// Restore a state written by [`serialize`](Self::serialize). A foreign, truncated,
    /// corrupt or other-version buffer, or one whose values are out of their domains, is
    /// [`GyroError::BadState`] (or the parameter error of the value); nothing panics.
    pub fn deserialize(bytes: &[u8]) -> Result<Gyro, GyroError> {
        let mut r = Reader::open(bytes)?;
        let f = |r: &mut Reader<'_>, field: &'static str| r.finite(field);
        let device = DeviceParams {
            f0: f(&mut r, "f0")?,
            quality_factor: f(&mut r, "quality_factor")?,
            split_ppm: f(&mut r, "split_ppm")?,
            misalignment_deg: f(&mut r, "misalignment_deg")?,
            q_mismatch_ppm: f(&mut r, "q_mismatch_ppm")?,
            cross_damping_ppm: f(&mut r, "cross_damping_ppm")?,
            angular_gain: f(&mut r, "angular_gain")?,
            effective_mass: f(&mut r, "effective_mass")?,
            motional_resistance: f(&mut r, "motional_resistance")?,
            sense_coupling_ratio: f(&mut r, "sense_coupling_ratio")?,
            electrode_pair_angle_deg: f(&mut r, "electrode_pair_angle_deg")?,
            tcf_ppm_per_k: f(&mut r, "tcf_ppm_per_k")?,
            tcf2_ppm_per_k2: f(&mut r, "tcf2_ppm_per_K2")?,
            split_tc_ppm_per_k: f(&mut r, "split_tc_ppm_per_K")?,
            split_tc2_ppm_per_k2: f(&mut r, "split_tc2_ppm_per_K2")?,
            q_tc_ppm_per_k: f(&mut r, "q_tc_ppm_per_K")?,
            q_difference_pct: f(&mut r, "q_difference_pct")?,
            damping_axis_offset_deg: f(&mut r, "damping_axis_offset_deg")?,
            static_capacitance: f(&mut r, "static_capacitance")?,
            feedthrough_sense: f(&mut r, "feedthrough_sense")?,
            feedthrough_pickoff: f(&mut r, "feedthrough_pickoff")?,
        };
        let electronics = Electronics {
            pll_bandwidth_hz: f(&mut r, "pll_bandwidth_hz")?,
            lpf_cutoff_hz: f(&mut r, "lpf_cutoff_hz")?,
            sense_phase_deg: f(&mut r, "sense_phase_deg")?,
            start_locked: r.bool("start_locked")?,
            auto_align: r.bool("auto_align")?,
            alpha_resolution: f(&mut r, "alpha_resolution")?,
            tuning_gain_resolution: f(&mut r, "tuning_gain_resolution")?,
            tuning_gain_limit: f(&mut r, "tuning_gain_limit")?,
        };
        let fidelity = Fidelity::from_index(r.index("fidelity", 2)?).unwrap_or_default();
        let rtol = f(&mut r, "rtol")?;
        let noise = NoiseConfig {
            enabled: r.bool("noise")?,
            seed: r.u64("seed")?,
            brownian: r.bool("brownian_noise")?,
            sense_current_noise: f(&mut r, "sense_current_noise")?,
            bias_instability: f(&mut r, "bias_instability")?,
            nco_phase_noise: f(&mut r, "nco_phase_noise")?,
            sample_rate_hz: f(&mut r, "noise_sample_rate")?,
        };
        noise.validate()?;
        let mode = ModeMatching::from_index(r.index("mode_matching", 2)?).unwrap_or_default();
        let servo = ServoConfig {
            mode,
            pilot_hz: f(&mut r, "servo_pilot_hz")?,
            pilot_amplitude: f(&mut r, "servo_pilot_amplitude")?,
            bandwidth_hz: f(&mut r, "servo_bandwidth_hz")?,
        };
        servo.validate()?;
        let config = GyroConfig {
            device,
            electronics,
            fidelity,
            rtol,
            noise,
            servo,
        };
        let gyro = Gyroscope::new(device)?;
        electronics.validate(device.f0)?;
        GyroError::check_range("rtol", rtol, RTOL_RANGE)?;
        let setting = Setting {
            alpha_in: f(&mut r, "alpha_in")?,
            alpha_out: f(&mut r, "alpha_out")?,
            tuning_gain: f(&mut r, "tuning_gain")?,
        };
        let cal = Calibrated {
            setting,
            scale_factor: f(&mut r, "scale_factor")?,
            omega_lock: f(&mut r, "omega_lock")?,
            omega_center: f(&mut r, "omega_center")?,
            gains: PllGains {
                kp: f(&mut r, "kp")?,
                ki: f(&mut r, "ki")?,
            },
            drive_amplitude: f(&mut r, "drive_amplitude")?,
            bias_current: f(&mut r, "bias_current")?,
            servo: if servo.active() {
                Some(ServoDesign {
                    omega_p: f(&mut r, "servo omega_p")?,
                    amplitude: f(&mut r, "servo amplitude")?,
                    ref_phase: f(&mut r, "servo ref_phase")?,
                    omega_hp: f(&mut r, "servo omega_hp")?,
                    gain: f(&mut r, "servo gain")?,
                })
            } else {
                None
            },
        };
        let mut vals = [0.0; 6];
        for (v, which) in vals.iter_mut().zip(Input::ALL) {
            *v = f(&mut r, which.name())?;
        }
        let inputs = Inputs::from_values(vals);
        inputs.validate()?;
        for v in vals.iter_mut() {
            *v = f(&mut r, "input derivative")?;
        }
        let d_inputs = Inputs::from_values(vals);
        let time = f(&mut r, "time")?;
        let phase_anchor = f(&mut r, "phase_anchor")?;
        let step_mean = [f(&mut r, "step mean")?, f(&mut r, "step mean")?];
        let servo_state = ServoState {
            gain: f(&mut r, "servo state")?,
            error: f(&mut r, "servo error")?,
            phase: f(&mut r, "pilot phase")?,
        };
        let mut state = [0.0; CARRIER_DIM];
        for v in state.iter_mut() {
            *v = f(&mut r, "state")?;
        }
        let has_next = r.bool("h_next flag")?;
        let h_next = f(&mut r, "h_next")?;
        let memory = StepMemory {
            h_next: has_next.then_some(h_next),
            h_prev: f(&mut r, "h_prev")?,
            err_prev: f(&mut r, "err_prev")?,
        };
        let n = state_dim(fidelity);
        let mut atol = Vec::with_capacity(n);
        for _ in 0..n {
            atol.push(f(&mut r, "atol")?);
        }
        let at = r.offset();
        let mut integrator = Dop853::new(
            n,
            Options {
                rtol,
                atol: Tolerance::Vector(atol),
                ..Options::default()
            },
        )
        .map_err(|error| {
            let of = "integrator";
            bad(at, StateFault::Tolerances { of, error })
        })?;
        integrator.restore(memory);
        let exponential = r.bool("exponential")?;
        let at = r.offset();
        let mut patol = [0.0; ENVELOPE_DIM];
        for v in patol.iter_mut() {
            *v = f(&mut r, "propagator atol")?;
        }
        let prtol = f(&mut r, "propagator rtol")?;
        let mut propagator = ExponentialEuler::new(patol, prtol).map_err(|error| {
            let of = "propagator";
            bad(at, StateFault::Tolerances { of, error })
        })?;
        propagator.cooldown = r.u32("propagator cooldown")?;
        propagator.stats = ExponentialStats {
            exponential_steps: r.u64("propagator steps")?,
            refreshes: r.u64("propagator refreshes")?,
            fallbacks: r.u64("propagator fallbacks")?,
        };
        let mut operator = Operator::empty();
        operator.h = f(&mut r, "substep")?;
        for m in [&mut operator.l, &mut operator.p1, &mut operator.p2] {
            for col in m.iter_mut() {
                for v in col.iter_mut() {
                    *v = f(&mut r, "propagator matrix")?;
                }
            }
        }
        propagator.operator = operator;
        let has_dwell = r.bool("dwell")?;
        let key = Key {
            temperature: f(&mut r, "dwell temperature")?,
            setting: Setting {
                alpha_in: f(&mut r, "dwell alpha_in")?,
                alpha_out: f(&mut r, "dwell alpha_out")?,
                tuning_gain: f(&mut r, "dwell tuning_gain")?,
            },
            drive_voltage: f(&mut r, "dwell drive_voltage")?,
            rate_ref: f(&mut r, "dwell rate")?,
            h: f(&mut r, "dwell interval")?,
        };
        let mut fast = FastPath::new();
        fast.dwell = Dwell {
            key: has_dwell.then_some(key),
            count: r.u32("dwell count")?,
        };
        let bank = if noise.enabled {
            let mut bank = NoiseBank::new(noise)?;
            let at = r.offset();
            let len = r.u32("noise state length")? as usize;
            if len != bank.state_len() {
                let expected = bank.state_len();
                return Err(bad(
                    at,
                    StateFault::NoiseLength {
                        found: len,
                        expected,
                    },
                ));
            }
            let mut words = Vec::with_capacity(len);
            for _ in 0..len {
                words.push(r.u64("noise state")?);
            }
            bank.restore(&words)
                .map_err(|e| bad(at, StateFault::Noise(Box::new(e))))?;
            Some(NoiseSlot::new(bank))
        } else {
            None
        };
        r.end()?;
        let electronics = Gyro::electronics_of(&config.electronics, &cal);
        Ok(Gyro {
            config,
            gyro,
            cal,
            inputs,
            d_inputs,
            time,
            phase_anchor,
            step_mean,
            servo: servo_state,
            state,
            integrator,
            propagator,
            exponential,
            noise: bank,
            mech_cache: None,
            work: Work::UNLIMITED,
            fast,
            electronics,
        })
    }
}
