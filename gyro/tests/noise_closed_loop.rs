//! Noise in the closed loop (`gyro::noise_model`) against independent references:
//! the Allan deviation of the simulated rate output against the one computed from the
//! source's PSD through the sense channel's filters, for each source alone; determinism
//! (seed, step pattern, saved state); and the carrier fidelity against the envelope with
//! the same noise realization.
//!
//! Statistical tolerances: an Allan point with `edf` equivalent degrees of freedom has a
//! relative standard deviation of about `1/sqrt(2 edf)`; each check allows four of those
//! (seeded runs: the outcome is deterministic, the bound says why it is not luck).
#![allow(clippy::unwrap_used)]

use gyro::noise_model::{brownian_rate_psd, current_noise_rate_psd, FLICKER_BAND};
use gyro::{Fidelity, Gyro, GyroConfig, Inputs, NoiseConfig};
use solver::allan::{overlapping_adev, AllanOptions, EdfModel, PowerLawNoise};
use solver::noise::{FlickerBand, FlickerNoise};
use std::f64::consts::{PI, TAU};

const AVG_STEP: f64 = 1e-4;
const AVG: usize = 10;

/// Only one source on.
fn only(which: &str) -> NoiseConfig {
    let mut n = NoiseConfig {
        enabled: true,
        seed: 2024,
        brownian: false,
        sense_current_noise: 0.0,
        bias_instability: 0.0,
        nco_phase_noise: 0.0,
        ..NoiseConfig::default()
    };
    let d = NoiseConfig::default();
    match which {
        "brownian" => n.brownian = true,
        "current" => n.sense_current_noise = d.sense_current_noise,
        "bias" => n.bias_instability = d.bias_instability,
        "phase" => n.nco_phase_noise = d.nco_phase_noise,
        _ => unreachable!(),
    }
    n
}

/// The rate estimate averaged over 1 ms windows (ten 0.1 ms communication steps): an
/// averaging decimator, so the 1 kHz filter band does not alias into the series.
fn averaged_rate(g: &mut Gyro, span: f64) -> Vec<f64> {
    let n = (span / (AVG_STEP * AVG as f64)).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut acc = 0.0;
        for _ in 0..AVG {
            g.advance(AVG_STEP).unwrap();
            acc += g.outputs().rate_estimate;
        }
        out.push(acc / AVG as f64);
    }
    out
}

/// `σ²(τ) = 2 ∫₀^∞ S |H(f)|² sin⁴(π f τ)/(π f τ)² df` (one-sided `S`) for white rate noise
/// through single poles at `poles` (Hz) and the 2nd-order Butterworth at `fc`, by the
/// midpoint rule on a grid fine against both the filters and `1/τ`.
fn filtered_white_adev(s: f64, tau: f64, poles: &[f64], fc: f64) -> f64 {
    let f_max = 40.0 * fc;
    let df = (0.002 / tau).min(0.05);
    let n = (f_max / df) as usize;
    let mut sum = 0.0;
    for k in 0..n {
        let f = (k as f64 + 0.5) * df;
        let x = PI * f * tau;
        let mut h2 = 1.0 / (1.0 + (f / fc).powi(4));
        for p in poles {
            h2 /= 1.0 + (f / p).powi(2);
        }
        sum += s * h2 * x.sin().powi(4) / (x * x) * df;
    }
    (2.0 * sum).sqrt()
}

fn adev_points(rate: &[f64], factors: &[usize], noise: PowerLawNoise) -> Vec<(f64, f64, f64)> {
    let opts = AllanOptions {
        edf_model: EdfModel::Fixed(noise),
        ..AllanOptions::default()
    };
    let ad = overlapping_adev(rate, AVG_STEP * AVG as f64, factors, &opts).unwrap();
    ad.points.iter().map(|p| (p.tau, p.adev, p.edf)).collect()
}

fn check(what: &str, sim: f64, expect: f64, edf: f64) {
    let rel = (sim - expect).abs() / expect;
    let bound = 4.0 / (2.0 * edf).sqrt();
    eprintln!(
        "{what}: {:+.2} % (bound {:.2} %)",
        100.0 * (sim / expect - 1.0),
        100.0 * bound
    );
    assert!(
        rel <= bound,
        "{what}: simulated {sim:.4e}, expected {expect:.4e}, off by {:.2} % > {:.2} %",
        100.0 * rel,
        100.0 * bound
    );
}

fn gyro(noise: NoiseConfig) -> Gyro {
    Gyro::new(
        GyroConfig {
            noise,
            ..GyroConfig::default()
        },
        Inputs::default(),
    )
    .unwrap()
}

#[test]
fn brownian_noise_has_the_thermomechanical_psd() {
    let mut g = gyro(only("brownian"));
    let d = g.config().device;
    let s = brownian_rate_psd(
        300.0,
        d.motional_resistance,
        TAU * d.f0,
        d.quality_factor,
        d.angular_gain,
        0.09,
    );
    let rate = averaged_rate(&mut g, 30.0);
    // Through the sense mode's envelope pole f0/(2Q) and the output filter.
    let fb = d.f0 / (2.0 * d.quality_factor);
    for (tau, sim, edf) in adev_points(&rate, &[5, 20, 80], PowerLawNoise::WhiteRate) {
        let expect = filtered_white_adev(s, tau, &[fb], 1000.0);
        check(&format!("Brownian at τ = {tau} s"), sim, expect, edf);
    }
}

#[test]
fn sense_current_noise_has_its_psd() {
    let mut g = gyro(only("current"));
    let sf = g.calibration().scale_factor;
    let s_i = NoiseConfig::default().sense_current_noise.powi(2);
    let s = current_noise_rate_psd(s_i, sf);
    let rate = averaged_rate(&mut g, 30.0);
    for (tau, sim, edf) in adev_points(&rate, &[5, 20, 80], PowerLawNoise::WhiteRate) {
        let expect = filtered_white_adev(s, tau, &[], 1000.0);
        check(&format!("current noise at τ = {tau} s"), sim, expect, edf);
    }
}

/// The flicker bias reaches the rate output unfiltered at these τ: its Allan deviation is
/// the source's own (computed exactly from its poles).
#[test]
fn flicker_bias_gives_its_allan_floor() {
    let cfg = only("bias");
    let mut g = gyro(cfg);
    let rate = averaged_rate(&mut g, 60.0);
    let hf = cfg.sample_period() * cfg.flicker_decimation() as f64;
    let band = FlickerBand::new(FLICKER_BAND.0, FLICKER_BAND.1);
    let reference =
        FlickerNoise::from_bias_instability(cfg.bias_instability, band, hf, 0, 0).unwrap();
    let step = AVG_STEP * AVG as f64;
    for (tau, sim, edf) in adev_points(&rate, &[20, 80, 320], PowerLawNoise::FlickerRate) {
        let m = (tau / hf).round() as u64;
        let expect = reference.expected_allan_variance(m).sqrt();
        check(&format!("flicker bias at τ = {tau} s"), sim, expect, edf);
        // ... which is the 0.664 B floor of the definition, to the band's ripple.
        assert!((expect / (0.6643 * cfg.bias_instability) - 1.0).abs() < 0.05);
        assert!(tau >= 10.0 * step);
    }
}

/// Phase noise alone: the rate error is the quadrature times the phase jitter, zero when
/// the quadrature is cancelled.
#[test]
fn phase_noise_converts_quadrature_into_flicker() {
    let cfg = only("phase");
    let misaligned = GyroConfig {
        noise: cfg,
        electronics: gyro::electronics::Electronics {
            auto_align: false,
            ..Default::default()
        },
        ..GyroConfig::default()
    };
    let inputs = Inputs::default();
    let mut g = Gyro::new(misaligned, inputs).unwrap();
    let quad = g.outputs().quadrature_estimate;
    assert!(
        quad.abs() > 1.0,
        "as fabricated the quadrature is large: {quad}"
    );
    let rate = averaged_rate(&mut g, 30.0);
    let hf = cfg.sample_period() * cfg.flicker_decimation() as f64;
    let band = FlickerBand::new(FLICKER_BAND.0, FLICKER_BAND.1);
    let phase = FlickerNoise::new(cfg.nco_phase_noise, band, hf, 0, 0).unwrap();
    for (tau, sim, edf) in adev_points(&rate, &[20, 80, 320], PowerLawNoise::FlickerRate) {
        let m = (tau / hf).round() as u64;
        let expect = quad.abs() * phase.expected_allan_variance(m).sqrt();
        check(&format!("phase noise at τ = {tau} s"), sim, expect, edf);
    }
    // Aligned (auto_align): only the feedthrough's quadrature (~1 deg/s against ~2000)
    // is left to convert, in the same proportion.
    let mut aligned = gyro(cfg);
    let quad_aligned = aligned.outputs().quadrature_estimate;
    assert!(
        quad_aligned.abs() < 1e-2 * quad.abs(),
        "{quad_aligned} vs {quad}"
    );
    let rate = averaged_rate(&mut aligned, 2.0);
    let pts = adev_points(&rate, &[20, 80], PowerLawNoise::FlickerRate);
    for (tau, sim, edf) in pts {
        let m = (tau / hf).round() as u64;
        let expect = quad_aligned.abs() * phase.expected_allan_variance(m).sqrt();
        check(
            &format!("aligned phase noise at τ = {tau} s"),
            sim,
            expect,
            edf,
        );
    }
}

fn all_on(seed: u64) -> NoiseConfig {
    NoiseConfig {
        enabled: true,
        seed,
        ..NoiseConfig::default()
    }
}

fn series(g: &mut Gyro, steps: &[f64]) -> Vec<(f64, u64)> {
    steps
        .iter()
        .map(|&h| {
            g.advance(h).unwrap();
            (g.time(), g.outputs().rate_estimate.to_bits())
        })
        .collect()
}

#[test]
fn a_seed_gives_the_same_output_on_any_step_pattern() {
    // 20 ms as 1 ms steps, as 0.5 ms steps, and as an irregular pattern of grid multiples.
    let ms: Vec<f64> = vec![1e-3; 20];
    let half: Vec<f64> = vec![5e-4; 40];
    let mut odd = Vec::new();
    let mut t = 0.0;
    for k in 0.. {
        let h = [3e-4, 7e-4, 2e-4, 8e-4][k % 4];
        if t + h > 0.02 + 1e-12 {
            break;
        }
        odd.push(h);
        t += h;
    }
    let a = series(&mut gyro(all_on(5)), &ms);
    let b = series(&mut gyro(all_on(5)), &half);
    let c = series(&mut gyro(all_on(5)), &odd);
    let at = |s: &[(f64, u64)], t: f64| {
        s.iter()
            .find(|(ti, _)| (ti - t).abs() < 1e-12)
            .map(|x| x.1)
            .unwrap()
    };
    for &(t, bits) in &a {
        assert_eq!(bits, at(&b, t), "t = {t}");
    }
    // The odd pattern meets the 1 ms grid every millisecond; compare there.
    let mut compared = 0;
    for &(t, bits) in &c {
        if let Some(&(_, ab)) = a.iter().find(|(ta, _)| (ta - t).abs() < 1e-12) {
            assert_eq!(bits, ab, "t = {t}");
            compared += 1;
        }
    }
    assert!(compared >= 19, "{compared}");
    // Another seed, another realization.
    let d = series(&mut gyro(all_on(6)), &ms);
    assert_ne!(a[19].1, d[19].1);
    // Steps that split grid intervals still give the same noise (the same held values), so
    // the outputs agree to the integration tolerance.
    let mut e = gyro(all_on(5));
    let mut f = gyro(all_on(5));
    for _ in 0..20 {
        e.advance(1e-3).unwrap();
        for _ in 0..4 {
            f.advance(2.5e-4).unwrap();
        }
    }
    let (re, rf) = (e.outputs().rate_estimate, f.outputs().rate_estimate);
    // rtol 1e-8 of the 1 rad/s full scale.
    assert!((re - rf).abs() < 1e-7, "{re} vs {rf}");
}

#[test]
fn the_saved_state_carries_the_generator() {
    let mut g = gyro(all_on(11));
    for _ in 0..7 {
        g.advance(1e-3).unwrap();
    }
    let bytes = g.serialize();
    let mut copy = Gyro::deserialize(&bytes).unwrap();
    let mut later = g.clone();
    for _ in 0..13 {
        later.advance(1e-3).unwrap();
        copy.advance(1e-3).unwrap();
        assert_eq!(
            later.outputs().rate_estimate.to_bits(),
            copy.outputs().rate_estimate.to_bits()
        );
    }
    // A failed step leaves the generator where it was: the replay is identical.
    let mut h = Gyro::deserialize(&bytes).unwrap();
    assert!(h.advance(f64::NAN).is_err());
    let mut r = h.clone();
    r.set_input(gyro::Input::Rate, 1e9).unwrap_err();
    h.advance(1e-3).unwrap();
    r.advance(1e-3).unwrap();
    assert_eq!(
        h.outputs().rate_estimate.to_bits(),
        r.outputs().rate_estimate.to_bits()
    );
}

/// The carrier fidelity driven by the same noise realization (modulated onto the NCO
/// phase) gives the same noise response as the envelope: the noise part of the outputs
/// (noisy minus noiseless run) agrees to 1e-3 of its own size (measured 2e-4).
#[test]
fn carrier_and_envelope_see_the_same_noise() {
    let span: f64 = 3e-3;
    let h: f64 = 1e-4;
    let noise = NoiseConfig {
        nco_phase_noise: 0.0,
        bias_instability: 0.0,
        // Ten times the default so the sense-current part is well above the fidelities'
        // 2e-5-of-full-scale agreement.
        sense_current_noise: 10.0 * NoiseConfig::default().sense_current_noise,
        ..all_on(3)
    };
    let run = |fidelity: Fidelity, noise: NoiseConfig| {
        let mut g = Gyro::new(
            GyroConfig {
                fidelity,
                noise,
                rtol: 1e-9,
                ..GyroConfig::default()
            },
            Inputs::default(),
        )
        .unwrap();
        let n = (span / h).round() as usize;
        (0..n)
            .map(|_| {
                g.advance(h).unwrap();
                let o = g.outputs();
                [o.rate_estimate, o.quadrature_estimate]
            })
            .collect::<Vec<_>>()
    };
    let clean = NoiseConfig {
        enabled: false,
        ..noise
    };
    let part = |f: Fidelity| {
        let (a, b) = (run(f, noise), run(f, clean));
        a.iter()
            .zip(&b)
            .map(|(x, y)| [x[0] - y[0], x[1] - y[1]])
            .collect::<Vec<_>>()
    };
    let (env, car) = (part(Fidelity::Envelope), part(Fidelity::Carrier));
    // Compare after the filters' first millisecond (both start from the same state).
    let skip = (1e-3 / h) as usize;
    let rms = |v: &[[f64; 2]], k: usize| {
        (v[skip..].iter().map(|x| x[k] * x[k]).sum::<f64>() / (v.len() - skip) as f64).sqrt()
    };
    for k in 0..2 {
        let diff: Vec<[f64; 2]> = env
            .iter()
            .zip(&car)
            .map(|(a, b)| [a[k] - b[k], 0.0])
            .collect();
        let (scale, err) = (rms(&env, k), rms(&diff, 0));
        assert!(scale > 1e-3, "noise part {scale:e} rad/s");
        eprintln!(
            "channel {k}: noise part {scale:.3e} rad/s RMS, fidelities differ by {:.2} % of it",
            100.0 * err / scale
        );
        // The fidelities agree to ~2e-5 of the 1 rad/s full scale on noiseless scenarios
        // (crosscheck); on a noise part of ~0.1 rad/s that is ~2e-4 of it: allow 1e-3.
        assert!(err < 1e-3 * scale, "channel {k}: {err:e} vs {scale:e}");
    }
}

/// `rate_estimate_mean` is the exact mean of the filtered rate over the step: one 1 ms step
/// gives the average of the ten 0.1 ms step means of a twin on the same noise grid (the
/// integrals are additive), to the integration tolerance; the point sample differs from it
/// by the filter band's content.
#[test]
fn step_mean_is_the_exact_mean_over_the_step() {
    let cfg = GyroConfig {
        noise: all_on(7),
        ..GyroConfig::default()
    };
    let mut coarse = Gyro::new(cfg.clone(), Inputs::default()).unwrap();
    let mut fine = Gyro::new(cfg, Inputs::default()).unwrap();
    let (mut max_err, mut max_point) = (0.0f64, 0.0f64);
    for _ in 0..50 {
        coarse.advance(1e-3).unwrap();
        let mut acc = 0.0;
        for _ in 0..10 {
            fine.advance(1e-4).unwrap();
            acc += fine.outputs().rate_estimate_mean / 10.0;
        }
        let o = coarse.outputs();
        max_err = max_err.max((o.rate_estimate_mean - acc).abs());
        max_point = max_point.max((o.rate_estimate - o.rate_estimate_mean).abs());
    }
    // rtol 1e-8 of the 1 rad/s full scale per substep, over 10 substeps.
    assert!(max_err < 1e-7, "mean vs fine means: {max_err:e} rad/s");
    assert!(max_point > 100.0 * max_err, "{max_point:e} vs {max_err:e}");
}
