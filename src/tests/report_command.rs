//! `eigengyro report --quick` end to end: the page, every figure and every key of
//! figures.json.
//!
//! An integration test of the root package (`[[test]] report_command` in the top-level
//! Cargo.toml), so that Cargo builds the binary and gives its path
//! (`CARGO_BIN_EXE_eigengyro`).
#![allow(clippy::unwrap_used)] // tests may unwrap

use std::process::Command;

/// The keys issue 7 requires in figures.json.
const KEYS: [&str; 10] = [
    "scale_factor_nA_per_dps",
    "bandwidth_hz",
    "mechanical_bandwidth_hz",
    "motional_resistance_ohm",
    "quadrature_reduction_db",
    "brownian_noise_deg_per_h_rthz",
    "arw_deg_per_rth",
    "bias_instability_deg_per_h",
    "tcf_ppm_per_K",
    "split_after_tuning_ppm",
];

#[test]
fn quick_report_writes_page_figures_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_eigengyro"))
        .args(["report", "--quick", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("one-sided"), "the PSD convention is stated");
    assert!(html.contains("Quick report"), "a quick report says so");
    // Every image the page shows exists and is a PNG; every PNG written is shown.
    let shown: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(shown.len() >= 7, "{shown:?}");
    for f in &shown {
        let bytes = std::fs::read(out.join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
        assert!(bytes.len() > 10_000, "{f} is suspiciously small");
    }
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".png") {
            assert!(shown.contains(&name.as_str()), "{name} not on the page");
        }
    }

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("figures.json")).unwrap()).unwrap();
    for k in KEYS {
        let v = json[k].as_f64().unwrap_or(f64::NAN);
        assert!(v.is_finite(), "{k} = {}", json[k]);
    }
    assert_eq!(json["run"]["quick"], serde_json::Value::Bool(true));
    // The table has a row per required key, noise rows marked quick.
    let table = json["table"].as_array().unwrap();
    for k in KEYS {
        let row = table.iter().find(|r| r["key"] == k).unwrap();
        let noisy = k.contains("noise") || k.contains("arw") || k.contains("bias");
        assert_eq!(row["quick"].as_bool(), Some(noisy), "{k}");
        assert!(row["holds"].is_boolean(), "{k}");
    }
    // Every row says where its figure comes from.
    for row in table {
        let kind = row["kind"].as_str().unwrap();
        assert!(
            ["input", "calibrated", "predicted"].contains(&kind),
            "{row}"
        );
        assert!(!row["source"].as_str().unwrap().is_empty(), "{row}");
    }
    // Fig. 6, the ramps and the quadrature-reduction curve (monotone in the resolution).
    assert_eq!(json["temperature"]["q_drive"].as_array().unwrap().len(), 29);
    assert!(json["temperature_ramp"]["servo_on"]["split_ppm_max"].is_f64());
    let curve = json["quadrature_reduction_vs_alpha_resolution"]
        .as_array()
        .unwrap();
    for w in curve.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert!(a["alpha_resolution"].as_f64() > b["alpha_resolution"].as_f64());
        assert!(a["quadrature_reduction_db"].as_f64() < b["quadrature_reduction_db"].as_f64());
    }
    // The study has a point per resolution, each finite.
    let study = json["bias_instability_vs_alpha_resolution"]
        .as_array()
        .unwrap();
    assert_eq!(study.len(), 6);
    for p in study {
        assert!(p["bias_instability_simulated_deg_per_h"]
            .as_f64()
            .unwrap()
            .is_finite());
    }
    // Analysis figures do not depend on run length: they hold even in a quick report.
    let sf = json["scale_factor_nA_per_dps"].as_f64().unwrap();
    assert!((sf / 1.62 - 1.0).abs() < 0.02, "{sf}");
}

#[test]
fn a_seed_too_large_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_eigengyro"))
        .args([
            "report",
            "--quick",
            "--seed",
            "18446744073709551615",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--seed") && !e.contains("panicked"), "{e}");
}
