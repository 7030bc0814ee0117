//! The report's figures (PNG) and its page (index.html).

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::{RGBColor, SeriesLabelPosition};
use solver::allan::{self, units};

use super::error::ReportError;
use super::figures::{self, StudyPoint};
use super::results::{Results, Row};
use crate::commands::plots::{draw, Mark, Panel, Series, PALETTE};

/// One drawn figure: file name, title, how it was obtained.
#[derive(Debug, Clone)]
pub struct Png {
    /// File name next to index.html.
    pub file: &'static str,
    /// Heading.
    pub title: &'static str,
    /// How it was made (HTML-escaped text).
    pub how: String,
}

fn dph(x: f64) -> f64 {
    units::rad_per_s_to_deg_per_h(x)
}

/// Draw every figure into `dir`.
pub fn draw_all(dir: &Path, r: &Results) -> Result<Vec<Png>, ReportError> {
    let mut out = Vec::new();

    // Fig. 4.
    let mut panels = Vec::new();
    for s in &r.fig4 {
        let mut p = Panel::new(
            &format!(
                "{} (α_in = {:.4}, g = {:.2e})",
                s.name, s.setting.alpha_in, s.setting.tuning_gain
            ),
            "frequency − f0 (Hz)",
            "response (dB re drive at resonance)",
        );
        let pts = |v: &[f64]| s.offset_hz.iter().copied().zip(v.iter().copied()).collect();
        p.series.push(Series::new(
            "drive (pickoff)",
            pts(&s.drive_db),
            PALETTE[0],
            Mark::Line,
        ));
        p.series.push(Series::new(
            "sense, zero rate",
            pts(&s.sense_db),
            PALETTE[1],
            Mark::Line,
        ));
        p.y_range = Some((-70.0, 5.0));
        panels.push(p);
    }
    for s in &r.fig4 {
        let mut p = Panel::new(
            &format!("{}: absolute |S21|, 50 Ω ports", s.name),
            "frequency − f0 (Hz)",
            "|S21| (dB)",
        );
        let pts = |v: &[f64]| s.offset_hz.iter().copied().zip(v.iter().copied()).collect();
        p.series.push(Series::new(
            "drive → pickoff",
            pts(&s.drive_s21_db),
            PALETTE[0],
            Mark::Line,
        ));
        p.series.push(Series::new(
            "drive → sense",
            pts(&s.sense_s21_db),
            PALETTE[1],
            Mark::Line,
        ));
        p.y_range = Some((-130.0, -15.0));
        panels.push(p);
    }
    draw(&dir.join("fig4_sweeps.png"), (1950, 1240), 3, &panels)?;
    out.push(Png {
        file: "fig4_sweeps.png",
        title: "Fig. 4 — drive and sense responses: as fabricated, eigenmode operation, eigenmode plus tuning",
        how: format!(
            "Frequency responses of the device model (complex linear solves of Eq. 2) over ±1 kHz, \
             normalized to the drive admittance at each state's drive resonance. Eigenmode \
             operation (closed-form α, here quantized to a step of {} as the paper's \
             potentiometers: with exact coefficients the zero-rate sense response is ≈ 250 dB \
             down, off the plot) lowers the sense response's quadrature by the reduction in the \
             table; tuning (closed-form displacement-feedback gain) merges the two resonances. \
             Bottom row: the absolute transmission a network analyzer measures between 50 Ω \
             ports, with the BVD static capacitance and the drive feedthrough (the floors away \
             from resonance; drive peak {:.2} dB).",
            figures::FIG4_RESOLUTION,
            r.device.drive_s21_peak_db
        ),
    });

    // Zero-rate output against α.
    let mut p = Panel::new(
        "zero-rate output against α (α_in = α_out, no tuning)",
        "eigenmode coefficient α",
        "zero-rate sense current (nA)",
    );
    p.y_log = true;
    let z = &r.zro;
    p.series.push(Series::new(
        "|I + jQ|",
        z.points
            .iter()
            .map(|q| (q.alpha, q.magnitude() * 1e9))
            .collect(),
        PALETTE[0],
        Mark::Line,
    ));
    p.series.push(Series::new(
        "|in-phase I|",
        z.points
            .iter()
            .map(|q| (q.alpha, q.inphase.abs() * 1e9))
            .collect(),
        PALETTE[2],
        Mark::Dashed,
    ));
    let (lo, hi) = z.points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), q| {
        let m = q.magnitude() * 1e9;
        (if m > 0.0 { a.min(m) } else { a }, b.max(m))
    });
    p.series.push(Series::new(
        &format!("closed-form α = {:.5}", z.best_alpha),
        vec![(z.best_alpha, lo), (z.best_alpha, hi)],
        PALETTE[1],
        Mark::Dashed,
    ));
    draw(&dir.join("zro_vs_alpha.png"), (1300, 750), 1, &[p])?;
    out.push(Png {
        file: "zro_vs_alpha.png",
        title: "Zero-rate output against the eigenmode coefficient",
        how: format!(
            "Analysis: the zero-rate sense current at the drive resonance for 501 values of α in \
             [0.6, 1.1]. Its minimum lies at the closed-form α; the reduction from α = 1 to the \
             closed-form α is {:.1} dB with exact coefficients (the grid's nearest point shows \
             the finite dip).",
            r.device.quadrature_reduction_db
        ),
    });

    // Fig. 5a.
    let l = &r.sf_line;
    let mut p = Panel::new(
        "Fig. 5a — output current against rate (simulated, noise off)",
        "rotation rate (deg/s)",
        "in-phase sense current (nA)",
    );
    p.legend = SeriesLabelPosition::UpperLeft;
    p.series.push(Series::new(
        "simulated, settled",
        l.points
            .iter()
            .map(|q| (q.rate_dps, q.current_na))
            .collect(),
        PALETTE[1],
        Mark::Dots,
    ));
    p.series.push(Series::new(
        &format!("fit: {:.4} nA/(deg/s)", l.slope),
        [-100.0, 100.0]
            .iter()
            .map(|&x| (x, l.intercept + l.slope * x))
            .collect(),
        PALETTE[0],
        Mark::Line,
    ));
    draw(&dir.join("fig5a_scale_factor.png"), (1100, 750), 1, &[p])?;
    out.push(Png {
        file: "fig5a_scale_factor.png",
        title: "Fig. 5a — scale factor",
        how: format!(
            "Closed loop (envelope fidelity, noise off): each rate of ±100 deg/s applied to a \
             fresh gyro at its operating point, 50 ms to settle (80 rate-channel time constants), \
             then the in-phase sense current averaged over 10 ms. Least-squares slope {:.4} \
             nA/(deg/s), largest residual {:.1e} of full scale.",
            l.slope, l.nonlinearity
        ),
    });

    // Fig. 5b.
    let t = &r.response;
    let pts =
        |v: &[f64]| -> Vec<(f64, f64)> { t.time.iter().copied().zip(v.iter().copied()).collect() };
    let mut a = Panel::new(
        "Fig. 5b — response to the rate sequence (all noise on)",
        "time (s)",
        "rate (deg/s)",
    );
    // The applied rate wide and light underneath, the (noisy) estimate thin on top.
    let mut applied = Series::new(
        "applied rate",
        pts(&t.input_dps),
        RGBColor(150, 190, 235),
        Mark::Line,
    );
    applied.width = 7;
    a.series.push(applied);
    let mut est = Series::new("rate estimate", pts(&t.output_dps), PALETTE[1], Mark::Line);
    est.width = 1;
    a.series.push(est);
    let err: Vec<f64> = t
        .output_dps
        .iter()
        .zip(&t.input_dps)
        .map(|(o, i)| o - i)
        .collect();
    let mut b = Panel::new(
        "estimate − applied (1 ms means)",
        "time (s)",
        "error (deg/s)",
    );
    let mut e = Series::new("", pts(&err), PALETTE[5], Mark::Line);
    e.width = 1;
    b.series.push(e);
    draw(
        &dir.join("fig5b_time_response.png"),
        (1500, 950),
        1,
        &[a, b],
    )?;
    out.push(Png {
        file: "fig5b_time_response.png",
        title: "Fig. 5b — time response",
        how: format!(
            "Closed loop with every default noise source on: sinusoidal rates of 20, 40, 60, 80 \
             deg/s at 1 Hz, then 40 and 20 deg/s at 2 Hz, two periods each, stepped at 0.1 ms with \
             the rate input linear within each step; shown as 1 ms means. RMS error {:.3} deg/s \
             (the noise and the 0.9 ms group delay of the rate channel).",
            t.rms_error_dps
        ),
    });

    // Fig. 5c.
    let an = &r.all_noise;
    let br = &r.brownian;
    let mut p = Panel::new(
        "Fig. 5c — Allan deviation of the rate output",
        "averaging time τ (s)",
        "Allan deviation (deg/h)",
    );
    p.x_log = true;
    p.y_log = true;
    // An Allan deviation as dots with its confidence intervals as bars (deg/h).
    let with_bars = |label: &str, ad: &allan::AllanDeviation, color| Series {
        bars: ad
            .points
            .iter()
            .map(|q| (q.tau, dph(q.lower), dph(q.upper)))
            .collect(),
        ..Series::new(
            label,
            ad.points.iter().map(|q| (q.tau, dph(q.adev))).collect(),
            color,
            Mark::Dots,
        )
    };
    p.series.push(with_bars(
        "all noise sources (68 % intervals)",
        &an.adev,
        PALETTE[1],
    ));
    p.series
        .push(with_bars("Brownian noise only", &br.adev, PALETTE[0]));
    let taus: Vec<f64> = an.adev.points.iter().map(|q| q.tau).collect();
    let f = an.fit;
    p.series.push(Series::new(
        "three-term fit",
        taus.iter()
            .map(|&x| {
                (
                    x,
                    dph(allan::model_adev(
                        f.arw,
                        f.bias_instability,
                        f.rate_random_walk,
                        x,
                    )),
                )
            })
            .collect(),
        PALETTE[5],
        Mark::Line,
    ));
    p.series.push(Series::new(
        &format!("ARW read N/√τ: {:.3} deg/√h", an.arw_deg_rth),
        taus.iter().map(|&x| (x, dph(f.arw / x.sqrt()))).collect(),
        PALETTE[2],
        Mark::Dashed,
    ));
    let floor = allan::FLICKER_FLOOR_FACTOR * f.bias_instability;
    p.series.push(Series::new(
        &format!(
            "bias-instability floor 0.664 B: B = {:.1} deg/h",
            an.bi_deg_h
        ),
        taus.iter().map(|&x| (x, dph(floor))).collect(),
        PALETTE[4],
        Mark::Dashed,
    ));
    p.series.push(Series::new(
        &format!(
            "Brownian −1/2 line: {:.2} (deg/h)/√Hz",
            br.density_deg_h_rthz
        ),
        taus.iter()
            .map(|&x| (x, dph(br.line.value / x.sqrt())))
            .collect(),
        PALETTE[3],
        Mark::Dashed,
    ));
    p.series.push(Series::new(
        "ARW read: N at τ = 1 s",
        vec![(1.0, dph(f.arw))],
        RGB_BLACK,
        Mark::Dots,
    ));
    draw(&dir.join("fig5c_allan.png"), (1300, 950), 1, &[p])?;
    out.push(Png {
        file: "fig5c_allan.png",
        title: "Fig. 5c — Allan deviation",
        how: format!(
            "Overlapping ADEV (about four τ per octave) of the rate estimate from a {:.0} s run \
             with every default noise source and a {:.0} s run with Brownian noise only, each \
             sampled as 1 ms block means of 0.1 ms steps. The all-noise curve has white and \
             flicker terms of comparable size near τ = 1 s, so N and B come from the three-term \
             fit over τ ≥ {} s (the plain −1/2 line and flat-minimum reads are in the table's \
             notes). Error bars: 68 % χ² intervals.",
            an.duration_s,
            br.duration_s,
            figures::TAU_MIN_READ
        ),
    });

    // Fig. 6.
    let th = &r.thermal;
    let mut a = Panel::new(
        "Fig. 6 — natural frequencies against temperature",
        "temperature (°C)",
        "frequency (MHz)",
    );
    for (k, name) in ["mode 1", "mode 2"].iter().enumerate() {
        a.series.push(Series::new(
            name,
            th.celsius
                .iter()
                .zip(&th.modes_hz)
                .map(|(c, f)| (*c, f[k] * 1e-6))
                .collect(),
            PALETTE[k],
            if k == 0 { Mark::Line } else { Mark::Dashed },
        ));
    }
    let mut b = Panel::new(
        "frequency split against temperature (as fabricated)",
        "temperature (°C)",
        "split (ppm)",
    );
    b.legend = SeriesLabelPosition::MiddleRight;
    b.series.push(Series::new(
        "as fabricated",
        th.celsius
            .iter()
            .copied()
            .zip(th.split_ppm.iter().copied())
            .collect(),
        PALETTE[1],
        Mark::Line,
    ));
    let mut c = Panel::new(
        "quality factors against temperature",
        "temperature (°C)",
        "Q",
    );
    for (k, name) in ["drive mode", "sense mode"].iter().enumerate() {
        c.series.push(Series::new(
            name,
            th.celsius
                .iter()
                .zip(&th.q)
                .map(|(t, q)| (*t, q[k]))
                .collect(),
            PALETTE[k],
            Mark::Line,
        ));
    }
    let mut d = Panel::new(
        "drive-mode insertion loss (50 Ω ports)",
        "temperature (°C)",
        "insertion loss (dB)",
    );
    d.series.push(Series::new(
        "model",
        th.celsius
            .iter()
            .copied()
            .zip(th.insertion_loss_db.iter().copied())
            .collect(),
        PALETTE[0],
        Mark::Line,
    ));
    draw(
        &dir.join("fig6_temperature.png"),
        (1700, 1400),
        2,
        &[a, b, c, d],
    )?;
    let sm = &th.summary;
    out.push(Png {
        file: "fig6_temperature.png",
        title: "Fig. 6 — frequencies, split, Q and insertion loss against temperature",
        how: format!(
            "The device model every 5 K from −40 to 100 °C (modal analysis; modal damping; \
             |S21| at the drive resonance). Model against the paper: TCF {:.3} ppm/K (paper \
             ≈ −12, an input), split variation {:.2} ppm (paper 6, the split's quadratic \
             temperature coefficient fitted to it), Q variation {:.2} % (paper 2.2, fitted), \
             largest Q difference {:.2} % (paper 3.2, fitted), insertion-loss range {:.3} dB \
             (paper: a 0.6 % variation, ≈ 0.13 dB; predicted from R_m = c_d(T)/η²).",
            sm.tcf_ppm_per_k,
            sm.split_ppm_variation,
            sm.q_variation_pct,
            sm.q_difference_pct_max,
            sm.insertion_loss_variation_db
        ),
    });

    // Temperature ramp with and without the servo, and the quadrature-reduction curve.
    let mut a = Panel::new(
        "split through a −40 → +85 °C ramp",
        "time (s)",
        "split (ppm)",
    );
    for (k, (name, x)) in [
        ("fixed gain", &r.ramps.off),
        ("mode-matching servo", &r.ramps.on),
    ]
    .into_iter()
    .enumerate()
    {
        a.series.push(Series::new(
            name,
            x.samples.iter().map(|s| (s.time, s.split_ppm)).collect(),
            PALETTE[k],
            Mark::Line,
        ));
    }
    a.y_log = true;
    a.y_range = Some((0.001, 10.0));
    let mut b = Panel::new(
        "quadrature reduction against the coefficient resolution",
        "alpha_resolution",
        "quadrature reduction (dB)",
    );
    b.x_log = true;
    b.series.push(Series::new(
        "RMS over the quantization cell",
        r.reduction_curve.clone(),
        PALETTE[0],
        Mark::Dots,
    ));
    draw(
        &dir.join("servo_and_resolution.png"),
        (1700, 700),
        2,
        &[a, b],
    )?;
    out.push(Png {
        file: "servo_and_resolution.png",
        title: "Temperature ramp with and without the mode-matching servo; quadrature reduction against resolution",
        how: format!(
            "Left: the closed loop (envelope, zero rate, 1 ms steps) through a {:.0} s ramp from \
             −40 to +85 °C, calibrated at −40 °C: with the fixed gain the split follows Fig. 6's \
             curve to {:.2} ppm (bias drift {:.1} deg/h, scale-factor drift {:.2} %); with the \
             pilot-tone servo it stays at {:.3} ppm (bias drift {:.1} deg/h, scale-factor drift \
             {:.2} %). Right: the quadrature reduction by analysis at each resolution (6 dB per \
             halving; the default 1/200 is fitted to the paper's ≈ 35 dB).",
            r.ramps.duration_s,
            r.ramps.off.split_ppm_max,
            r.ramps.off.bias_drift_dph,
            r.ramps.off.scale_factor_drift_pct,
            r.ramps.on.split_ppm_max,
            r.ramps.on.bias_drift_dph,
            r.ramps.on.scale_factor_drift_pct
        ),
    });

    // Study.
    let mut a = Panel::new(
        &format!(
            "bias instability against α resolution (S_φ(1 Hz) = {:.0e} rad²/Hz)",
            gyro::NoiseConfig::default().nco_phase_noise
        ),
        "alpha_resolution",
        "bias instability (deg/h)",
    );
    a.title = format!(
        "bias instability against the α error of the resolution (S_φ(1 Hz) = {:.0e} rad²/Hz)",
        gyro::NoiseConfig::default().nco_phase_noise
    );
    a.x_desc = "|quantized α − closed-form α| (resolutions 0.001 … 0.016)".into();
    a.x_log = true;
    a.y_log = true;
    // Whole decades, so the log axis carries labels at every point's level.
    a.y_range = Some((1.0, 100.0));
    a.legend = SeriesLabelPosition::LowerRight;
    let study = |v: &[StudyPoint], x: fn(&StudyPoint) -> f64, p: &mut Panel| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| x(a).total_cmp(&x(b)));
        p.series.push(Series::new(
            "simulated (phase noise only)",
            v.iter().map(|s| (x(s), s.simulated_deg_h)).collect(),
            PALETTE[1],
            Mark::Dots,
        ));
        p.series.push(Series::new(
            "closed form |Ω_q| √(π S_φ(1 Hz))",
            v.iter().map(|s| (x(s), s.closed_form_deg_h)).collect(),
            PALETTE[0],
            Mark::Dashed,
        ));
    };
    study(&r.resolution_study, |s| s.alpha_error.abs(), &mut a);
    let mut b = Panel::new(
        &format!(
            "bias instability against phase noise (alpha_resolution = {})",
            figures::PHASE_SWEEP_RESOLUTION
        ),
        "S_φ(1 Hz) (rad²/Hz)",
        "bias instability (deg/h)",
    );
    b.x_log = true;
    b.y_log = true;
    b.legend = SeriesLabelPosition::LowerRight;
    study(&r.phase_study, |s| s.phase_noise, &mut b);
    draw(
        &dir.join("bias_instability_study.png"),
        (1700, 700),
        2,
        &[a, b],
    )?;
    out.push(Png {
        file: "bias_instability_study.png",
        title: "Bias instability from residual quadrature and phase noise",
        how: format!(
            "Runs of {:.0} s with the NCO phase noise as the only source, at each α resolution \
             (the quadrature that quantized coefficients leave, Ω_q) and at each phase-noise level. \
             The bias instability (three-term fit over τ ≥ {} s) follows |Ω_q| √(π S_φ(1 Hz)): \
             the phase jitter turns residual quadrature into a signal-dependent flicker, the \
             paper's explanation of its bias instability. With exact coefficients (resolution 0) \
             there is no quadrature and no such term (not drawn on the log axis; see the table).",
            r.plan.study_s,
            figures::TAU_MIN_STUDY
        ),
    });
    Ok(out)
}

const RGB_BLACK: plotters::style::RGBColor = plotters::style::RGBColor(0, 0, 0);

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e5 || v.abs() < 1e-3 {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

fn study_rows(v: &[StudyPoint]) -> String {
    let mut s = String::new();
    for p in v {
        let needed = if p.quadrature != 0.0 {
            let b = units::deg_per_h_to_rad_per_s(125.0);
            num((b / p.quadrature).powi(2) / std::f64::consts::PI)
        } else {
            "—".into()
        };
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            p.alpha_resolution,
            num(p.alpha_error),
            num(p.phase_noise),
            num(p.quadrature.to_degrees()),
            p.quadrature_reduction_db,
            num(p.simulated_deg_h),
            num(p.closed_form_deg_h),
            needed
        );
    }
    s
}

/// index.html.
pub fn page(r: &Results, rows: &[Row], pngs: &[Png], wall_s: f64) -> String {
    let mut h = String::new();
    let quick = r.plan.quick;
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>EigenGyro — paper reproduction report</title><style>\
         body{{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;line-height:1.45}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 8px;vertical-align:top}}\
         th{{background:#eee}}.ok{{color:#070;font-weight:bold}}.no{{color:#b00;font-weight:bold}}\
         .quick{{color:#a60;font-weight:bold}}img{{max-width:100%;border:1px solid #ddd}}\
         .banner{{background:#fff3cd;border:1px solid #e0c060;padding:.6em 1em}}small{{color:#555}}\
         </style></head><body>\n<h1>EigenGyro — paper reproduction report</h1>\n"
    );
    if quick {
        let _ = writeln!(
            h,
            "<p class=\"banner\"><b>Quick report</b> (<code>--quick</code>): the noise runs are \
             {:.1} s and {:.1} s instead of an hour and a minute, so the noise figures are marked \
             <i>quick</i> and their tolerances are not claimed.</p>",
            r.plan.long_s, r.plan.study_s
        );
    }
    let _ = writeln!(
        h,
        "<p>The default device (DESIGN.md section 6) against the paper's figures. Every model value \
         is computed from the model — by modal analysis and linear solves, or by running the \
         closed-loop gyro (envelope fidelity) — never written in. Seed {}; report wall time \
         <b>{:.1} s</b> (the computation {:.1} s).</p>",
        r.plan.seed, wall_s, r.wall_s
    );
    h.push_str("<h2>Figures</h2>\n<p><i>input</i>: a parameter the paper gives, shown back; <i>calibrated</i>: a parameter was fitted so the model shows the paper's figure; <i>predicted</i>: computed by the model from other inputs (a test perturbs an input and sees it move).</p>\n<table><tr><th>figure</th><th>kind</th><th>paper</th><th>model</th><th>unit</th><th>tolerance</th><th>holds</th><th>how</th></tr>\n");
    for row in rows {
        let verdict = match (row.quick, row.holds()) {
            (true, ok) => format!(
                "<span class=\"quick\">quick</span> <small>({})</small>",
                if ok { "within" } else { "outside" }
            ),
            (false, true) => "<span class=\"ok\">yes</span>".into(),
            (false, false) => "<span class=\"no\">NO</span>".into(),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}<br><small>{}</small></td><td>{}</td><td><b>{}</b></td><td>{}</td><td>{}</td><td>{}</td><td><small>{}</small></td></tr>",
            esc(row.figure),
            row.kind.name(),
            esc(row.source),
            esc(row.paper),
            num(row.model),
            esc(row.unit),
            esc(&row.tolerance.describe()),
            verdict,
            esc(&row.how)
        );
    }
    h.push_str("</table>\n");
    let _ = writeln!(
        h,
        "<h2>Conventions and method</h2>\n<ul>\
         <li><b>PSDs are one-sided</b> (∫₀^∞ S(f) df is the variance). IEEE Std 952 writes the \
         same models two-sided (half the one-sided value). White rate noise of one-sided PSD S \
         has ARW N = √(S/2) and Allan deviation σ(τ) = N/√τ; the noise-equivalent rate density \
         quoted in (deg/h)/√Hz is √S = √2·N (one-sided), and N in deg/√h is N in (deg/h)·√s over \
         60. Bias instability B is the flicker floor over √(2 ln 2/π) = 0.664.</li>\
         <li><b>Sampling.</b> Each noisy run steps the gyro at {} ms and averages blocks of {} \
         outputs into a {} ms series (an averaging decimator). Point samples every 1 ms would alias \
         the 1 kHz output filter's band into low frequencies and make the sense-current part of \
         the ADEV about √2 too high.</li>\
         <li><b>Reads.</b> The Brownian noise-equivalent rate is the −1/2 line of the Brownian-only \
         ADEV fitted over τ ≥ {} s (where the 250 Hz sense pole and the 1 kHz filter shape σ by \
         less than 0.5 %), evaluated at τ = 1 s. With all noise on, the white part (ARW 0.86 \
         deg/√h: σ = 52 deg/h at 1 s) and the flicker floor (0.664 × 125 = 83 deg/h) are of the \
         same size around τ = 1 s, so no region is one term alone: N and B are read jointly by \
         the library's weighted non-negative three-term fit of σ²(τ) = N²/τ + (0.664 B)² + K²τ/3 \
         over τ ≥ {} s. The plain reads (−1/2 line at the shortest τ, flat minimum / 0.664) are \
         listed for comparison: they are biased by the filters and by the other term.</li>\
         <li><b>Noise sources</b> (gyro::noise_model): Brownian force 4k<sub>B</sub>TC, \
         sense-amplifier current noise {:.3e} A/√Hz, flicker bias {:.1} deg/h, NCO phase noise \
         S_φ(1 Hz) = {:.0e} rad²/Hz; default alpha_resolution 0 (exact coefficients).</li></ul>",
        figures::STEP * 1e3,
        figures::BLOCK,
        figures::TAU0 * 1e3,
        figures::TAU_MIN_READ,
        figures::TAU_MIN_READ,
        gyro::NoiseConfig::default().sense_current_noise,
        dph(gyro::NoiseConfig::default().bias_instability),
        gyro::NoiseConfig::default().nco_phase_noise,
    );
    for p in pngs {
        let _ = writeln!(
            h,
            "<h2>{}</h2>\n<p>{}</p>\n<img src=\"{}\" alt=\"{}\">",
            esc(p.title),
            esc(&p.how),
            p.file,
            esc(p.title)
        );
        if p.file == "fig5b_time_response.png" {
            h.push_str("<table><tr><th>amplitude (deg/s)</th><th>frequency (Hz)</th><th>duration (s)</th><th>gain (fitted)</th><th>phase lag (deg)</th></tr>\n");
            for (s, g, l) in &r.response.segments {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.5}</td><td>{:.3}</td></tr>",
                    s.amplitude_dps, s.frequency_hz, s.duration_s, g, l
                );
            }
            h.push_str("</table>\n");
        }
        if p.file == "bias_instability_study.png" {
            let head = "<tr><th>alpha_resolution</th><th>α error</th><th>S_φ(1 Hz) (rad²/Hz)</th><th>Ω_q (deg/s)</th><th>quadrature reduction (dB)</th><th>B simulated (deg/h)</th><th>B closed form (deg/h)</th><th>S_φ for 125 deg/h (rad²/Hz)</th></tr>\n";
            let _ = writeln!(
                h,
                "<h3>against alpha_resolution</h3><table>{head}{}</table>\
                 <h3>against nco_phase_noise</h3><table>{head}{}</table>\
                 <p>The last column is the phase noise that would make this mechanism alone give \
                 the paper's 125 deg/h at that resolution. The default device takes its 125 deg/h \
                 from the flicker bias (exact coefficients leave no quadrature); with quantized \
                 coefficients the two flicker terms add in variance, B² = B_bias² + (Ω_q)² π S_φ.</p>",
                study_rows(&r.resolution_study),
                study_rows(&r.phase_study)
            );
        }
    }
    let _ = writeln!(
        h,
        "<h2>Runs</h2>\n<p>Long runs: {:.0} s simulated each (Brownian only: {:.1} s wall; all \
         noise: {:.1} s wall), run in parallel; the study: {} runs of {:.0} s. Command: \
         <code>eigengyro report --out DIR{}{}</code> (or <code>cargo xtask report</code>). \
         Report wall time {:.1} s.</p>\n</body></html>",
        r.plan.long_s,
        r.brownian.wall_s,
        r.all_noise.wall_s,
        r.resolution_study.len() + r.phase_study.len(),
        r.plan.study_s,
        if quick { " --quick" } else { "" },
        if r.plan.seed != 1 {
            format!(" --seed {}", r.plan.seed)
        } else {
            String::new()
        },
        wall_s
    );
    h
}
