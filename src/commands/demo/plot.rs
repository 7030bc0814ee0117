//! The demo's figure: a PNG with two panels over time, the true yaw rate against the
//! gyro's estimate (deg/s), and their difference (deg/s). With noise on the raw estimate is
//! a band of white rate noise, so each panel also shows its centred 10 ms moving average
//! ([`MEAN_WINDOW`]), which follows the truth visibly.
//!
//! Drawn as two [`Panel`]s of the figures module the report uses
//! ([`plots`](crate::commands::plots)).

use std::path::Path;

use plotters::prelude::{RGBColor, SeriesLabelPosition};

pub use crate::commands::plots::PlotError;
use crate::commands::plots::{self, Mark, Panel};

/// The figure's size in pixels.
pub const SIZE: (u32, u32) = (1400, 950);

/// The true yaw rate: wide and light so that the estimate stays visible on top.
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

/// Draw the figure to `path` (PNG).
pub fn draw(path: &Path, s: Series<'_>, labels: &Labels) -> Result<(), PlotError> {
    let n = s.time.len();
    if n == 0 || s.truth.len() != n || s.estimate.len() != n || s.error.len() != n {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            title: "lane change (the series are empty or differ in length)".into(),
        });
    }
    let span = Some((s.time[0], s.time[n - 1].max(s.time[0] + 1e-12)));
    // Raw traces one pixel wide (wider lines spike at the noise's zigzags), drawn first.
    let line = |label: &str, y: &[f64], color: RGBColor, width: u32| plots::Series {
        width,
        ..plots::Series::new(
            label,
            s.time.iter().copied().zip(y.iter().copied()).collect(),
            color,
            Mark::Line,
        )
    };
    let mut upper = Panel::new(&labels.title, "time (s)", "yaw rate (deg/s)");
    upper.x_range = span;
    // Lower right: the manoeuvre is over there and the rate back near zero.
    upper.legend = SeriesLabelPosition::LowerRight;
    upper.series = vec![
        line(
            "gyro estimate (EigenGyro.rate_estimate)",
            s.estimate,
            ESTIMATE_RAW,
            1,
        ),
        line("true yaw rate (VehicleYaw.yaw_rate)", s.truth, TRUTH, 6),
        line(
            "gyro estimate, 10 ms moving average",
            &moving_mean(s.time, s.estimate, MEAN_WINDOW),
            ESTIMATE,
            2,
        ),
    ];
    let mut lower = Panel::new(&labels.error_title, "time (s)", "error (deg/s)");
    lower.x_range = span;
    lower.series = vec![
        line("estimate − truth", s.error, ERROR_RAW, 1),
        line(
            "10 ms moving average",
            &moving_mean(s.time, s.error, MEAN_WINDOW),
            ERROR,
            2,
        ),
    ];
    plots::draw(path, SIZE, 1, &[upper, lower])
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
