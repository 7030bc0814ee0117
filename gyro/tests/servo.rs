//! The mode-matching servo (`gyro::servo`): it matches the modes from a detuned start with
//! exact coefficients (the pilot is its own signal), holds the split through a temperature
//! ramp where the fixed gain loses it, and survives a save/restore bit for bit.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::servo::ModeMatching;
use gyro::temperature::temperature_ramp;
use gyro::{Gyro, GyroConfig, Input, Inputs};

fn servo_config(alpha_resolution: f64) -> GyroConfig {
    let mut c = GyroConfig::default();
    c.servo.mode = ModeMatching::Servo;
    c.electronics.alpha_resolution = alpha_resolution;
    c
}

/// Calibrated at 330 K and run at 300 K: the fixed gain leaves ~1 ppm (the split's
/// temperature curve); with exact coefficients the servo removes it to the tuning-gain grid
/// (2⁻²⁷ of gain, 0.004 ppm) and its ripple. Past the kick of the temperature step (which
/// the lock-in's high-pass passes) the split decays as a first-order loop of
/// `servo_bandwidth_hz`: time constant `1/(2π · 2 Hz)` = 80 ms to within the one-step delay
/// and the small-signal slope (±50 %).
#[test]
fn servo_matches_a_detuned_device_with_exact_coefficients() {
    let cfg = servo_config(0.0);
    let start = Inputs {
        temperature: 330.0,
        ..Inputs::default()
    };
    let mut g = Gyro::new(cfg.clone(), start).unwrap();
    g.set_input(Input::Temperature, 300.0).unwrap();
    let mut off = Gyro::new(
        GyroConfig {
            servo: Default::default(),
            ..cfg
        },
        start,
    )
    .unwrap();
    off.set_input(Input::Temperature, 300.0).unwrap();
    let ppm = |g: &Gyro| g.outputs().frequency_split / 3.15;
    let (mut at_100ms, mut at_200ms) = (0.0, 0.0);
    for k in 1..=1000 {
        g.advance(1e-3).unwrap();
        off.advance(1e-3).unwrap();
        if k == 100 {
            at_100ms = ppm(&g);
        }
        if k == 200 {
            at_200ms = ppm(&g);
        }
    }
    assert!(ppm(&off) > 0.8, "fixed gain: {} ppm", ppm(&off));
    let tau = 0.1 / (at_100ms / at_200ms).ln();
    let design = 1.0 / (2.0 * std::f64::consts::PI * cfg.servo.bandwidth_hz);
    assert!(
        (tau / design - 1.0).abs() < 0.5,
        "time constant {tau} s vs {design} s"
    );
    assert!(ppm(&g) < 0.02, "servo: {} ppm", ppm(&g));
    let o = g.outputs();
    assert!(
        o.servo_state < 0.0,
        "the split peaks near 300 K: the drive mode needs more stiffening"
    );
    assert_eq!(o.servo_tuning_gain, g.applied().tuning_gain);
}

/// Through a −40 → +85 °C ramp over 300 s (0.42 K/s): with the fixed gain the split
/// reaches several ppm (Fig. 6's curve), with the servo it stays below 0.1 ppm (the
/// avoided-crossing floor of the quantized α, ~0.03 ppm, plus the PLL's lag behind the
/// −12 ppm/K frequency ramp).
#[test]
fn servo_holds_the_match_through_a_temperature_ramp() {
    let off = temperature_ramp(&GyroConfig::default(), -40.0, 85.0, 300.0, 1e-3, 1000).unwrap();
    let on = temperature_ramp(
        &servo_config(gyro::electronics::DEFAULT_ALPHA_RESOLUTION),
        -40.0,
        85.0,
        300.0,
        1e-3,
        1000,
    )
    .unwrap();
    assert!(off.split_ppm_max > 3.0, "off: {}", off.split_ppm_max);
    assert!(on.split_ppm_max < 0.1, "servo: {}", on.split_ppm_max);
    // The zero-rate output drifts with the split (the in-phase share of the residual
    // quadrature and of the feedthrough): far less with the servo.
    assert!(on.bias_drift_dph.abs() < 0.2 * off.bias_drift_dph.abs());
}

/// A saved servo state continues bit for bit (lock-in, pilot phase, correction).
#[test]
fn servo_state_survives_save_and_restore() {
    let mut g = Gyro::new(servo_config(0.005), Inputs::default()).unwrap();
    g.set_input(Input::Temperature, 310.0).unwrap();
    for _ in 0..7 {
        g.advance(1e-3).unwrap();
    }
    let mut copy = Gyro::deserialize(&g.serialize()).unwrap();
    for _ in 0..20 {
        g.advance(1.5e-3).unwrap();
        copy.advance(1.5e-3).unwrap();
    }
    assert_eq!(g.outputs(), copy.outputs());
    // The carrier fidelity refuses the servo.
    let mut c = servo_config(0.005);
    c.fidelity = gyro::Fidelity::Carrier;
    assert!(Gyro::new(c, Inputs::default()).is_err());
}
