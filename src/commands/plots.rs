//! The PNG figures of `report` and `demo`: a grid of panels of lines, markers and error bars
//! on linear or logarithmic axes, drawn with `plotters`' bitmap backend on the shared
//! [`canvas`](crate::commands::canvas) (embedded DejaVu Sans: no system font library).

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

pub use crate::commands::canvas::PlotError;
use crate::commands::canvas::{canvas, draw_error, FONT};

/// Series colours, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line.
    Line,
    /// A dashed line.
    Dashed,
    /// Circles.
    Dots,
}

/// One series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// Points (non-finite ones, and non-positive ones on log axes, are skipped).
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Style.
    pub mark: Mark,
    /// Vertical error bars `(x, lo, hi)` drawn with the series.
    pub bars: Vec<(f64, f64, f64)>,
    /// Line width in pixels (1 for dense noisy traces: wider lines are polygons whose
    /// miter joins spike at sharp zigzags).
    pub width: u32,
}

impl Series {
    /// A series without error bars.
    pub fn new(label: &str, points: Vec<(f64, f64)>, color: RGBColor, mark: Mark) -> Self {
        Series {
            label: label.to_owned(),
            points,
            color,
            mark,
            bars: Vec::new(),
            width: 2,
        }
    }
}

/// One panel.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// Horizontal axis label (with unit).
    pub x_desc: String,
    /// Vertical axis label (with unit).
    pub y_desc: String,
    /// Logarithmic horizontal axis.
    pub x_log: bool,
    /// Logarithmic vertical axis.
    pub y_log: bool,
    /// Fixed horizontal range (else from the data, with a margin).
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range (else from the data).
    pub y_range: Option<(f64, f64)>,
    /// The series.
    pub series: Vec<Series>,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

impl Panel {
    /// A linear panel with the legend upper right.
    pub fn new(title: &str, x_desc: &str, y_desc: &str) -> Self {
        Panel {
            title: title.to_owned(),
            x_desc: x_desc.to_owned(),
            y_desc: y_desc.to_owned(),
            x_log: false,
            y_log: false,
            x_range: None,
            y_range: None,
            series: Vec::new(),
            legend: SeriesLabelPosition::UpperRight,
        }
    }
}

/// An axis label: five significant digits without trailing zeros, exponent form for very
/// large or small magnitudes.
fn tick(v: &f64) -> String {
    let v = *v;
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.0e}");
    }
    let digits = (4 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

fn usable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// Data range of one axis with a margin (8 % of the span, or a factor on a log axis).
fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| usable(*v, log))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.06).max(0.05);
        Some((10f64.powf(l - pad), 10f64.powf(h + pad)))
    } else {
        let span = hi - lo;
        let pad = if span > 0.0 {
            0.08 * span
        } else {
            1e-9_f64.max(lo.abs() * 1e-3)
        };
        Some((lo - pad, hi + pad))
    }
}

/// Draw `panels` in a grid of `cols` columns to `path` (PNG) of `size` pixels.
pub fn draw(path: &Path, size: (u32, u32), cols: usize, panels: &[Panel]) -> Result<(), PlotError> {
    let fail = |e: &dyn std::fmt::Display| draw_error(path, e);
    let root = canvas(path, size)?;
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let xs = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0));
        // Only points that can be drawn set the vertical range.
        let xl = panel.x_log;
        let ys = panel
            .series
            .iter()
            .flat_map(|s| {
                s.points
                    .iter()
                    .filter(move |p| usable(p.0, xl))
                    .map(|p| p.1)
                    .chain(
                        s.bars
                            .iter()
                            .filter(move |b| usable(b.0, xl))
                            .flat_map(|b| [b.1, b.2]),
                    )
            })
            .collect::<Vec<_>>();
        let empty = || PlotError::Empty {
            path: path.to_path_buf(),
            title: panel.title.clone(),
        };
        let (x0, x1) = match panel.x_range {
            Some(r) => r,
            None => range(xs, panel.x_log).ok_or_else(empty)?,
        };
        let (y0, y1) = match panel.y_range {
            Some(r) => r,
            None => range(ys.into_iter(), panel.y_log).ok_or_else(empty)?,
        };
        let r = match (panel.x_log, panel.y_log) {
            (false, false) => on(
                area,
                panel,
                RangedCoordf64::from(x0..x1),
                RangedCoordf64::from(y0..y1),
            ),
            (true, false) => on(
                area,
                panel,
                (x0..x1).log_scale(),
                RangedCoordf64::from(y0..y1),
            ),
            (false, true) => on(
                area,
                panel,
                RangedCoordf64::from(x0..x1),
                (y0..y1).log_scale(),
            ),
            (true, true) => on(area, panel, (x0..x1).log_scale(), (y0..y1).log_scale()),
        };
        r.map_err(|m| draw_error(path, &m))?;
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

fn on<X, Y>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    p: &Panel,
    x: X,
    y: Y,
) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
    Y::CoordDescType: ValueFormatter<f64> + Ranged<ValueType = f64>,
{
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 24))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(86)
        .build_cartesian_2d(x, y)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(9)
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;
    let (xl, yl) = (p.x_log, p.y_log);
    for s in &p.series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&(a, b)| usable(a, xl) && usable(b, yl))
            .collect();
        let color = s.color;
        let w = s.width;
        let drawn = match s.mark {
            Mark::Line => chart
                .draw_series(LineSeries::new(pts, color.stroke_width(w)))
                .map_err(|x| e(&x))?,
            Mark::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, color.stroke_width(w)))
                .map_err(|x| e(&x))?,
            Mark::Dots => chart
                .draw_series(
                    pts.iter()
                        .map(|&c| Circle::new(c, 5, color.filled()).into_dyn()),
                )
                .map_err(|x| e(&x))?,
        };
        if !s.label.is_empty() {
            let mark = s.mark;
            drawn
                .label(s.label.as_str())
                .legend(move |(a, b)| match mark {
                    Mark::Dots => Circle::new((a + 12, b), 5, color.filled()).into_dyn(),
                    _ => PathElement::new([(a, b), (a + 26, b)], color.stroke_width(w.max(2)))
                        .into_dyn(),
                });
        }
        if !s.bars.is_empty() {
            chart
                .draw_series(
                    s.bars
                        .iter()
                        .filter(|b| usable(b.0, xl) && usable(b.1, yl) && usable(b.2, yl))
                        .map(|&(a, lo, hi)| PathElement::new([(a, lo), (a, hi)], color.mix(0.7))),
                )
                .map_err(|x| e(&x))?;
        }
    }
    if p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(p.legend.clone())
            .label_font((FONT, 17))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_compact() {
        assert_eq!(tick(&-800.0), "-800");
        assert_eq!(tick(&3.1495), "3.1495");
        assert_eq!(tick(&0.001), "0.001");
        assert_eq!(tick(&1e-10), "1e-10");
        assert_eq!(tick(&0.0), "0");
    }

    #[test]
    fn ranges_pad_and_skip_unusable_values() {
        let (lo, hi) = range([0.0, 10.0, f64::NAN].into_iter(), false).unwrap();
        assert!((lo + 0.8).abs() < 1e-12 && (hi - 10.8).abs() < 1e-12);
        let (lo, hi) = range([-1.0, 1.0, 100.0].into_iter(), true).unwrap();
        assert!(lo < 1.0 && lo > 0.5 && hi > 100.0 && hi < 200.0);
        assert!(range([-1.0, 0.0].into_iter(), true).is_none());
    }

    #[test]
    fn draws_linear_and_log_panels() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let pts: Vec<(f64, f64)> = (1..50).map(|k| (k as f64, 1.0 / k as f64)).collect();
        let mut a = Panel::new("lin", "x (s)", "y (1)");
        a.series
            .push(Series::new("line", pts.clone(), PALETTE[0], Mark::Line));
        let mut b = Panel::new("log", "x (s)", "y (1)");
        b.x_log = true;
        b.y_log = true;
        let mut s = Series::new("dots", pts, PALETTE[1], Mark::Dots);
        s.bars = vec![(2.0, 0.4, 0.6)];
        b.series.push(s);
        draw(&path, (800, 400), 2, &[a, b]).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
        let empty = Panel::new("none", "x", "y");
        assert!(matches!(
            draw(&path, (400, 300), 1, &[empty]),
            Err(PlotError::Empty { .. })
        ));
    }
}
