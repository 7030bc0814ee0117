//! The benchmark problems, their reference solutions and error measures.
//!
//! | problem | span | tolerances (main line) | reference |
//! |---|---|---|---|
//! | Van der Pol `μ = 1000`, `y₀ = (2, 0)` | `[0, 3000]` | `rtol = atol = 1e-6` | pinned [`VDP_3000`] (see `reference`) |
//! | Robertson, `y₀ = (1, 0, 0)` | `[0, 4e10]` | `rtol = 1e-6`, `atol = (1e-8, 1e-14, 1e-8)` | pinned [`ROBER_4E10`] |
//! | open-loop carrier gyroscope | `[0, 2 ms]` | `rtol = 1e-8`, `atol = 1e-11` | matrix exponential, every run |
//!
//! # The gyroscope
//! [`Gyro`] is [`solver::ode::problems::OpenLoopGyro`], shared with the closed-loop benchmark
//! of `solver` as its peer: the equations, both references and the phasor error measure are
//! documented there.
//!
//! # Error measures (at the end point)
//! - Van der Pol, Robertson: `maxᵢ |yᵢ − refᵢ| / |refᵢ|` (componentwise relative).
//! - Gyroscope: the relative error of each oscillator's phasor,
//!   `maxₖ |(Δqₖ, Δvₖ/ω₀)| / |(qₖ, vₖ/ω₀)|` (a plain componentwise error would blow up at a
//!   zero crossing).

pub use solver::ode::problems::OpenLoopGyro as Gyro;

/// Van der Pol μ = 1000 at t = 3000, recomputed by `solver-bench reference` (see README):
/// our DOP853 at rtol = atol = 1e-12, 1e-13 and 1e-14 agrees with itself to 3e-13 in y₁ and
/// 3e-16 in y₂, russell's DoPri8 at 1e-13 with it to 1e-14 and 5e-14; both Radau5 codes at
/// 1e-13 are 5e-11 and 1e-13 off. Uncertainty ≲ 1e-12 in y₁, 1e-15 in y₂.
pub const VDP_3000: [f64; 2] = [-1.510_606_936_744, 1.178_380_000_731e-3];

/// Robertson at t = 4e10, recomputed by `solver-bench reference`: our Radau5 at rtol = 1e-12
/// (atol as in [`rober_atol`]); russell's Radau5 at 1e-10…1e-12 agrees to 5e-8 relative in
/// y₁, y₂, and the same run to t = 1e11 matches Hairer's published value to 1.1e-9.
pub const ROBER_4E10: [f64; 3] = [
    5.208_345_175_6e-8,
    2.083_338_177_5e-13,
    9.999_999_479_163_4e-1,
];

/// Van der Pol oscillator parameter.
pub const MU: f64 = 1000.0;

/// Absolute tolerances for Robertson at relative tolerance `rtol`:
/// `rtol · (1e-2, 1e-8, 1e-2)`, i.e. the usual `(1e-8, 1e-14, 1e-8)` at `rtol = 1e-6`.
pub fn rober_atol(rtol: f64) -> [f64; 3] {
    [1e-2 * rtol, 1e-8 * rtol, 1e-2 * rtol]
}

/// Robertson's `y₂` is scaled by this factor for the peer that only takes a scalar `atol`
/// (russell): with `z₂ = S y₂` the weight `atol + rtol |z₂|` equals `S (atol/S + rtol |y₂|)`,
/// so a scalar `atol = 1e-8` on `z` is exactly the per-component `(1e-8, 1e-14, 1e-8)` on `y`.
pub const ROBER_Y2_SCALE: f64 = 1e6;

/// Componentwise relative error `maxᵢ |yᵢ − refᵢ| / |refᵢ|`.
pub fn rel_error(y: &[f64], reference: &[f64]) -> f64 {
    y.iter()
        .zip(reference)
        .map(|(a, r)| (a - r).abs() / r.abs())
        .fold(0.0, f64::max)
}
