//! `eigengyro temperature`, `analyze --json` and `sweep` end to end: the contract keys and
//! columns, and the default device's Fig. 6 and Fig. 4 figures as the binary prints them.
//!
//! An integration test of the root package (`[[test]] device_commands` in the top-level
//! Cargo.toml), so that Cargo builds the binary first (`CARGO_BIN_EXE_eigengyro`).
#![allow(clippy::unwrap_used)] // tests may unwrap

use std::process::Command;

fn eigengyro(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_eigengyro"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&eigengyro(args)).unwrap()
}

#[test]
fn temperature_json_has_the_contract_keys_and_fig6() {
    let v = json(&["temperature", "--from", "-40", "--to", "100", "--json"]);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 15);
    for p in points {
        for key in [
            "temperature_c",
            "f_drive_hz",
            "f_sense_hz",
            "split_ppm",
            "q_drive",
            "q_sense",
            "insertion_loss_db",
        ] {
            assert!(p[key].is_f64(), "{key}");
        }
    }
    assert_eq!(points[0]["temperature_c"].as_f64().unwrap(), -40.0);
    let f = |k: &str| v[k].as_f64().unwrap();
    assert!((f("tcf_ppm_per_K") + 12.0).abs() < 0.5);
    assert!((f("split_ppm_variation") - 6.0).abs() < 1.5);
    assert!((f("q_variation_pct") - 2.2).abs() < 0.5);
    assert!(f("q_difference_pct_max") <= 3.2 + 1e-9);
    // A parameter moves it: twice the split curvature, twice the variation.
    let w = json(&[
        "temperature",
        "--json",
        "--set",
        "split_tc2_ppm_per_K2=-0.0022426",
    ]);
    let ratio = w["split_ppm_variation"].as_f64().unwrap() / f("split_ppm_variation");
    assert!((ratio - 2.0).abs() < 1e-3, "{ratio}");
}

#[test]
fn analyze_json_keeps_its_keys_and_adds_the_new_ones() {
    let v = json(&["analyze", "--json"]);
    for key in [
        "eigenfrequencies_hz",
        "eigen_axis_deg",
        "split_ppm",
        "best_alpha_in",
        "best_alpha_out",
        "tuning_gain_for_match",
        "split_after_tuning_ppm",
        "quadrature_reduction_db",
        "scale_factor_nA_per_dps",
        "bandwidth_hz",
        "scale_factor_fabricated_nA_per_dps",
        "mechanical_bandwidth_hz",
        "motional_resistance_ohm",
        "tcf_ppm_per_K",
        "in_phase_error_dps",
        "drive_s21_peak_db",
        "kinetic_energy_nJ",
    ] {
        assert!(!v[key].is_null(), "{key}");
    }
    // 2 Z0/(2 Z0 + R_m) for 1082 ohm is -21.5 dB; the static capacitance and feedthrough
    // move it by a few hundredths.
    let s21 = v["drive_s21_peak_db"].as_f64().unwrap();
    assert!((s21 + 21.5).abs() < 0.1, "{s21}");
    let ke = v["kinetic_energy_nJ"].as_f64().unwrap();
    assert!((ke - 0.6).abs() < 0.05, "{ke}");
}

#[test]
fn sweep_writes_absolute_s21_beside_the_normalized_curves() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("fab.csv");
    eigengyro(&[
        "sweep",
        "--state",
        "fabricated",
        "--points",
        "101",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (d, n) = (col("drive_s21_db"), col("drive_db"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101);
    let peak = rows.iter().map(|r| r[d]).fold(f64::MIN, f64::max);
    assert!(peak < -20.0 && peak > -23.0, "{peak}");
    // The normalized curve peaks at 0 dB (the paper's normalization).
    let top = rows.iter().map(|r| r[n]).fold(f64::MIN, f64::max);
    assert!(top.abs() < 0.3, "{top}");
}

/// `--ramp` adds the six ramp keys; over a short ramp (30 s for −40 → +85 °C, 4 K/s) the
/// fixed gain loses the match by ppm, the servo keeps it far tighter (lagging the ramp).
#[test]
fn temperature_ramp_adds_the_servo_keys() {
    let v = json(&[
        "temperature",
        "--from",
        "-40",
        "--to",
        "85",
        "--points",
        "3",
        "--ramp",
        "0.5",
        "--json",
    ]);
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}"));
    for k in [
        "bias_drift_dph_servo_off",
        "bias_drift_dph_servo_on",
        "scale_factor_drift_pct_servo_off",
        "scale_factor_drift_pct_servo_on",
    ] {
        assert!(f(k).is_finite(), "{k}");
    }
    assert!(f("split_ppm_max_servo_off") > 3.0);
    assert!(f("split_ppm_max_servo_on") < 0.25 * f("split_ppm_max_servo_off"));
}

/// `noise-budget --json`: the contract keys; the total is the root sum of squares and a
/// coarser coefficient grid raises the phase-noise term as the residual quadrature grows.
#[test]
fn noise_budget_json_has_the_contract_keys() {
    let v = json(&["noise-budget", "--json"]);
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}"));
    let arw = f(&v, "arw_brownian").hypot(f(&v, "arw_sense_amplifier"));
    assert!((f(&v, "arw_total") - arw).abs() < 1e-12);
    assert!((f(&v, "arw_total") / 0.86 - 1.0).abs() < 0.1);
    let bi = (f(&v, "bi_phase_noise").powi(2)
        + f(&v, "bi_temperature_drift").powi(2)
        + f(&v, "bi_excess_flicker").powi(2))
    .sqrt();
    assert!((f(&v, "bi_total") - bi).abs() < 1e-9);
    assert!(v["used"]["quadrature_dps"].is_f64());
    let coarse = json(&["noise-budget", "--json", "--set", "alpha_resolution=0.02"]);
    assert!(f(&coarse, "bi_phase_noise") > 10.0 * f(&v, "bi_phase_noise"));
}
