//! Step-size control and the step loop shared by the explicit Runge–Kutta methods
//! (`Dopri5`, `Dop853`).
//!
//! # PI control
//! After a step of size `h` with weighted error norm `err` (the RMS norm of [`super`]), the
//! next step is `h_new = h · ρ` with the proportional–integral factor of Hairer's codes,
//!
//! ```text
//! ρ = clamp( s · err^(−α) · err_prev^β ,  ρ_min, ρ_max )      (accepted step)
//! ρ = clamp( s · err^(−α),                ρ_min, 1     )      (rejected step)
//! ```
//!
//! where `err_prev = max(err of the previous accepted step, 1e-4)` and `s` is the safety
//! factor. With `err ~ C hᵏ` the integral gain is `α − β` and the proportional gain `β`;
//! `β = 0`, `α = 1/k` is the classical controller. Right after a rejection the step may not
//! grow (`ρ ≤ 1`), and `h_new ≤ h_max` always.
//!
//! # The step loop and its contract
//! [`run`] advances `(t, y)` to `t_end`:
//! - the right-hand side is evaluated at the start of every call (inputs may have changed since
//!   the last call; first-same-as-last reuse happens only inside a call);
//! - no stage is ever evaluated at a time past `t_end`: the step is clamped to the remaining
//!   span, and when the remaining span is less than twice the proposed step it is split so
//!   that no near-zero last step remains (a remainder up to 5 % longer than the proposal, but
//!   not above `h_max`, is taken as one step; a remainder below two proposals as two equal
//!   halves, which never costs more steps than a full step plus a short one);
//! - a step shortened by this end rule does not replace the controller's proposal `h` by its
//!   own, necessarily smaller, size. The next proposal is
//!   `max(ρ h_try, min(h, s · err^(−1/k) · h_try))`: the asymptotic prediction
//!   `s · err^(−1/k) h_try` from the short step may lower `h` (the error grew) but not raise
//!   it (a short step's tiny or rounding-level error says nothing about larger steps). So an
//!   FMU stepping with communication intervals shorter than the natural step keeps the
//!   natural step. Such a step does not update `err_prev` either;
//! - a step whose stages or result are not finite is rejected and retried with a quarter of
//!   the step, and for the rest of the call no step may exceed half the failed one (stage
//!   overshoot into a region where `f` is NaN recurs at the same step size, so the cap
//!   prevents repeating it). After [`MAX_NONFINITE_RETRIES`] such retries in one call, the
//!   call fails with [`OdeError::NonFiniteState`], leaving `(t, y)` at the last accepted
//!   point. So one overshoot is recovered from, while creeping towards a wall beyond which
//!   `f` is NaN ends with this error rather than with a step-size collapse;
//! - a proposed step below `16 ε |t|` fails with [`OdeError::StepSizeTooSmall`]; more than
//!   `max_steps` attempted steps (accepted and rejected) in one call fail with
//!   [`OdeError::TooManySteps`]. On every error `(t, y)` is the last accepted state and the
//!   step-size memory is that after the last accepted step.

use super::error::OdeError;
use super::options::{Options, Tolerance};
use super::stats::Stats;
use super::step::{initial_step, span_is_negligible, Interpolant, StepDense};
use super::system::{DenseOutput, OdeSystem, StepMemory};

/// A callback receiving each accepted step's dense output.
pub(crate) type Observer<'a> = &'a mut dyn FnMut(&dyn DenseOutput);

/// Non-finite step attempts retried (each with a quarter of the failed step) in one call
/// before the integration gives up with [`OdeError::NonFiniteState`].
pub(crate) const MAX_NONFINITE_RETRIES: usize = 5;

/// The smallest step that still advances `t` by a resolvable amount: `16 ε |t|`.
fn min_step(t: f64) -> f64 {
    16.0 * f64::EPSILON * t.abs()
}

/// Error weight of component `i`: `atolᵢ + rtol · max(|y0ᵢ|, |y1ᵢ|)`.
#[inline]
pub(crate) fn weight(atol: &Tolerance, rtol: f64, i: usize, y0: f64, y1: f64) -> f64 {
    atol.get(i) + rtol * y0.abs().max(y1.abs())
}

/// `(e / w)²`, with `0/0` read as 0 (a component that is exactly zero and did not move has no
/// error, also with `atol = 0`) and `e/0` as `∞` (the step is rejected).
#[inline]
pub(crate) fn scaled_sq(e: f64, w: f64) -> f64 {
    if w > 0.0 {
        let r = e / w;
        r * r
    } else if e == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Index of the first non-finite entry.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// A PI step-size controller (see the module docs for the formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PiController {
    /// Exponent `α` of the current error.
    pub alpha: f64,
    /// Exponent `β` of the previous accepted error.
    pub beta: f64,
    /// Safety factor `s`.
    pub safety: f64,
    /// Smallest step ratio `ρ_min`.
    pub fac_min: f64,
    /// Largest step ratio `ρ_max`.
    pub fac_max: f64,
    /// Asymptotic exponent `1/k` of the error estimate (`err ~ C hᵏ`), for predictions.
    pub pred_exp: f64,
    /// Error norm of the previous accepted (unclamped) step; 0 when unknown.
    pub err_prev: f64,
}

impl PiController {
    /// Hairer's DOPRI5 defaults: `β = 0.04`, `α = 1/5 − 0.75 β = 0.17`, `s = 0.9`,
    /// `ρ ∈ [0.2, 10]`.
    pub(crate) fn dopri5() -> Self {
        let beta = 0.04;
        PiController {
            alpha: 0.2 - 0.75 * beta,
            beta,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            pred_exp: 0.2,
            err_prev: 0.0,
        }
    }

    /// DOP853: Hairer's growth limits `ρ ∈ [1/3, 6]` and safety `0.9`, with a PI term
    /// `β = 0.04`, `α = 1/8 − 0.2 β = 0.117` (Hairer's DOP853 formula for `α`; his default is
    /// `β = 0`). Measured on a mix of non-stiff problems (Kepler e = 0.5 and 0.9, Van der Pol
    /// μ = 1 and 5, a Hopf oscillator; tolerances 1e-6, 1e-9, 1e-12), it rejects a third
    /// fewer steps than `β = 0` (256 vs 386) for 1 % more evaluations; a smoother step
    /// sequence also makes restarted (FMU) runs more predictable. Larger `β` with this `α`
    /// lowers the integral gain `α − β` and the steady-state error `s^{1/(α−β)}` too far
    /// (β = 0.1 needs 3× the steps on the harmonic oscillator).
    pub(crate) fn dop853() -> Self {
        let beta = 0.04;
        PiController {
            alpha: 0.125 - 0.2 * beta,
            beta,
            safety: 0.9,
            fac_min: 1.0 / 3.0,
            fac_max: 6.0,
            pred_exp: 0.125,
            err_prev: 0.0,
        }
    }

    /// `max(err_prev, 1e-4)`, Hairer's `FACOLD` (1e-4 when unknown).
    fn fac_old(&self) -> f64 {
        self.err_prev.max(1e-4)
    }

    /// Step ratio after an accepted step (≤ 1 when `after_reject`). Does not update the
    /// memory (see [`remember`](Self::remember)).
    pub(crate) fn accepted_ratio(&self, err: f64, after_reject: bool) -> f64 {
        let raw = self.safety * err.powf(-self.alpha) * self.fac_old().powf(self.beta);
        let rho = if raw.is_nan() {
            self.fac_min
        } else {
            raw.clamp(self.fac_min, self.fac_max)
        };
        if after_reject {
            rho.min(1.0)
        } else {
            rho
        }
    }

    /// Asymptotic prediction `s · err^(−1/k)` of the optimal step ratio (un-capped; `∞` for a
    /// zero error).
    pub(crate) fn predicted_ratio(&self, err: f64) -> f64 {
        let r = self.safety * err.powf(-self.pred_exp);
        if r.is_nan() {
            self.fac_min
        } else {
            r
        }
    }

    /// Record the error of an accepted step for the PI term.
    pub(crate) fn remember(&mut self, err: f64) {
        self.err_prev = err;
    }

    /// Step ratio after a rejected step (`err > 1`).
    pub(crate) fn rejected_ratio(&self, err: f64) -> f64 {
        let r = self.safety * err.powf(-self.alpha);
        if r.is_nan() {
            self.fac_min
        } else {
            r.clamp(self.fac_min, 1.0)
        }
    }
}

/// Outcome of one step attempt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Trial {
    /// The step was computed; `err` is its weighted error norm (accept when `≤ 1`). When
    /// accepted, the method has also evaluated `f(t_new, y_new)` and, if asked, the dense
    /// output coefficients, all finite.
    Done { err: f64 },
    /// A stage, the new state or its derivative is not finite (first such component).
    NonFinite { index: usize },
}

/// One step attempt `t → t_new = t + h` from `y` (the arguments of
/// [`ExplicitRk::attempt`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step<'a> {
    pub t: f64,
    /// End of the step (exactly `t_end` on the last step of a call).
    pub t_new: f64,
    pub h: f64,
    pub y: &'a [f64],
    pub opts: &'a Options,
    /// Compute the dense output coefficients of the accepted step.
    pub dense: bool,
    /// Do the accepted-step work whatever the error (fixed steps).
    pub finish: bool,
}

/// The stage slots every explicit RK workspace has, lent out by [`ExplicitRk::slots`].
pub(crate) struct Slots<'a> {
    /// Stage derivatives; `k[0]` is `f` at the current point.
    pub k: &'a mut [Vec<f64>],
    /// Stage argument (scratch).
    pub ys: &'a mut [f64],
    /// Candidate solution.
    pub yn: &'a [f64],
}

/// The method-specific half of an explicit RK integrator: workspace and tableau.
pub(crate) trait ExplicitRk {
    /// Order used by the initial-step heuristic.
    const ORDER: u32;

    /// Slot of `f(t_new, y_new)` in the stage vectors: the next step's first stage
    /// (first-same-as-last).
    const FSAL: usize;

    /// The stage vectors, stage argument and candidate solution.
    fn slots(&mut self) -> Slots<'_>;

    /// The derivative slot at the current point (first stage, first-same-as-last).
    #[inline]
    fn f0(&mut self) -> &mut [f64] {
        let Slots { k, .. } = self.slots();
        &mut k[0]
    }

    /// The derivative slot and two scratch vectors, for the initial-step heuristic.
    #[inline]
    fn f0_and_scratch(&mut self) -> (&[f64], &mut [f64], &mut [f64]) {
        let Slots { k, ys, .. } = self.slots();
        let (k0, rest) = k.split_at_mut(1);
        (&k0[0], ys, &mut rest[0])
    }

    /// Attempt a step from `step.y` with `f0() = f(t, y)`. Adds the right-hand-side
    /// evaluations it made to `evals`. Never touches `y`. The accepted-step work
    /// (`f(t_new, y_new)`, dense output if `dense`) is done when `err ≤ 1` or `finish`.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        step: Step<'_>,
        evals: &mut usize,
    ) -> Trial;

    /// Accept the last attempt: write the new state into `y` and move `f(t_new, y_new)` into
    /// the first-stage slot.
    #[inline]
    fn commit(&mut self, y: &mut [f64]) {
        let Slots { k, yn, .. } = self.slots();
        y.copy_from_slice(yn);
        k.swap(0, Self::FSAL);
    }

    /// The interpolant of the last accepted attempt (valid if it was computed with `dense`).
    type Poly<'a>: Interpolant
    where
        Self: 'a;

    /// The interpolant of the last accepted attempt.
    fn poly(&self) -> Self::Poly<'_>;

    /// The dense output of the last accepted attempt `[t_old, t_new]` of size `h`.
    #[inline]
    fn dense(&self, t_old: f64, t_new: f64, h: f64) -> StepDense<Self::Poly<'_>> {
        StepDense::new(t_old, t_new, h, self.poly())
    }
}

/// What both explicit integrators carry besides their workspace.
#[derive(Debug, Clone)]
pub(crate) struct Core {
    pub dim: usize,
    pub opts: Options,
    pub ctrl: PiController,
    /// Proposal for the next step (`None`: pick one).
    pub h_next: Option<f64>,
    /// Last accepted step size (0 when unknown).
    pub h_prev: f64,
    pub stats: Stats,
}

impl Core {
    pub(crate) fn new(dim: usize, opts: Options, ctrl: PiController) -> Result<Self, OdeError> {
        opts.validate(dim)?;
        Ok(Core {
            dim,
            opts,
            ctrl,
            h_next: None,
            h_prev: 0.0,
            stats: Stats::default(),
        })
    }

    pub(crate) fn reset(&mut self) {
        self.h_next = None;
        self.h_prev = 0.0;
        self.ctrl.err_prev = 0.0;
    }

    pub(crate) fn memory(&self) -> StepMemory {
        StepMemory {
            h_next: self.h_next,
            h_prev: self.h_prev,
            err_prev: self.ctrl.err_prev,
        }
    }

    /// Restore a memory; values outside their domain (non-finite, `h ≤ 0`, negative) are read
    /// as "unknown" rather than trusted.
    pub(crate) fn restore(&mut self, m: StepMemory) {
        self.h_next = m.h_next.filter(|h| h.is_finite() && *h > 0.0);
        self.h_prev = if m.h_prev.is_finite() && m.h_prev >= 0.0 {
            m.h_prev
        } else {
            0.0
        };
        self.ctrl.err_prev = if m.err_prev.is_finite() && m.err_prev >= 0.0 {
            m.err_prev
        } else {
            0.0
        };
    }

    /// Checks shared by [`run`] and [`fixed`].
    fn check_inputs<S: OdeSystem + ?Sized>(&self, sys: &S, y: &[f64]) -> Result<(), OdeError> {
        if sys.dim() != self.dim {
            return Err(OdeError::DimensionMismatch {
                what: "system",
                expected: self.dim,
                got: sys.dim(),
            });
        }
        if y.len() != self.dim {
            return Err(OdeError::DimensionMismatch {
                what: "state",
                expected: self.dim,
                got: y.len(),
            });
        }
        Ok(())
    }
}

/// Evaluate `f(t, y)` into the first-stage slot; fail if `y` or `f` is not finite.
fn start<W: ExplicitRk, S: OdeSystem + ?Sized>(
    core: &mut Core,
    w: &mut W,
    sys: &S,
    t: f64,
    y: &[f64],
) -> Result<(), OdeError> {
    if let Some(index) = first_non_finite(y) {
        return Err(OdeError::NonFiniteState { t, h: 0.0, index });
    }
    sys.rhs(t, y, w.f0());
    core.stats.rhs_evals += 1;
    if let Some(index) = first_non_finite(w.f0()) {
        return Err(OdeError::NonFiniteState { t, h: 0.0, index });
    }
    Ok(())
}

/// The adaptive step loop (see the module docs for the contract).
pub(crate) fn run<W: ExplicitRk, S: OdeSystem + ?Sized>(
    core: &mut Core,
    w: &mut W,
    sys: &S,
    t: &mut f64,
    y: &mut [f64],
    t_end: f64,
    mut observer: Option<Observer<'_>>,
) -> Result<(), OdeError> {
    core.check_inputs(sys, y)?;
    if !t.is_finite() || !t_end.is_finite() || t_end < *t {
        return Err(OdeError::InvalidTimeSpan { t: *t, t_end });
    }
    if span_is_negligible(*t, t_end) {
        *t = t_end;
        return Ok(());
    }
    start(core, w, sys, *t, y)?;

    let h_max = core.opts.h_max;
    let mut h = match core.h_next.or(core.opts.h_init) {
        Some(h) => h,
        None => h0_estimate(core, w, sys, *t, y, t_end - *t),
    }
    .min(h_max);

    let dense = observer.is_some();
    let mut attempts = 0usize;
    let mut after_reject = false;
    // Non-finite failures in this call, and the step cap they imposed.
    let mut nonfinite = 0usize;
    let mut h_cap = f64::INFINITY;
    loop {
        let h_min = min_step(*t);
        if h.is_nan() || h < h_min {
            return Err(OdeError::StepSizeTooSmall { t: *t, h, h_min });
        }
        if attempts >= core.opts.max_steps {
            return Err(OdeError::TooManySteps {
                t: *t,
                h,
                max_steps: core.opts.max_steps,
            });
        }
        let remaining = t_end - *t;
        let (h_try, last) = if remaining <= (1.05 * h).min(h_max) {
            (remaining, true)
        } else if remaining < 2.0 * h {
            (0.5 * remaining, false)
        } else {
            (h, false)
        };
        let t_new = if last { t_end } else { (*t + h_try).min(t_end) };
        attempts += 1;
        let mut evals = 0;
        let step = Step {
            t: *t,
            t_new,
            h: h_try,
            y,
            opts: &core.opts,
            dense,
            finish: false,
        };
        let trial = w.attempt(sys, step, &mut evals);
        core.stats.rhs_evals += evals;
        match trial {
            Trial::NonFinite { index } => {
                core.stats.rejected += 1;
                nonfinite += 1;
                if nonfinite > MAX_NONFINITE_RETRIES {
                    return Err(OdeError::NonFiniteState {
                        t: *t,
                        h: h_try,
                        index,
                    });
                }
                h_cap = h_cap.min(0.5 * h_try);
                h = 0.25 * h_try;
                after_reject = true;
            }
            Trial::Done { err } if err <= 1.0 => {
                core.stats.steps += 1;
                let rho = core.ctrl.accepted_ratio(err, after_reject);
                let clamped = h_try < h;
                let h_new = if clamped {
                    (rho * h_try).max(h.min(core.ctrl.predicted_ratio(err) * h_try))
                } else {
                    core.ctrl.remember(err);
                    rho * h_try
                }
                .min(h_max)
                .min(h_cap);
                w.commit(y);
                let t_old = *t;
                *t = t_new;
                if let Some(obs) = observer.as_mut() {
                    obs(&w.dense(t_old, t_new, h_try));
                }
                core.h_prev = h_try;
                core.h_next = Some(h_new);
                h = h_new;
                after_reject = false;
                if last {
                    return Ok(());
                }
            }
            Trial::Done { err } => {
                core.stats.rejected += 1;
                h = h_try * core.ctrl.rejected_ratio(err);
                after_reject = true;
            }
        }
    }
}

/// Initial step by [`initial_step`], guarded against a non-finite or non-positive result
/// (then `1e-6` of the span, which the controller corrects within a few steps).
fn h0_estimate<W: ExplicitRk, S: OdeSystem + ?Sized>(
    core: &mut Core,
    w: &mut W,
    sys: &S,
    t: f64,
    y: &[f64],
    span: f64,
) -> f64 {
    let h = {
        let (f0, y1, f1) = w.f0_and_scratch();
        initial_step(sys, t, y, f0, W::ORDER, span, &core.opts, y1, f1)
    };
    core.stats.rhs_evals += 1;
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6 * span
    }
}

/// One step of size `h > 0` from `(t, y)` without error control: `y` becomes the method's
/// solution at `t + h` whatever the error estimate, which is returned. For convergence
/// studies and for callers that control the step themselves. The step-size memory is not
/// touched; the work is counted in the statistics.
pub(crate) fn fixed<W: ExplicitRk, S: OdeSystem + ?Sized>(
    core: &mut Core,
    w: &mut W,
    sys: &S,
    t: f64,
    y: &mut [f64],
    h: f64,
    mut observer: Option<Observer<'_>>,
) -> Result<f64, OdeError> {
    core.check_inputs(sys, y)?;
    let t_new = t + h;
    if !t.is_finite() || !h.is_finite() || h <= 0.0 || !t_new.is_finite() || t_new <= t {
        return Err(OdeError::InvalidTimeSpan { t, t_end: t_new });
    }
    start(core, w, sys, t, y)?;
    let mut evals = 0;
    let dense = observer.is_some();
    let step = Step {
        t,
        t_new,
        h,
        y,
        opts: &core.opts,
        dense,
        finish: true,
    };
    let trial = w.attempt(sys, step, &mut evals);
    core.stats.rhs_evals += evals;
    match trial {
        Trial::NonFinite { index } => Err(OdeError::NonFiniteState { t, h, index }),
        Trial::Done { err } => {
            core.stats.steps += 1;
            w.commit(y);
            if let Some(obs) = observer.as_mut() {
                obs(&w.dense(t, t_new, h));
            }
            Ok(err)
        }
    }
}

/// The public face of an explicit method: the struct `$ty { core: Core, work: Work }` (its
/// docs followed by the contract of [`run`], which both methods share), with `new` (with the
/// PI controller `$ctrl`), `options`, `fixed_step`, `fixed_step_observed` (with the method's
/// own docs for the last two) and its [`Integrator`](super::system::Integrator) implementation, all
/// delegating to [`Core`], [`run`] and [`fixed`].
macro_rules! explicit_integrator {
    (
        $(#[$doc:meta])*
        pub struct $ty:ident = $ctrl:expr;

        $(#[$fixed_doc:meta])* fn fixed_step;
        $(#[$observed_doc:meta])* fn fixed_step_observed;
    ) => {
        $(#[$doc])*
        ///
        /// # Contract of `integrate` (shared with the other explicit method)
        /// - Stops exactly at `t_end`; no stage is evaluated past it. The last step is
        ///   clamped, and a remainder below twice the proposed step is split into two equal
        ///   steps (up to 5 % above the proposal, and not above `h_max`, it is taken as one),
        ///   so there is no near-zero last step. A `t_end` within rounding of `t` is snapped
        ///   (`t = t_end`, no evaluation).
        /// - `f(t, y)` is evaluated afresh at the start of every call (first-same-as-last only
        ///   inside a call), so inputs changed between calls are seen.
        /// - The controller's proposed step, not the clamped last one, is kept for the next
        ///   call ([`Integrator::next_step`]); a clamped step may lower it (when its error says
        ///   so) but never raise it. [`Integrator::reset`] forgets it; [`Integrator::memory`] /
        ///   [`Integrator::restore`] round-trip it with the PI memory (`err_prev`) and
        ///   `h_prev`.
        /// - Errors, each leaving `(t, y)` at the last accepted point: `DimensionMismatch`
        ///   (state or system of the wrong size), `InvalidTimeSpan` (`t_end < t` or
        ///   non-finite), `NonFiniteState` (non-finite initial state or derivative, or more
        ///   than 5 step retries with a quarter of the step after non-finite stages; after
        ///   such a failure steps stay below half the failed one for the rest of the call),
        ///   `StepSizeTooSmall` (proposal below `16 ε |t|`), `TooManySteps` (`max_steps`
        ///   attempts in one call).
        #[derive(Debug, Clone)]
        pub struct $ty {
            core: Core,
            work: Work,
        }

        impl $ty {
            /// An integrator for systems of dimension `dim`; fails if `options` are invalid for
            /// `dim`.
            pub fn new(dim: usize, options: Options) -> Result<Self, OdeError> {
                Ok($ty {
                    core: Core::new(dim, options, $ctrl)?,
                    work: Work::new(dim),
                })
            }

            /// The options in use.
            pub fn options(&self) -> &Options {
                &self.core.opts
            }

            /// Change [`Options::max_steps`] (at least 1) for the following calls, e.g. to
            /// spend what is left of a caller's budget of steps over several calls; the
            /// steps a call attempted are the growth of `steps + rejected` in
            /// [`Integrator::stats`].
            pub fn set_max_steps(&mut self, max_steps: usize) {
                self.core.opts.max_steps = max_steps.max(1);
            }

            $(#[$fixed_doc])*
            pub fn fixed_step<S: OdeSystem + ?Sized>(
                &mut self,
                sys: &S,
                t: f64,
                y: &mut [f64],
                h: f64,
            ) -> Result<f64, OdeError> {
                controller::fixed(&mut self.core, &mut self.work, sys, t, y, h, None)
            }

            $(#[$observed_doc])*
            pub fn fixed_step_observed<S: OdeSystem + ?Sized>(
                &mut self,
                sys: &S,
                t: f64,
                y: &mut [f64],
                h: f64,
                observer: &mut dyn FnMut(&dyn DenseOutput),
            ) -> Result<f64, OdeError> {
                let observer = Some(observer);
                controller::fixed(&mut self.core, &mut self.work, sys, t, y, h, observer)
            }
        }

        impl Integrator for $ty {
            fn integrate<S: OdeSystem + ?Sized>(
                &mut self,
                sys: &S,
                t: &mut f64,
                y: &mut [f64],
                t_end: f64,
            ) -> Result<(), OdeError> {
                controller::run(&mut self.core, &mut self.work, sys, t, y, t_end, None)
            }

            fn integrate_observed<S: OdeSystem + ?Sized>(
                &mut self,
                sys: &S,
                t: &mut f64,
                y: &mut [f64],
                t_end: f64,
                observer: &mut dyn FnMut(&dyn DenseOutput),
            ) -> Result<(), OdeError> {
                let observer = Some(observer);
                controller::run(&mut self.core, &mut self.work, sys, t, y, t_end, observer)
            }

            fn reset(&mut self) {
                self.core.reset();
            }

            $crate::ode::step::integrator_accessors!();

            fn restore(&mut self, memory: StepMemory) {
                self.core.restore(memory);
            }
        }
    };
}
pub(crate) use explicit_integrator;
