//! The demo's figure: a PNG with two panels over time, the true yaw rate against the
//! gyro's estimate (deg/s), and their difference (deg/s). With noise on the raw estimate is
//! a band of white rate noise, so each panel also shows its centred 10 ms moving average
//! ([`MEAN_WINDOW`]), which follows the truth visibly.
//!
//! Drawn with `plotters`' bitmap backend on the shared [`canvas`](crate::commands::canvas)
//! (embedded font, no system font library).

use std::path::Path;

use plotters::prelude::*;

pub use crate::commands::canvas::PlotError;
use crate::commands::canvas::{canvas, draw_error, FONT};

/// The figure's size in pixels.
pub const SIZE: (u32, u32) = (1400, 950);

/// The true yaw rate: wide and light so that the estimate stays visible on top.
/// (The legend of the upper panel sits lower right, where the manoeuvre is over and
/// the rate is back near zero.)
const TRUTH: RGBColor = RGBColor(120, 170, 230);
/// The gyro's estimate.
const ESTIMATE: RGBColor = RGBColor(200, 30, 30);
/// The raw estimate under the averaged one.
const ESTIMATE_RAW: RGBColor = RGBColor(240, 170, 170);
/// The error.
const ERROR: RGBColor = RGBColor(40, 40, 40);
/// The raw error under the averaged one.
const ERROR_RAW: RGBColor = RGBColor(190, 190, 190);

/// Width of the centred moving average drawn over the raw series (s).
pub const MEAN_WINDOW: f64 = 0.01;

/// Centred moving average of `y` over `window` seconds (prefix sums; shorter windows at the
/// ends).
fn moving_mean(time: &[f64], y: &[f64], window: f64) -> Vec<f64> {
    let mut prefix = Vec::with_capacity(y.len() + 1);
    prefix.push(0.0);
    for v in y {
        prefix.push(prefix[prefix.len() - 1] + v);
    }
    let (mut lo, mut hi) = (0usize, 0usize);
    time.iter()
        .map(|&t| {
            while lo < time.len() && time[lo] < t - 0.5 * window {
                lo += 1;
            }
            while hi < time.len() && time[hi] <= t + 0.5 * window {
                hi += 1;
            }
            (prefix[hi] - prefix[lo]) / (hi - lo).max(1) as f64
        })
        .collect()
}

/// The series to draw, all in display units.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Time (s).
    pub time: &'a [f64],
    /// The true yaw rate (deg/s).
    pub truth: &'a [f64],
    /// The gyro's estimate (deg/s).
    pub estimate: &'a [f64],
    /// `estimate − truth` (deg/s).
    pub error: &'a [f64],
}

/// Labels of the figure.
#[derive(Debug, Clone)]
pub struct Labels {
    /// Title of the upper panel.
    pub title: String,
    /// Title of the lower panel.
    pub error_title: String,
}

/// `[lo, hi]` of the values with a margin of 8 % of the span (a tiny span around
/// the value when all are equal).
fn range(values: &[&[f64]]) -> (f64, f64) {
    let (lo, hi) = values
        .iter()
        .flat_map(|v| v.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.08 * span
    } else {
        1e-9_f64.max(lo.abs() * 1e-3)
    };
    (lo - pad, hi + pad)
}

/// Draw the figure to `path` (PNG).
pub fn draw(path: &Path, s: Series<'_>, labels: &Labels) -> Result<(), PlotError> {
    let n = s.time.len();
    if n == 0 || s.truth.len() != n || s.estimate.len() != n || s.error.len() != n {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            title: "lane change (the series are empty or differ in length)".into(),
        });
    }
    let fail = |e: &dyn std::fmt::Display| draw_error(path, e);
    let root = canvas(path, SIZE)?;
    let (upper, lower) = root.split_vertically(SIZE.1 * 58 / 100);
    let (t0, t1) = (s.time[0], s.time[n - 1].max(s.time[0] + 1e-12));

    let (lo, hi) = range(&[s.truth, s.estimate]);
    let mut chart = ChartBuilder::on(&upper)
        .caption(&labels.title, (FONT, 28))
        .margin(18)
        .x_label_area_size(52)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("yaw rate (deg/s)")
        .label_style((FONT, 20))
        .axis_desc_style((FONT, 22))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| fail(&e))?;
    let points =
        |y: &[f64]| -> Vec<(f64, f64)> { s.time.iter().copied().zip(y.iter().copied()).collect() };
    chart
        .draw_series(LineSeries::new(
            points(s.estimate),
            ESTIMATE_RAW.stroke_width(1),
        ))
        .map_err(|e| fail(&e))?
        .label("gyro estimate (EigenGyro.rate_estimate)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 30, y)], ESTIMATE_RAW.stroke_width(3)));
    chart
        .draw_series(LineSeries::new(points(s.truth), TRUTH.stroke_width(6)))
        .map_err(|e| fail(&e))?
        .label("true yaw rate (VehicleYaw.yaw_rate)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 30, y)], TRUTH.stroke_width(6)));
    let mean = moving_mean(s.time, s.estimate, MEAN_WINDOW);
    chart
        .draw_series(LineSeries::new(points(&mean), ESTIMATE.stroke_width(2)))
        .map_err(|e| fail(&e))?
        .label("gyro estimate, 10 ms moving average")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 30, y)], ESTIMATE.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 20))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| fail(&e))?;

    let (elo, ehi) = range(&[s.error]);
    let mut chart = ChartBuilder::on(&lower)
        .caption(&labels.error_title, (FONT, 24))
        .margin(18)
        .x_label_area_size(52)
        .y_label_area_size(90)
        .build_cartesian_2d(t0..t1, elo..ehi)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("error (deg/s)")
        .label_style((FONT, 20))
        .axis_desc_style((FONT, 22))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| fail(&e))?;
    chart
        .draw_series(LineSeries::new(points(s.error), ERROR_RAW.stroke_width(1)))
        .map_err(|e| fail(&e))?
        .label("estimate − truth")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 30, y)], ERROR_RAW.stroke_width(3)));
    let mean = moving_mean(s.time, s.error, MEAN_WINDOW);
    chart
        .draw_series(LineSeries::new(points(&mean), ERROR.stroke_width(2)))
        .map_err(|e| fail(&e))?
        .label("10 ms moving average")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 30, y)], ERROR.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 20))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_mean_is_a_centred_boxcar() {
        let t: Vec<f64> = (0..11).map(|k| k as f64).collect();
        let y: Vec<f64> = t.iter().map(|x| 2.0 * x).collect();
        // Window 2 s: a linear function is its own centred mean away from the ends.
        let m = moving_mean(&t, &y, 2.0);
        for k in 1..10 {
            assert!((m[k] - y[k]).abs() < 1e-12, "{k}: {}", m[k]);
        }
        // At the ends the window is cut: mean of y[0], y[1].
        assert!((m[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ranges_have_a_margin_and_survive_flat_data() {
        let (lo, hi) = range(&[&[0.0, 10.0], &[5.0]]);
        assert!((lo + 0.8).abs() < 1e-12 && (hi - 10.8).abs() < 1e-12);
        let (lo, hi) = range(&[&[2.0, 2.0]]);
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn draws_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let truth: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
        let est: Vec<f64> = t.iter().map(|t| (3.0 * (t - 0.01)).sin()).collect();
        let err: Vec<f64> = est.iter().zip(&truth).map(|(a, b)| a - b).collect();
        let labels = Labels {
            title: "test".into(),
            error_title: "error".into(),
        };
        let series = Series {
            time: &t,
            truth: &truth,
            estimate: &est,
            error: &err,
        };
        draw(&path, series, &labels).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert!(matches!(
            draw(
                &path,
                Series {
                    time: &[],
                    ..series
                },
                &labels
            ),
            Err(PlotError::Empty { .. })
        ));
    }
}
