//! The work budget of one communication step ([`Work`]): what each kind of internal work
//! costs, in units that do not depend on the machine, so that a budget bounds the time of
//! a step and the same step from the same state stops at the same point everywhere.
//!
//! The unit is one evaluation of the model's right-hand side with its coefficients held
//! (about 0.05 µs on a 2020s x86-64 core); a budget is given in *internal steps* of
//! [`WORK_UNITS_PER_STEP`] units, the work of one attempted step of the adaptive integrator
//! (DOP853: 12 evaluations). Every other kind of work is charged its measured multiple
//! (release build, one core, the model's default parameters unless stated):
//!
//! | work | time | charged (units) |
//! |---|---|---|
//! | evaluation, coefficients held (carrier) | 0.047 µs | 1 |
//! | evaluation, inputs ramping (carrier 0.072 µs, envelope 0.08 µs) | | 2 |
//! | exponential substep with its operator cached (2–3 evaluations, 4 matrix–vector products) | 0.24 µs | its evaluations + [`ATTEMPT`] |
//! | operator build: 28 evaluations, φ₁ and φ₂ of a 14 × 14 matrix (14 + 3s products for `s` doublings: 6.9 µs at s = 0, 20.7 µs at s = 11, 1.3 ms at s = 1000) | | its evaluations + [`PRODUCT`] per product + [`BUILD`] |
//! | fast-path operator build (linearization, block-triangular φs: ~18 µs) | | [`FAST_BUILD`] + [`PRODUCT`] per product |
//! | fast-path interval | | [`FAST_INTERVAL`] |
//! | noise-grid segment (the next noise sample and its terms) | 0.05 µs | [`SEGMENT`] |
//! | one call of the adaptive integrator (set-up, initial step) | | its evaluations + [`CALL`] |

use crate::error::GyroError;
use solver::ode::exponential::ExponentialWork;

/// The default budget of a communication step in internal steps (the FMU's
/// `max_internal_steps`): a step that runs out of it took 0.14–0.21 s on one core of the
/// reference machine (2 cores, load 5), whatever the configuration; ordinary steps spend
/// a small fraction of it (the `work_budget` tests print the margins).
pub const DEFAULT_MAX_INTERNAL_STEPS: u64 = 200_000;

/// Units of one internal step (the unit of the budget): one attempted DOP853 step.
pub const WORK_UNITS_PER_STEP: u64 = 12;

/// Units per evaluation of a right-hand side whose inputs ramp over the step (the
/// coefficients formed at every evaluation, not held).
pub(super) const RAMPED_EVALUATION: u64 = 2;

/// Units of an exponential attempt besides its evaluations (its matrix–vector products).
pub(super) const ATTEMPT: u64 = 4;

/// Units of one `14 × 14` matrix product of an operator build (0.42 µs measured).
pub(super) const PRODUCT: u64 = 10;

/// Units of an operator build besides its evaluations and products (balancing, scaling).
pub(super) const BUILD: u64 = 20;

/// Units of a fast-path operator build besides its matrix products (the linearization:
/// steady state, Jacobian, derivatives).
pub(super) const FAST_BUILD: u64 = 100;

/// Units of one fast-path interval (the transition applied, the remainder bound).
pub(super) const FAST_INTERVAL: u64 = 6;

/// Units of a noise-grid segment.
pub(super) const SEGMENT: u64 = 2;

/// Units of one call of the adaptive integrator besides its evaluations.
pub(super) const CALL: u64 = 4;

/// What one communication step may still spend, in units (see the module docs).
#[derive(Debug, Clone, Copy)]
pub(super) struct Work {
    /// The budget as given (internal steps), for the message.
    limit: u64,
    /// Units left.
    pub(super) left: u64,
    /// Units spent beyond the budget by the operation during which it ran out.
    over: u64,
}

impl Work {
    pub(super) const UNLIMITED: Work = Work {
        limit: u64::MAX,
        left: u64::MAX,
        over: 0,
    };

    /// A budget of `steps` internal steps.
    pub(super) fn steps(steps: u64) -> Work {
        Work {
            limit: steps,
            left: steps.saturating_mul(WORK_UNITS_PER_STEP),
            over: 0,
        }
    }

    /// Spend `n` units at `reached` seconds into the step, or fail if fewer are left
    /// (`n` may be a count computed in floating point, even an enormous one).
    pub(super) fn take(&mut self, n: f64, reached: f64) -> Result<(), GyroError> {
        if n > self.left as f64 {
            return Err(self.exhausted(reached));
        }
        self.left = self.left.saturating_sub(n as u64);
        Ok(())
    }

    /// Spend what was done (`units`, already spent), failing at `reached` if that was
    /// more than was left.
    pub(super) fn spent(&mut self, units: u64, reached: f64) -> Result<(), GyroError> {
        if units > self.left {
            self.over = units - self.left;
            self.left = 0;
            return Err(self.exhausted(reached));
        }
        self.left -= units;
        Ok(())
    }

    /// The units of the exponential propagator's work between `before` and `after` with
    /// `builds` operator builds, `per_eval` units for each evaluation.
    pub(super) fn exponential(
        before: ExponentialWork,
        after: ExponentialWork,
        builds: u64,
        per_eval: u64,
    ) -> u64 {
        let evals = after.rhs_evals - before.rhs_evals;
        let products = after.matrix_products - before.matrix_products;
        let attempts = after.attempts - before.attempts;
        evals * per_eval + attempts * ATTEMPT + products * PRODUCT + builds * BUILD
    }

    /// Units spent so far (with what the last operation overran).
    pub(super) fn used(&self) -> u64 {
        (self.limit.saturating_mul(WORK_UNITS_PER_STEP) - self.left).saturating_add(self.over)
    }

    #[cold]
    pub(super) fn exhausted(&self, reached: f64) -> GyroError {
        GyroError::WorkLimit {
            limit: self.limit,
            reached,
        }
    }
}
