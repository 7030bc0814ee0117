//! The histograms of a study: one PNG per figure, `hist_<figure>.png`, drawn as a step
//! outline with [`plots`](crate::commands::plots), the criterion's bounds as dashed lines.

use std::path::Path;

use gyro::population::table::Row;
use gyro::population::Spec;

use crate::commands::plots::{self, Mark, Panel, Series, PALETTE};

use super::error::PopulationError;

/// Bin edges and counts of `v` (finite, non-empty): `⌈√n⌉` bins clamped to [5, 50] over
/// `[min, max]`, or one bin of width 1e-9 relative around a constant.
pub fn bins(v: &[f64]) -> (Vec<f64>, Vec<u64>) {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if hi <= lo {
        let w = (lo.abs() * 1e-9).max(f64::MIN_POSITIVE);
        return (vec![lo - w, lo + w], vec![v.len() as u64]);
    }
    let k = ((v.len() as f64).sqrt().ceil() as usize).clamp(5, 50);
    let width = (hi - lo) / k as f64;
    let mut counts = vec![0u64; k];
    for &x in v {
        let j = (((x - lo) / width) as usize).min(k - 1);
        counts[j] += 1;
    }
    let edges = (0..=k).map(|j| lo + width * j as f64).collect();
    (edges, counts)
}

/// Draw every figure's histogram (figures without a finite value are skipped).
pub fn draw_all(dir: &Path, spec: &Spec, rows: &[Row]) -> Result<(), PopulationError> {
    for (j, fig) in spec.figures().iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.figures.as_ref().map(|f| f[j]))
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        let (edges, counts) = bins(&v);
        let mut outline = vec![(edges[0], 0.0)];
        for (k, &c) in counts.iter().enumerate() {
            outline.push((edges[k], c as f64));
            outline.push((edges[k + 1], c as f64));
        }
        outline.push((edges[edges.len() - 1], 0.0));
        let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
        let unit = if fig.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", fig.unit)
        };
        let mut panel = Panel::new(
            &format!("{}: {} of {} devices", fig.key, v.len(), rows.len()),
            &format!("{}{unit}", fig.key),
            "devices",
        );
        panel.y_range = Some((0.0, top));
        panel
            .series
            .push(Series::new("", outline, PALETTE[0], Mark::Line));
        let (lo, hi) = (edges[0], edges[edges.len() - 1]);
        let span = hi - lo;
        let mut x_range = (lo - 0.05 * span, hi + 0.05 * span);
        if let Some((k, c)) = spec
            .criteria
            .iter()
            .enumerate()
            .find(|(_, c)| c.figure.key == fig.key)
        {
            let passed = rows
                .iter()
                .filter(|r| r.figures.is_some() && r.passed[k])
                .count();
            let label = format!(
                "pass [{:?}, {:?}]: {:.1} %",
                c.low,
                c.high,
                100.0 * passed as f64 / rows.len().max(1) as f64
            );
            // Bounds within a few spans of the data are drawn (and widen the axis).
            let near = |b: f64| b.is_finite() && b > lo - 3.0 * span && b < hi + 3.0 * span;
            let mut drawn = false;
            for b in [c.low, c.high].into_iter().filter(|&b| near(b)) {
                x_range = (
                    x_range.0.min(b - 0.02 * span),
                    x_range.1.max(b + 0.02 * span),
                );
                let l = if drawn { "" } else { label.as_str() };
                panel.series.push(Series::new(
                    l,
                    vec![(b, 0.0), (b, top)],
                    PALETTE[1],
                    Mark::Dashed,
                ));
                drawn = true;
            }
            if !drawn {
                panel.title = format!("{} ({label})", panel.title);
            }
        }
        if span > 0.0 {
            panel.x_range = Some(x_range);
        }
        plots::draw(
            &dir.join(format!("hist_{}.png", fig.key)),
            (900, 560),
            1,
            &[panel],
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_hold_every_value() {
        let v: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let (e, c) = bins(&v);
        assert_eq!(c.len(), 10);
        assert_eq!(e.len(), 11);
        assert_eq!(c.iter().sum::<u64>(), 100);
        let (e, c) = bins(&[2.0, 2.0]);
        assert_eq!(c, [2]);
        assert!(e[0] < 2.0 && e[1] > 2.0);
    }
}
