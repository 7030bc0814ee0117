//! Population studies: Monte-Carlo yield of the gyroscope over fabrication variation, with
//! eigenmode operation or without it.
//!
//! # The spec
//! A [`Spec`] (TOML, [`spec`]) names the number of devices, a seed, the operation, an
//! optional noisy run per device, a distribution or a fixed value for any parameter of the
//! named table ([`contract::CONTRACT`](crate::contract::CONTRACT), the FMU's names) and
//! criteria `figure = [low, high]` on the figures of `eigengyro analyze --json`
//! ([`figures`]). Parameters not named keep their defaults.
//!
//! # Distributions ([`distribution`])
//! Each draw takes one uniform `u ∈ (0, 1)` (52 random bits, offset by half a step, so never
//! 0 or 1) through the inverse CDF, so every parameter consumes exactly one value of the
//! device's stream:
//!
//! ```text
//! normal = [μ, σ]                    x = μ + σ Φ⁻¹(u)
//! uniform = [a, b]                   x = a + (b − a) u
//! lognormal = [m, s]                 x = m exp(s Φ⁻¹(u))        (median m, σ of ln x)
//! truncated_normal = [μ, σ, a, b]    x = μ + σ Φ⁻¹(Φ(α) + u (Φ(β) − Φ(α))),  α, β = (a, b − μ)/σ
//! a number                           x fixed (no draw)
//! ```
//!
//! `Φ⁻¹` is Acklam's rational approximation refined by one Halley step on `Φ` (computed from
//! `erfc`), accurate to a few ulp; the truncated normal works in the lower tail
//! (mirroring an interval above the mean) so that `Φ` differences keep their relative
//! accuracy far out.
//!
//! # The random stream of device `i` ([`stream`])
//! Device `i` draws from a PCG-64 generator whose 128-bit state and stream are four
//! successive SplitMix64 outputs started from `SplitMix64(seed) ⊕ i`. It depends on
//! `(seed, i)` alone, so any device can be recomputed by itself and a study's results do not
//! depend on the thread count or on sharding. The parameters are drawn in the order of the
//! parameter table (not the order of the TOML file); then one more 64-bit value, shifted to
//! 53 bits, seeds the device's noise sources.
//!
//! # The per-device pipeline ([`pipeline`])
//! 1. Draw the parameters into the default [`Config`](super::Config) and validate it; an
//!    invalid device (say a drawn `Q ≤ 0`) is a failed row carrying the error's message.
//! 2. Modal analysis and calibration as the interface does it ([`calibrate_for`]): with
//!    `operation = "eigenmode"` the closed-form `α_in`, `α_out` rounded to
//!    `alpha_resolution`, and the tuning gain for them rounded to `tuning_gain_resolution`
//!    and clipped to `tuning_gain_limit`; with `operation = "conventional"` see
//!    [`conventional`].
//! 3. Every figure of [`analyze`](super::analysis::analyze) at that calibration
//!    ([`analyze_calibrated`](super::analysis::analyze_calibrated)).
//! 4. With `noise_seconds > 0`, a noisy closed-loop run: envelope fidelity, every noise source
//!    on at its configured level, seeded from `(seed, i)`, at zero rate, stepped and read as
//!    [`zero_rate`](super::zero_rate) says (0.1 ms steps averaged into a 1 ms series; ARW and
//!    bias instability from the three-term Allan fit over τ ≥ 0.25 s).
//! 5. Each criterion passes when `low ≤ figure ≤ high`; a device passes when it did not fail
//!    and passes every criterion.
//!
//! # Conventional operation ([`conventional`])
//! The same device on its physical electrode axes, `α_in = α_out = 1` (coefficients 1 and 0),
//! with frequency tuning only: the tuning gain minimizes the split of the pair for that
//! feedback direction. In the modal coordinates of the gyroscopic pair `(d, s)` the tuned
//! stiffness is `Λ − x p qᵀ` with `x = g k_ref`, `p = Φᵀu_in`, `q = Φᵀu_out`, whose eigenvalue
//! split obeys
//!
//! ```text
//! (Δλ)² = (λ_d − λ_s − x A)² + 4 x² B,    A = p_d q_d − p_s q_s,   B = p_d q_s p_s q_d,
//! x* = A (λ_d − λ_s) / (A² + 4B),          g = x* / k_ref,
//! ```
//!
//! (for `u_in = u_out`, `x* = (λ_d − λ_s)(p_d² − p_s²)/(p_d² + p_s²)²`, and the residual split is
//! `|λ_d − λ_s| · 2|p_d p_s|/(p_d² + p_s²)`: for the 2-DOF device `Δλ₀ |sin 2ψ|` at a
//! misalignment `ψ`, which no tuning removes). The gain is then rounded and clipped as in
//! eigenmode operation.
//!
//! # Summary ([`summary`])
//! `yield` is the fraction of all devices that pass; `yield_by_criterion` the fraction that
//! meets each criterion (failed devices count as not meeting it); `percentiles` are p5, p50,
//! p95 of each figure over the devices that did not fail (linear interpolation between order
//! statistics, numpy's default), `null` where no finite value exists.
//!
//! # The table ([`table`])
//! `devices.csv`: one row per device in index order: `index`, `param.<name>` per spec'd
//! parameter, one column per figure, `pass.<figure>` per criterion, `pass`, `failure`.
//! Numbers are written with Rust's shortest round-trip form (`{:?}`), so a table parses back
//! to the same values bit for bit and a merged set of shards is byte-identical to one run.

pub mod conventional;
pub mod distribution;
pub mod figures;
pub mod pipeline;
pub mod spec;
pub mod stream;
pub mod summary;
pub mod table;

pub use pipeline::{evaluate, Device, DeviceError};
pub use spec::{FixError, Operation, SetBy, Spec, SpecError};
pub use summary::Summary;
pub use table::{Row, TableError};

#[cfg(doc)]
use crate::calibrate::calibrate_for;
