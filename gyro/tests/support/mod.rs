//! What the envelope tests share: the deviation of two output sequences relative to the full
//! scales a test chooses.

use gyro::Outputs;

/// Largest deviation between the demodulated outputs of `a` and `b`: the sense pair relative
/// to `full_sense`, the drive amplitude relative to `full_drive`.
pub fn max_rel_diff(a: &[Outputs], b: &[Outputs], full_sense: f64, full_drive: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            ((x.i_sense_inphase - y.i_sense_inphase).abs() / full_sense)
                .max((x.i_sense_quadrature - y.i_sense_quadrature).abs() / full_sense)
                .max((x.i_drive_amplitude - y.i_drive_amplitude).abs() / full_drive)
        })
        .fold(0.0, f64::max)
}
