//! The envelope fidelity's held-coefficient fast path ([`FastPath`]): while the device
//! matrices, the drive voltage and the noise of an interval are held and the loop is near its
//! locked operating point, each interval is one precomputed exact transition of the system
//! linearized there (with its leading second-order terms added), accepted when an a-priori
//! bound on what is neglected stays within half a tolerance unit; otherwise the caller
//! integrates the interval with the exponential/adaptive path.
//!
//! # Linearization
//! An operator is built for a key `(temperature, setting, V_d, Ω_r, h)`. The reference `y_r`
//! is the locked steady state of the envelope equations at the rate `Ω_r`: the NCO frequency
//! `ω_r` at which the steady pickoff current `I_d = (c_d·(jωQ) + C_fp jω V_d)/(1 − ε)`,
//! `D(ω, Ω_r) Q = b V_d` (the motional current and the drive pair's feedthrough, as the
//! right-hand side forms it), has zero phase (Newton), the filters at their DC values (the
//! sense filter at the sense current with its feedthrough), `z_r = ω_r − ω_c`; the step
//! integrals, the high-pass and the lock-in feed nothing back and need no reference. `Ω_r` is
//! the rate rounded to [`RATE_BUCKET`], so a varying rate moves between a few cached keys
//! ([`SLOTS`]).
//!
//! With `θ` (phase detector), `ω` and `Ω` held, the right-hand side `F` is affine in the state
//! and the noise, so the Jacobian `J` at `y_r` is assembled from differences over whole scales
//! (exact to rounding), `F_θ`, the detector's gradient `(−Q_d, I_d)/r²` and `∂F/∂ω` (Richardson
//! differences). Differences of the whole right-hand side over small steps would lose ~1e-6 of
//! the mechanical columns to the cancellation of stiffness and inertia, which the sense channel
//! sees: its tolerances are those of the rate signal, ~1e-3 of the drive's. With `f_r = f(y_r)`
//! (zero but for `ψ' = ω_r − ω_c`), `f_Ω = ∂f/∂Ω` and `N` the map of the interval's noise
//! `n = [Re F₁, Im F₁, Re F₂, Im F₂, Re N, Im N, Re b, Im b]`, one interval of
//!
//! ```text
//! y' = f_r + J (y − y_r) + f_Ω (Ω(τ) − Ω_r) + N n + R
//! ```
//!
//! with the rate linear in time and `n` held is exact ([`Discretization`]):
//! `y₁ = y_r + Φ (y₀ − y_r) + P₁ f_r + P₁ f_Ω δΩ₀ + P₂ f_Ω (δΩ₁ − δΩ₀) + P₁ N n + (corrections)`.
//! The demodulation phase jitter `φ_n` rotates the sense demodulator's input; the sense filter
//! feeds nothing back and is the same on both lanes, so in the frame `e^{jφ_n}` × its state the
//! interval is the system without jitter (the bias then has a quadrature part, `b = e^{jφ_n}`
//! × bias): the step rotates the sense pairs in and back out, and `φ_n` leaves no remainder.
//!
//! # The remainder: corrected and bounded
//! `F` depends nonlinearly on the state only through `θ = atan2(Q_d, I_d)` and through `ω` and
//! `Ω` multiplying the mechanical phasors `Q`, so to second order
//!
//! ```text
//! R = (F_θ + K_p F_ω) e_θ + ∂²F/∂ω∂Q δω δQ + ∂²F/∂Ω∂Q δΩ δQ
//!     + ½ Σ ∂²F/∂pᵢ∂pⱼ δpᵢ δpⱼ + Σ ∂ₚ(∂F/∂Fⱼ) δp Fⱼ,      p = (ω, Ω),
//! ```
//!
//! `e_θ` the detector's curvature error, `δω = K_p δθ + δz`, `δΩ = Ω − Ω_r`. The first three
//! terms (the phase detector; the NCO frequency offset and the rate acting on the mechanical
//! deviation, the Coriolis coupling of noise-driven motion) are added to the step with their
//! values at the interval's start held over it (`P₁ v` times the factor; without them the
//! noise-driven deviations left a coherent error of ~1e-8 of full scale over 0.1 s). What the
//! step neglects is then their change over the interval, the `δp²` terms and the force noise
//! times `δp`; each is bounded by the size of its effect, `‖P₁ v‖_w` in the tolerance-weighted
//! max norm (`w = atol`) per unit of its factor, computed at the build, so the bound of an
//! interval
//!
//! ```text
//! E = a_θ |Δe_θ| + Σₖ (a_ωₖ |Δ(δω δQₖ)| + a_Ωₖ |Δ(δΩ δQₖ)|) + max(½ Σ a_ij |δpᵢ δpⱼ|)
//!     + max|δω| Σⱼ a_Fωⱼ |Fⱼ| + max|δΩ| Σⱼ a_FΩⱼ |Fⱼ|
//! ```
//!
//! (Δ: end minus start, max: over the ends) costs a few dozen flops; the step is accepted when
//! `E ≤` [`ACCEPT`], half the unit the exponential step's error test allows (for the
//! curvature of the terms between the ends), and when the drive phasor is within a tenth of
//! its length of the reference. Third-order terms are smaller by the relative deviations
//! (≲ 1e-5 in lock). A rejected interval is left to the caller from the same state: the
//! decision and the arithmetic depend only on the state, the inputs and the interval, never on
//! how the communication steps cover the noise grid.
//!
//! # Cost
//! A step computes the 16 rows of the state but the servo's high-pass and lock-in, which it
//! holds (their derivatives are zero without the servo, the only case the fast path applies
//! to: with `mode_matching = servo` the pilot varies within every interval and the steps take
//! the exponential/adaptive path; each build checks that its operator holds them exactly). It
//! is one product with the loop's 9 columns, the sense pairs' 4 columns over their 8 rows,
//! `ψ` and the step integrals as unit columns (a state added to itself, by a mask over the
//! sense rows), nine correction columns, the rate's two, the noise columns (with noise) and
//! the bound, whose state part is computed once per grid point. The sums are held in a local
//! vector over the live rows that the compiler keeps in registers (no index computed at run
//! time into it), and the end state is written only once its bound accepts it
//! ([`FastPath::try_step`] computes, [`FastPath::commit`] takes). Without noise, the usual
//! communication step is one such interval taken in place by `Gyro::advance_fast`, which
//! decides everything ([`FastPath::plan`]: the run, the cached slot; the work; the bound)
//! before it changes anything and otherwise leaves the step to the general path: ~1 050 of
//! the ~2 170 instructions of the bench's step (`valgrind --tool=callgrind`; the outputs
//! ~440, the rate sine's two `sin` ~190). A build is ~170 right-hand-side evaluations (reference,
//! Jacobian, corrections, bound constants, `linearize.rs`) and one `φ` computation on the
//! block-triangular form (the sense pairs and `ψ` feed nothing back), ~18 µs; a key whose build
//! failed is remembered. The operators are derived data: rebuilt, bit for bit, from their keys
//! (not serialized). A rate whose derivative would leave its bucket within [`RATE_HOLD`]
//! (crosscheck's 100 Hz sine) would build an operator every few steps for a few fast steps
//! each, costlier than the exponential steps they replace: such steps take the exponential
//! path (a decision on the input derivative alone, so it does not depend on which operators
//! happen to be cached). Where the exponential path already holds an operator for the
//! interval, a key is taken (and its operator built if need be) only after [`BUILD_DWELL`]
//! consecutive eligible intervals have had it ([`Dwell`], part of the saved state): the
//! 20-step scenarios of `crosscheck` after a rate step or a ramp, whose transients the
//! exponential operator covers anyway, no longer pay a build they cannot repay.

use super::io::Inputs;
use super::linearize::{Core, NOISE_INPUTS};
use super::model::{NoiseTerms, StepModel, ENVELOPE_DIM};
use crate::device::Setting;
use crate::electronics::{idx, phase_detector};
use solver::ode::exponential::{matvec, Discretization, Matrix};

const N: usize = ENVELOPE_DIM;

/// The noise held over one grid interval, for the fast path.
#[derive(Debug, Clone, Copy)]
pub(super) struct IntervalNoise {
    /// The inputs ([`NOISE_INPUTS`]).
    pub(super) n: [f64; NOISE_INPUTS],
    /// `(sin φ_n, cos φ_n)`.
    pub(super) phase: (f64, f64),
}

impl IntervalNoise {
    /// From the model's noise terms and the jitter's `(sin, cos)`.
    pub(super) fn new(t: &NoiseTerms, phase: (f64, f64)) -> Self {
        let (sn, cn) = phase;
        IntervalNoise {
            n: [
                t.force[0].re,
                t.force[0].im,
                t.force[1].re,
                t.force[1].im,
                t.current.re,
                t.current.im,
                t.bias_current * cn,
                t.bias_current * sn,
            ],
            phase,
        }
    }
}
/// Cached operators per gyro.
pub(super) const SLOTS: usize = 16;
/// Rate quantum of the reference points (rad/s, 1.8 deg/s).
pub(super) const RATE_BUCKET: f64 = 1.0 / 32.0;
/// Shortest time a varying rate is to stay within one bucket for the fast path (s): 20 ms,
/// |dΩ/dt| ≤ 1.56 rad/s² (90 deg/s²).
pub(super) const RATE_HOLD: f64 = 20e-3;
/// Largest accepted remainder bound at either end of an interval, in tolerance units.
pub(super) const ACCEPT: f64 = 0.5;
/// Consecutive eligible intervals of one key before the fast path is taken for it while the
/// exponential path holds an operator for the interval (module docs): a build (~15 µs) costs
/// about as much as 30–50 exponential intervals saved, so building after 32 costs at most
/// about twice what the better choice in hindsight costs (the rule of ski rental).
pub(super) const BUILD_DWELL: u32 = 32;

/// Work counters of the fast path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FastStats {
    /// Intervals propagated by a precomputed transition.
    pub fast_steps: u64,
    /// Eligible intervals whose remainder bound exceeded half a tolerance unit, or whose
    /// operator could not be built (integrated by the exponential/adaptive path instead).
    pub fallbacks: u64,
    /// Operators built.
    pub builds: u64,
    /// Eligible intervals left to the exponential path because their key's run was shorter
    /// than [`BUILD_DWELL`] while the exponential path held an operator for them.
    pub waits: u64,
}

/// The key of the latest run of consecutive eligible intervals and their number: a part of
/// the gyro's state (saved with it, rolled back with a failed step), on which alone, with the
/// exponential path's operator, the choice to take the fast path depends.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Dwell {
    pub(super) key: Option<Key>,
    pub(super) count: u32,
}

/// What an operator is for.
#[derive(Debug, Clone, Copy)]
pub(super) struct Key {
    pub(super) temperature: f64,
    pub(super) setting: Setting,
    pub(super) drive_voltage: f64,
    pub(super) rate_ref: f64,
    pub(super) h: f64,
}

impl PartialEq for Key {
    /// Every field equal (as `f64 ==`): the derived comparison's result, with the seven
    /// comparisons combined without a branch each (this runs at every interval).
    #[inline(always)]
    fn eq(&self, o: &Key) -> bool {
        let (a, b) = (&self.setting, &o.setting);
        (self.temperature == o.temperature)
            & (a.alpha_in == b.alpha_in)
            & (a.alpha_out == b.alpha_out)
            & (a.tuning_gain == b.tuning_gain)
            & (self.drive_voltage == o.drive_voltage)
            & (self.rate_ref == o.rate_ref)
            & (self.h == o.h)
    }
}

impl Key {
    /// The fields written for a [`Dwell`] without a key.
    pub(super) const NONE: Key = Key {
        temperature: 0.0,
        setting: Setting {
            alpha_in: 0.0,
            alpha_out: 0.0,
            tuning_gain: 0.0,
        },
        drive_voltage: 0.0,
        rate_ref: 0.0,
        h: 0.0,
    };
}

/// The step's second-order corrections and the bound's constants (module docs). For each
/// term, `‖P₁ v‖_w` is the size of its effect over the interval per unit of its scalar factor
/// (`v` the term's derivative vector).
#[derive(Debug, Clone, Copy)]
struct Bound {
    theta_r: f64,
    kp: f64,
    drive_r2: f64,
    /// The phase detector's gradient at the reference, `(−Q_d, I_d)/r²`.
    grad_theta: [f64; 2],
    /// `P₁ (F_θ + K_p F_ω)`: the effect of `e_θ` held over the interval.
    v_theta: [f64; N],
    /// `P₁ ∂_ω J[:, Qₖ]`, `P₁ ∂_Ω J[:, Qₖ]`: the effects of `δω δQₖ`, `δΩ δQₖ` held over it.
    m_omega: [[f64; N]; 4],
    m_rate: [[f64; N]; 4],
    /// Their sizes: `‖v_θ‖_w` per radian, `‖m[k]‖_w wₖ` per unit of `δp δQₖ / wₖ`.
    a_theta: f64,
    a_omega: [f64; 4],
    a_rate: [f64; 4],
    /// `½ ∂²F/∂pᵢ∂pⱼ` for `p = (ω, Ω)`, per `|δpᵢ δpⱼ|`.
    a_pp: [[f64; 2]; 2],
    /// `∂ₚ` of the force columns per unit of `|δp| |Fⱼ|` (N).
    a_force: [[f64; 4]; 2],
    /// `1 / atol` of the mechanical components.
    inv_wq: [f64; 4],
}

/// One cached operator, its vectors over the [`LIVE`] rows only (the [`HELD`] states
/// keep their values: [`Slot::holds_lock_in`]).
#[derive(Debug, Clone)]
pub(super) struct Slot {
    key: Key,
    y_ref: [f64; N],
    /// The columns of `Φ`.
    phi: [Live; N],
    /// `y_r + P₁ f_r`.
    base: Live,
    /// `P₁ f_Ω`, `P₂ f_Ω`.
    g0: Live,
    g1: Live,
    /// `P₁ N` by columns.
    gamma: [Live; NOISE_INPUTS],
    /// The second-order corrections (module docs): `v_θ`, then `m_ω[k]`, then `m_Ω[k]`.
    corrections: [Live; 9],
    /// What each column of `Φ` and `P₁ N` takes of a step.
    phi_columns: Columns<N>,
    gamma_columns: Columns<NOISE_INPUTS>,
    /// Over the [`OUTPUT_ROWS`]: 1 where the state's column of `Φ` is a unit column, else 0
    /// (the step adds `mask · x` there: `x` exactly where it is 1, nothing where it is 0).
    unit_mask: [f64; OUTPUT_ROWS.end - OUTPUT_ROWS.start],
    bound: Bound,
}

/// The [`LIVE`] rows of a vector, in state order.
type Live = [f64; LIVE_LEN];

/// The columns of a matrix by what a step takes of them: all live rows, the
/// [`OUTPUT_ROWS`] only, or a unit column (`eₖ`: the state adds its own deviation); the
/// columns of the [`HELD`] states not at all.
#[derive(Debug, Clone, Copy)]
struct Columns<const K: usize> {
    full: [u8; K],
    n_full: usize,
    out: [u8; K],
    n_out: usize,
    unit: [u8; K],
    n_unit: usize,
}

impl<const K: usize> Columns<K> {
    /// Classify the columns `m` (`unit_ok`: whether column `k` may be a unit column, that
    /// is, whether `m` is `Φ`).
    fn new(m: &[[f64; N]; K], unit_ok: bool) -> Self {
        let mut c = Columns {
            full: [0; K],
            n_full: 0,
            out: [0; K],
            n_out: 0,
            unit: [0; K],
            n_unit: 0,
        };
        for (k, col) in m.iter().enumerate() {
            // A unit column is taken as one only in the OUTPUT_ROWS (where the step adds the
            // unit columns by a mask, `Slot::unit_mask`); elsewhere it is a full column.
            let unit = unit_ok
                && OUTPUT_ROWS.contains(&k)
                && (0..N).all(|i| col[i] == if i == k { 1.0 } else { 0.0 });
            if unit_ok && HELD.contains(&k) {
                continue;
            }
            let (list, n) = if unit {
                (&mut c.unit, &mut c.n_unit)
            } else if output_only(col) {
                (&mut c.out, &mut c.n_out)
            } else {
                (&mut c.full, &mut c.n_full)
            };
            list[*n] = k as u8;
            *n += 1;
        }
        c
    }
}

/// The live rows of `v`.
fn live(v: &[f64; N]) -> Live {
    std::array::from_fn(|r| v[LIVE_ROWS[r]])
}

/// `a += Σₖ m[k] x[k]` over the columns as `cols` classifies them (the unit columns by the
/// caller, which holds the rows they land in).
#[inline(always)]
fn add_columns<const K: usize>(a: &mut Live, m: &[Live; K], x: &[f64; K], cols: &Columns<K>) {
    // A local sum, so that it stays in registers over the loops (a store to `a` inside
    // them could not be moved past their bounds checks).
    let mut acc = *a;
    for &k in &cols.full[..cols.n_full] {
        let (c, v) = (&m[k as usize], x[k as usize]);
        for r in 0..LIVE_LEN {
            acc[r] += c[r] * v;
        }
    }
    for &k in &cols.out[..cols.n_out] {
        let (c, v) = (&m[k as usize], x[k as usize]);
        for r in OUTPUT_ROWS {
            acc[r] += c[r] * v;
        }
    }
    *a = acc;
}

/// The fast path of one gyro: its cached operators and counters.
#[derive(Debug, Clone)]
pub(super) struct FastPath {
    pub(super) enabled: bool,
    slots: Vec<Slot>,
    /// The slot used last (searched first).
    last: usize,
    next: usize,
    failed: Option<Key>,
    /// The rate-independent part of what the step needs of the state it produced last, with
    /// its slot: the next interval starts there (unless the caller moved the state since,
    /// [`forget_state`](Self::forget_state)), so it is not computed twice. A pure function of
    /// the state (but for `ψ`, which it does not depend on) and the slot, so results never
    /// depend on whether it is used.
    memo: Option<Memo>,
    /// The run of eligible intervals the current one belongs to.
    pub(super) dwell: Dwell,
    /// The slot found for the run's key, if any (then `slots[i].key == dwell.key`): the
    /// intervals of a run take it without comparing keys again. Derived data, cleared
    /// whenever the run or the slots change otherwise than here.
    dwell_slot: Option<usize>,
    /// Set by the quick step (`Gyro::advance_fast`) when [`try_step`](Self::try_step)
    /// declined the step's one interval with this slot and no noise: the general path's
    /// [`step`](Self::step) of that same interval (the same state, rates and slot) then
    /// declines without computing it again. Emptied by that call and after every general
    /// step.
    pub(super) known_decline: Option<usize>,
    pub(super) stats: FastStats,
}

#[derive(Debug, Clone, Copy)]
struct Memo {
    slot: usize,
    core: StateCore,
}

/// What the step and its bound need of one state, apart from the rate.
#[derive(Debug, Clone, Copy)]
struct StateCore {
    /// The drive phasor is within a tenth of its length of the reference.
    near: bool,
    /// The phase detector's output `θ(y)`.
    theta: f64,
    /// `e_θ` and `δω` (as in [`StatePart`]).
    e_theta: f64,
    dw: f64,
    /// `(y − y_r)_Qₖ / wₖ`.
    q: [f64; 4],
}

/// What the step and its bound need of one state at one rate: the second-order terms the step
/// corrects for (held at the interval's start), and the bound's terms.
#[derive(Debug, Clone, Copy)]
struct StatePart {
    /// The terms bounded as they are (not corrected): `δω²`, `δω δΩ`, `δΩ²`.
    e: f64,
    /// `δω = ω(y) − ω_r` (rad/s).
    dw: f64,
    /// `δΩ = Ω − Ω_r` (rad/s).
    dr: f64,
    /// The phase detector's curvature error `e_θ = θ(y) − θ_lin(y)` (rad).
    e_theta: f64,
    /// `δω (y − y_r)_Qₖ / wₖ`, `δΩ (y − y_r)_Qₖ / wₖ` per mechanical component.
    dwq: [f64; 4],
    drq: [f64; 4],
}

/// What a build needs besides the key: the step's model (device matrices, electronics), the
/// calibrated lock frequency (Newton's start), the tolerances.
pub(super) struct Context<'a> {
    pub(super) model: &'a StepModel,
    pub(super) omega_lock: f64,
    pub(super) atol: &'a [f64; N],
    pub(super) rtol: f64,
}

impl FastPath {
    /// Enabled, with room for [`SLOTS`] operators (allocated once, here).
    pub(super) fn new() -> Self {
        FastPath {
            enabled: true,
            slots: Vec::with_capacity(SLOTS),
            last: 0,
            next: 0,
            failed: None,
            memo: None,
            dwell: Dwell::default(),
            dwell_slot: None,
            known_decline: None,
            stats: FastStats::default(),
        }
    }

    /// Count one eligible interval of `key` and say whether the fast path is to be taken for
    /// it (its operator built if it is not cached): at once where the exponential path has no
    /// operator for the interval either (`exponential_ready` false: one build either way, and
    /// the fast step is the cheaper), else once [`BUILD_DWELL`] consecutive eligible intervals
    /// have had this key (a rate step, a ramp or a fast sine in a short run never pays back a
    /// build the exponential operator already covers). A function of the saved state alone,
    /// not of which operators happen to be cached.
    pub(super) fn admit(&mut self, key: &Key, exponential_ready: bool) -> bool {
        let same_run = self.dwell.key.as_ref() == Some(key);
        self.count_run(key, same_run);
        let admitted = admits(self.dwell.count, exponential_ready);
        if !admitted {
            self.stats.waits += 1;
        }
        admitted
    }

    /// The run's count once the current interval of `key` is counted (`same_run`: the
    /// run is of `key`).
    #[inline(always)]
    fn next_count(&self, same_run: bool) -> u32 {
        if same_run {
            self.dwell.count.saturating_add(1)
        } else {
            1
        }
    }

    /// Count the current interval of `key` in the run (`same_run`: the run is of `key`;
    /// else a new run of it starts, and the slot found for the old one is forgotten).
    #[inline(always)]
    fn count_run(&mut self, key: &Key, same_run: bool) {
        let count = self.next_count(same_run);
        if same_run {
            self.dwell.count = count;
        } else {
            self.dwell = Dwell {
                key: Some(*key),
                count,
            };
            self.dwell_slot = None;
        }
    }

    /// An interval the fast path does not apply to ends the run of eligible intervals.
    pub(super) fn end_dwell(&mut self) {
        self.dwell = Dwell::default();
        self.dwell_slot = None;
    }

    /// Put back a run saved before a step that failed.
    pub(super) fn restore_dwell(&mut self, d: Dwell) {
        self.dwell = d;
        self.dwell_slot = None;
    }

    /// Whether a rate derivative (rad/s²) lets the rate stay within one [`RATE_BUCKET`] for at
    /// least [`RATE_HOLD`]: a faster rate would build an operator (~20 µs) every few steps, so
    /// those steps take the exponential path.
    pub(super) fn rate_is_slow(d_rate: f64) -> bool {
        d_rate.abs() * RATE_HOLD <= RATE_BUCKET
    }

    /// The reference rate of a rate (rounded to [`RATE_BUCKET`]).
    pub(super) fn rate_ref(rate: f64) -> f64 {
        // Round to the nearest integer (ties to even) by adding and removing 1.5 · 2⁵² (exact
        // for |x| < 2⁵¹; rates are far below); no libm call.
        const ROUND: f64 = 6_755_399_441_055_744.0;
        // RATE_BUCKET is a power of two: multiplying by its inverse is exact.
        let x = rate * (1.0 / RATE_BUCKET);
        if x.abs() < 4.0e15 {
            ((x + ROUND) - ROUND) * RATE_BUCKET
        } else {
            x.round() * RATE_BUCKET
        }
    }

    /// The slot caching the operator of `key`, the key [`admit`](Self::admit) was given
    /// last (then searched first), if any.
    pub(super) fn slot_of(&mut self, key: &Key) -> Option<usize> {
        if let Some(i) = self.dwell_slot {
            debug_assert!(self.slots[i].key == *key && self.dwell.key == Some(*key));
            return Some(i);
        }
        let i = self.find(key)?;
        self.last = i;
        if self.dwell.key.as_ref() == Some(key) {
            self.dwell_slot = Some(i);
        }
        Some(i)
    }

    /// Whether the operator of `key` is known not to build (then [`step`](Self::step) is
    /// given no slot and declines without trying again).
    pub(super) fn failed_on(&self, key: &Key) -> bool {
        self.failed == Some(*key)
    }

    #[inline]
    fn find(&self, key: &Key) -> Option<usize> {
        if self.slots.get(self.last).is_some_and(|s| s.key == *key) {
            return Some(self.last);
        }
        self.slots.iter().position(|s| s.key == *key)
    }

    /// Build and cache the operator of `key` (remembering the key if it cannot be built),
    /// replacing the oldest when all [`SLOTS`] are in use.
    /// Returns the matrix products its `φ`s formed (for the work budget).
    pub(super) fn build(&mut self, key: &Key, cx: &Context) -> u64 {
        self.stats.builds += 1;
        let mut products = 0;
        let Some(s) = Slot::build(key, cx, &mut products) else {
            self.failed = Some(*key);
            return products;
        };
        let i = if self.slots.len() < SLOTS {
            self.slots.push(s);
            self.slots.len() - 1
        } else {
            let i = self.next;
            self.slots[i] = s;
            self.next = (i + 1) % SLOTS;
            if self.dwell_slot == Some(i) {
                self.dwell_slot = None;
            }
            i
        };
        self.memo = None;
        self.last = i;
        products
    }

    /// The phase detector's output `θ` at the state the last fast step left, while the state
    /// has not moved otherwise since (its drive pair is the step's, which is all `θ` reads).
    #[inline]
    pub(super) fn theta_memo(&self) -> Option<f64> {
        self.memo.map(|m| m.core.theta)
    }

    /// The caller moved the state otherwise than by [`step`](Self::step) (or rolled it back).
    pub(super) fn forget_state(&mut self) {
        self.memo = None;
    }

    /// One interval `[τ₀, τ₀ + h]` from `y` with the rate going from `rate0` to `rate1` and the
    /// noise held (`None`: no noise): `true` with `y` advanced if the fast step was taken,
    /// `false` with `y` untouched if the caller must integrate the interval. Unless the caller
    /// says otherwise ([`forget_state`](Self::forget_state)), `y` is the state the last
    /// accepted call left, but for `ψ`.
    pub(super) fn step(
        &mut self,
        slot: Option<usize>,
        y: &mut [f64; N],
        rate0: f64,
        rate1: f64,
        noise: Option<&IntervalNoise>,
    ) -> bool {
        let Some(i) = slot else {
            self.stats.fallbacks += 1;
            return false;
        };
        let known = self.known_decline.take() == Some(i) && noise.is_none();
        let taken = if known {
            None
        } else {
            self.try_step(i, y, rate0, rate1, noise)
        };
        match taken {
            Some(t) => {
                self.commit(y, t, noise);
                true
            }
            None => {
                self.memo = None;
                self.stats.fallbacks += 1;
                false
            }
        }
    }

    /// The fast step of [`step`](Self::step) with the slot `i`, computed but not taken: its
    /// end state's live rows and what the next interval needs of it, or `None` where it
    /// declines. Changes nothing, so a caller may try it before deciding anything else.
    #[inline(always)]
    pub(super) fn try_step(
        &self,
        i: usize,
        y: &[f64; N],
        rate0: f64,
        rate1: f64,
        noise: Option<&IntervalNoise>,
    ) -> Option<Taken> {
        let s = &self.slots[i];
        let coef = noise.map_or((0.0, 0.0), |z| s.bound.noise_factors(&z.n));
        let core = match self.memo {
            Some(m) if m.slot == i => m.core,
            _ => s.state_core(y),
        };
        let start = s.state_part(&core, rate0);
        // A state far from the reference (or NaN) declines before the step.
        if !accepted(start.e) {
            return None;
        }
        // The live rows of the end state (the sense pairs in the jitter's frame), the bound
        // from them; the state is written only by `commit`.
        let a = s.propagate(y, &start, rate0, rate1, noise);
        let end_core = s.core_at(|i| a[live_index(i)]);
        let end = s.state_part(&end_core, rate1);
        accepted(s.bound.interval(&start, &end, coef)).then_some(Taken {
            slot: i,
            live: a,
            core: end_core,
        })
    }

    /// Take a step [`try_step`](Self::try_step) computed from `y` (with the same noise).
    #[inline(always)]
    pub(super) fn commit(&mut self, y: &mut [f64; N], t: Taken, noise: Option<&IntervalNoise>) {
        self.memo = Some(Memo {
            slot: t.slot,
            core: t.core,
        });
        for (r, &k) in LIVE_ROWS.iter().enumerate() {
            y[k] = t.live[r];
        }
        if let Some(z) = noise.filter(|z| z.phase.0 != 0.0) {
            rotate_sense(y, z.phase, -1.0);
        }
        self.stats.fast_steps += 1;
    }

    /// What [`admit`](Self::admit) and then [`slot_of`](Self::slot_of) would say of `key`,
    /// without counting or remembering anything: `Some` with the slot and whether the
    /// current run is of `key` when the fast path would be taken with a cached operator,
    /// `None` otherwise (a wait, or an operator to build). [`admit_planned`](Self::admit_planned)
    /// then does what the two calls would.
    #[inline(always)]
    pub(super) fn plan(&self, key: &Key, exponential_ready: bool) -> Option<Planned> {
        let same_run = self.dwell.key.as_ref() == Some(key);
        if !admits(self.next_count(same_run), exponential_ready) {
            return None;
        }
        let slot = match self.dwell_slot {
            Some(i) if same_run => i,
            _ => self.find(key)?,
        };
        Some(Planned { slot, same_run })
    }

    /// [`admit`](Self::admit) and [`slot_of`](Self::slot_of) of the `key` that
    /// [`plan`](Self::plan) gave `p` for (nothing changed in between): the slot.
    #[inline]
    pub(super) fn admit_planned(&mut self, key: &Key, p: Planned) -> usize {
        self.count_run(key, p.same_run);
        self.last = p.slot;
        self.dwell_slot = Some(p.slot);
        p.slot
    }
}

/// Whether a run of `count` intervals takes the fast path (module docs): at once where the
/// exponential path holds no operator for the interval, else after [`BUILD_DWELL`].
#[inline(always)]
fn admits(count: u32, exponential_ready: bool) -> bool {
    !exponential_ready || count >= BUILD_DWELL
}

/// What [`FastPath::plan`] found.
#[derive(Debug, Clone, Copy)]
pub(super) struct Planned {
    slot: usize,
    same_run: bool,
}

impl Planned {
    /// The slot of the operator.
    pub(super) fn slot(&self) -> usize {
        self.slot
    }
}

/// A fast step computed and accepted but not yet taken ([`FastPath::try_step`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Taken {
    slot: usize,
    live: Live,
    core: StateCore,
}

/// The rows of the sense pairs, `z`, `ψ` and the step integrals of the sense pair: where
/// the columns of the states and inputs that only reach the outputs (the sense filter, `ψ`,
/// the integrals and the lock-in feed nothing back; the current noise and the bias enter
/// the sense filter only) have all their nonzeros but the [`HELD`] rows, exactly (the `φ`s
/// of a block-triangular matrix are block-triangular). They precede [`HELD`], so they are
/// the same rows of a [`Live`] vector.
const OUTPUT_ROWS: std::ops::Range<usize> = idx::SENSE..idx::INT + 2;

/// The servo's high-pass and lock-in states: their derivatives are zero without the servo
/// (the only case the fast path applies to) and nothing else depends on them, so a step
/// leaves them as they are and its products skip their rows and columns (checked at each
/// build: [`Slot::holds_lock_in`]).
const HELD: std::ops::Range<usize> = idx::HP..idx::LOCKIN + 1;

/// The rows a step computes: all but [`HELD`].
const LIVE_LEN: usize = N - 2;
const LIVE_ROWS: [usize; LIVE_LEN] = {
    let mut r = [0; LIVE_LEN];
    let mut i = 0;
    while i < LIVE_LEN {
        r[i] = if i < idx::HP { i } else { i + 2 };
        i += 1;
    }
    r
};
const _: () = assert!(idx::LOCKIN + 1 == idx::MECH && idx::INT + 2 == idx::HP);

/// The index in a [`Live`] vector of the state `i` (not one of [`HELD`]).
#[inline(always)]
const fn live_index(i: usize) -> usize {
    if i < idx::HP {
        i
    } else {
        i - 2
    }
}

/// The states that feed nothing back: the sense pairs, `ψ`, the step integrals and the
/// lock-in.
const OUTPUT_ONLY: [usize; 9] = [
    idx::SENSE,
    idx::SENSE + 1,
    idx::SENSE + 2,
    idx::SENSE + 3,
    idx::PSI,
    idx::INT,
    idx::INT + 1,
    idx::HP,
    idx::LOCKIN,
];

/// Whether a column is zero outside [`OUTPUT_ROWS`].
fn output_only(col: &[f64; N]) -> bool {
    (0..N)
        .filter(|i| !OUTPUT_ROWS.contains(i))
        .all(|i| col[i] == 0.0)
}

/// Whether a remainder bound is within [`ACCEPT`] (false for NaN).
#[inline]
fn accepted(e: f64) -> bool {
    e <= ACCEPT
}

/// The sense pairs: the filter output and its derivative, and their step integral, each
/// `I + jQ`, by the index of `I`.
const SENSE_PAIRS: [usize; 3] = [idx::SENSE, idx::SENSE + 2, idx::INT];

/// `(re + j im) e^{±jφ}` (`sign` ±1) given `(sin φ, cos φ)`.
#[inline(always)]
fn rotate(re: f64, im: f64, (sn, cn): (f64, f64), sign: f64) -> (f64, f64) {
    let s = sign * sn;
    (re * cn - im * s, im * cn + re * s)
}

/// Multiply the [`SENSE_PAIRS`] by `e^{±jφ}` (`sign` ±1) given `(sin φ, cos φ)`.
#[inline]
fn rotate_sense(y: &mut [f64; N], phase: (f64, f64), sign: f64) {
    for base in SENSE_PAIRS {
        (y[base], y[base + 1]) = rotate(y[base], y[base + 1], phase, sign);
    }
}

impl Slot {
    /// Build the operator of `key` (module docs); `None` if the reference or the `φ`s cannot
    /// be computed.
    fn build(key: &Key, cx: &Context, products: &mut u64) -> Option<Slot> {
        let model = cx.model;
        let inputs = Inputs {
            rate: key.rate_ref,
            drive_voltage: key.drive_voltage,
            temperature: key.temperature,
            ..model.inputs
        };
        let core = Core {
            model,
            mech: model.mech,
            inputs,
            omega_c: model.electronics.omega_c,
        };
        let w = cx.atol;
        let (y_r, omega_r) = core.steady_state(key.rate_ref, cx.omega_lock)?;
        let zero = [0.0; NOISE_INPUTS];
        let rate = key.rate_ref;
        let f_r = core.full(&y_r, &zero, rate);
        let l = core.jacobian(&y_r, omega_r, rate, w, cx.rtol);
        let f_rate = core.rate_derivative(&y_r, omega_r, rate);
        // Noise columns: the right-hand side is affine in the force, current and bias (unit
        // differences, exact up to rounding). The bias of the quadrature channel enters the
        // sense filter's second lane as the in-phase bias enters its first (the filter is the
        // same on both).
        let mut ncol = [[0.0; N]; NOISE_INPUTS];
        for (j, col) in ncol.iter_mut().enumerate().take(NOISE_INPUTS - 1) {
            let mut np = zero;
            np[j] = 1.0;
            let fp = core.full(&y_r, &np, rate);
            let f0 = core.full(&y_r, &zero, rate);
            *col = std::array::from_fn(|i| fp[i] - f0[i]);
        }
        ncol[7][idx::SENSE + 3] = ncol[6][idx::SENSE + 2];
        // The sense pairs and ψ feed nothing back: the φs on the block-triangular form (the
        // dense computation if a configuration ever coupled them back).
        const LOOP: usize = N - OUTPUT_ONLY.len();
        let d =
            Discretization::<N>::new_lower_counted::<LOOP, 9>(&l, key.h, w, &OUTPUT_ONLY, products)
                .or_else(|| Discretization::new_counted(&l, key.h, w, products))?;
        let c = matvec(&d.p1, &f_r);
        let g0 = matvec(&d.p1, &f_rate);
        let g1 = matvec(&d.p2, &f_rate);
        let gamma = std::array::from_fn(|j| matvec(&d.p1, &ncol[j]));
        let bound = Bound::new(&core, &y_r, omega_r, rate, w, cx.rtol, &d.p1)?;
        let finite = Self::holds_lock_in(&y_r, &d.phi, &[&c, &g0, &g1], &gamma, &bound)
            && d.phi.iter().flatten().all(|v| v.is_finite())
            && [c, g0, g1].iter().flatten().all(|v| v.is_finite())
            && gamma.iter().flatten().all(|v| v.is_finite());
        let base: [f64; N] = std::array::from_fn(|i| y_r[i] + c[i]);
        let corrections = std::array::from_fn(|m| match m {
            0 => live(&bound.v_theta),
            1..=4 => live(&bound.m_omega[m - 1]),
            _ => live(&bound.m_rate[m - 5]),
        });
        let phi_columns = Columns::new(&d.phi, true);
        let mut unit_mask = [0.0; OUTPUT_ROWS.end - OUTPUT_ROWS.start];
        for &k in &phi_columns.unit[..phi_columns.n_unit] {
            unit_mask[k as usize - OUTPUT_ROWS.start] = 1.0;
        }
        finite.then(|| Slot {
            key: *key,
            y_ref: y_r,
            phi_columns,
            unit_mask,
            gamma_columns: Columns::new(&gamma, false),
            phi: std::array::from_fn(|k| live(&d.phi[k])),
            base: live(&base),
            g0: live(&g0),
            g1: live(&g1),
            gamma: std::array::from_fn(|k| live(&gamma[k])),
            corrections,
            bound,
        })
    }

    /// Whether the [`HELD`] states are held by the operator exactly (their rows of `Φ` those
    /// of the identity and zero in every other vector, their columns zero outside their
    /// rows), as the step takes them to be.
    fn holds_lock_in(
        y_r: &[f64; N],
        phi: &Matrix<N>,
        vectors: &[&[f64; N]],
        gamma: &[[f64; N]; NOISE_INPUTS],
        b: &Bound,
    ) -> bool {
        let columns = (0..N).all(|k| {
            (0..N).all(|i| {
                let held = HELD.contains(&i) || HELD.contains(&k);
                !held || phi[k][i] == if i == k { 1.0 } else { 0.0 }
            })
        });
        let mut rest = vectors
            .iter()
            .copied()
            .chain(gamma)
            .chain([y_r, &b.v_theta])
            .chain(&b.m_omega)
            .chain(&b.m_rate);
        columns && rest.all(|v| HELD.clone().all(|i| v[i] == 0.0))
    }

    /// The exact step of the linearized system (module docs): the [`LIVE_ROWS`] of the end
    /// state, the sense pairs in the frame of the interval's jitter. The sense filter sees its
    /// input rotated by the interval's `e^{−jφ_n}` and feeds nothing back, and it is the same
    /// filter on both lanes, so in the frame `e^{jφ_n}` × its state it is the system without
    /// jitter: the step rotates the sense pairs in and steps the `φ_n = 0` system; the caller
    /// rotates them back.
    #[inline]
    fn propagate(
        &self,
        y: &[f64; N],
        start: &StatePart,
        rate0: f64,
        rate1: f64,
        noise: Option<&IntervalNoise>,
    ) -> Live {
        let mut x: [f64; N] = std::array::from_fn(|i| y[i] - self.y_ref[i]);
        if let Some(z) = noise.filter(|z| z.phase.0 != 0.0) {
            for base in SENSE_PAIRS {
                let (re, im) = rotate(y[base], y[base + 1], z.phase, 1.0);
                x[base] = re - self.y_ref[base];
                x[base + 1] = im - self.y_ref[base + 1];
            }
        }
        // y_r + P₁ f_r + Φ (y₀ − y_r) over the live rows.
        let mut a = self.base;
        add_columns(&mut a, &self.phi, &x, &self.phi_columns);
        // The second-order terms held at their start values: the phase detector's curvature
        // and the NCO frequency offset and the rate times the mechanical deviation.
        let xm = [
            x[idx::MECH],
            x[idx::MECH + 1],
            x[idx::MECH + 2],
            x[idx::MECH + 3],
        ];
        let (dw, dr) = (start.dw, start.dr);
        let factors = [
            start.e_theta,
            dw * xm[0],
            dw * xm[1],
            dw * xm[2],
            dw * xm[3],
            dr * xm[0],
            dr * xm[1],
            dr * xm[2],
            dr * xm[3],
        ];
        for (c, v) in self.corrections.iter().zip(factors) {
            for r in 0..LIVE_LEN {
                a[r] += c[r] * v;
            }
        }
        let (d0, dd) = (rate0 - self.key.rate_ref, rate1 - rate0);
        for r in 0..LIVE_LEN {
            a[r] += self.g0[r] * d0;
        }
        if dd != 0.0 {
            for r in 0..LIVE_LEN {
                a[r] += self.g1[r] * dd;
            }
        }
        if let Some(z) = noise {
            add_columns(&mut a, &self.gamma, &z.n, &self.gamma_columns);
        }
        // The unit columns (ψ, the step integrals: nothing in the interval depends on them)
        // in the OUTPUT_ROWS, before HELD (their live index is the state's), by the mask:
        // no index computed at run time, so `a` stays in registers.
        for r in OUTPUT_ROWS {
            a[r] += self.unit_mask[r - OUTPUT_ROWS.start] * x[r];
        }
        a
    }

    /// What the step and its bound need of the state `y` apart from the rate (module docs).
    /// The sense pairs and `ψ` do not enter.
    #[inline(always)]
    fn state_core(&self, y: &[f64; N]) -> StateCore {
        self.core_at(|i| y[i])
    }

    /// [`state_core`](Self::state_core) of the state whose component `i` is `y(i)` (the
    /// drive pair, `z` and the mechanical phasors are read).
    #[inline(always)]
    fn core_at(&self, y: impl Fn(usize) -> f64) -> StateCore {
        let b = &self.bound;
        let r = &self.y_ref;
        let xi = y(idx::DRIVE) - r[idx::DRIVE];
        let xq = y(idx::DRIVE + 1) - r[idx::DRIVE + 1];
        let theta = phase_detector(y(idx::DRIVE + 1), y(idx::DRIVE));
        StateCore {
            near: xi * xi + xq * xq <= 0.01 * b.drive_r2,
            theta,
            e_theta: theta - b.theta_r - (b.grad_theta[0] * xi + b.grad_theta[1] * xq),
            dw: b.kp * (theta - b.theta_r) + (y(idx::Z) - r[idx::Z]),
            q: std::array::from_fn(|k| (y(idx::MECH + k) - r[idx::MECH + k]) * b.inv_wq[k]),
        }
    }

    /// [`state_core`](Self::state_core) at the rate `rate`: `e` infinite where the drive
    /// phasor is not within a tenth of its length of the reference (a NaN fails the test too).
    #[inline(always)]
    fn state_part(&self, c: &StateCore, rate: f64) -> StatePart {
        let b = &self.bound;
        let dr = rate - self.key.rate_ref;
        let (aw, ar) = (c.dw.abs(), dr.abs());
        let e = b.a_pp[0][0] * aw * aw + 2.0 * b.a_pp[0][1] * aw * ar + b.a_pp[1][1] * ar * ar;
        StatePart {
            e: if c.near { e } else { f64::INFINITY },
            dw: c.dw,
            dr,
            e_theta: c.e_theta,
            dwq: std::array::from_fn(|k| c.dw * c.q[k]),
            drq: std::array::from_fn(|k| dr * c.q[k]),
        }
    }
}

impl Bound {
    /// `E` of an interval from its ends: the terms bounded as they are at the larger end; the
    /// corrected ones (`e_θ`, `δω δQ`, `δΩ δQ`, held at their start values by the step) by
    /// their change over the interval; the force terms with the interval's `noise_factors`.
    #[inline(always)]
    fn interval(&self, s: &StatePart, e: &StatePart, (n_w, n_r): (f64, f64)) -> f64 {
        let mut corrected = self.a_theta * (e.e_theta - s.e_theta).abs();
        for k in 0..4 {
            corrected += self.a_omega[k] * (e.dwq[k] - s.dwq[k]).abs()
                + self.a_rate[k] * (e.drq[k] - s.drq[k]).abs();
        }
        s.e.max(e.e)
            + corrected
            + s.dw.abs().max(e.dw.abs()) * n_w
            + s.dr.abs().max(e.dr.abs()) * n_r
    }
}

impl Bound {
    /// The corrections and constants at the reference: the mixed derivatives accurately (the
    /// mechanical columns are affine in `Q`, so differences over a whole scale; Richardson's
    /// central differences in `ω` at 1 and 2 rad/s and in `Ω` at 0.25 and 0.5 rad/s), the
    /// bounded terms by plain differences (1 % of the envelope's damping rate in `ω`, 0.01
    /// rad/s in `Ω`).
    fn new(
        core: &Core,
        y_r: &[f64; N],
        omega_r: f64,
        rate_r: f64,
        w: &[f64; N],
        rtol: f64,
        p1: &Matrix<N>,
    ) -> Option<Bound> {
        let theta_r = phase_detector(y_r[idx::DRIVE + 1], y_r[idx::DRIVE]);
        let m = &core.mech;
        let width = (m.c[0][0] / (2.0 * m.m)).abs();
        let eps = [1e-2 * width, 1e-2];
        let zero = [0.0; NOISE_INPUTS];
        // ‖v‖_w of an effect over the interval.
        let size = |v: &[f64; N]| -> f64 {
            v.iter()
                .zip(w)
                .map(|(a, b)| a.abs() / b)
                .fold(0.0, f64::max)
        };
        // F at ω_r + δω, rate_r + δΩ with the state, noise and θ given.
        let at = |y: &[f64; N], n: &[f64; NOISE_INPUTS], dp: [f64; 2], theta: f64| {
            core.eval(y, n, theta, omega_r + dp[0], rate_r + dp[1])
        };
        // P₁ ∂ₚ J[:, Qₖ] for p = ω (0) or Ω (1).
        let mixed = |p: usize, k: usize| -> [f64; N] {
            let j = idx::MECH + k;
            let s = w[j] / rtol;
            let (mut yu, mut yl) = (*y_r, *y_r);
            yu[j] += s;
            yl[j] -= s;
            let h = [1.0, 0.25][p];
            let dcol = |e: f64| -> [f64; N] {
                let mut dp = [0.0; 2];
                dp[p] = e;
                let neg = [-dp[0], -dp[1]];
                let (a, b) = (at(&yu, &zero, dp, theta_r), at(&yl, &zero, dp, theta_r));
                let (c, d) = (at(&yu, &zero, neg, theta_r), at(&yl, &zero, neg, theta_r));
                std::array::from_fn(|i| ((a[i] - b[i]) - (c[i] - d[i])) / (4.0 * s * e))
            };
            let (d1, d2) = (dcol(h), dcol(2.0 * h));
            let v: [f64; N] = std::array::from_fn(|i| (4.0 * d1[i] - d2[i]) / 3.0);
            matvec(p1, &v)
        };
        let m_omega: [[f64; N]; 4] = std::array::from_fn(|k| mixed(0, k));
        let m_rate: [[f64; N]; 4] = std::array::from_fn(|k| mixed(1, k));
        let a_omega = std::array::from_fn(|k| size(&m_omega[k]) * w[idx::MECH + k]);
        let a_rate = std::array::from_fn(|k| size(&m_rate[k]) * w[idx::MECH + k]);
        let unit = |i: usize, s: f64| -> [f64; 2] {
            let mut v = [0.0; 2];
            v[i] = s * eps[i];
            v
        };
        let f0 = at(y_r, &zero, [0.0; 2], theta_r);
        let mut a_pp = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let v: [f64; N] = if i == j {
                    let (a, b) = (
                        at(y_r, &zero, unit(i, 1.0), theta_r),
                        at(y_r, &zero, unit(i, -1.0), theta_r),
                    );
                    std::array::from_fn(|k| 0.5 * (a[k] - 2.0 * f0[k] + b[k]) / (eps[i] * eps[i]))
                } else {
                    let pp = |si: f64, sj: f64| {
                        let mut d = unit(i, si);
                        d[j] = sj * eps[j];
                        at(y_r, &zero, d, theta_r)
                    };
                    let (a, b, c, d) = (pp(1.0, 1.0), pp(1.0, -1.0), pp(-1.0, 1.0), pp(-1.0, -1.0));
                    std::array::from_fn(|k| {
                        0.5 * (a[k] - b[k] - c[k] + d[k]) / (4.0 * eps[i] * eps[j])
                    })
                };
                a_pp[i][j] = size(&matvec(p1, &v));
            }
        }
        let mut a_force = [[0.0; 4]; 2];
        for (p, row) in a_force.iter_mut().enumerate() {
            let (up, dn) = (unit(p, 1.0), unit(p, -1.0));
            let (bu, bl) = (at(y_r, &zero, up, theta_r), at(y_r, &zero, dn, theta_r));
            for (k, a) in row.iter_mut().enumerate() {
                let mut nk = zero;
                nk[k] = 1.0;
                let (u, l) = (at(y_r, &nk, up, theta_r), at(y_r, &nk, dn, theta_r));
                let v: [f64; N] =
                    std::array::from_fn(|i| ((u[i] - bu[i]) - (l[i] - bl[i])) / (2.0 * eps[p]));
                *a = size(&matvec(p1, &v));
            }
        }
        let kp = core.model.electronics.gains.kp;
        let (ta, tb) = (
            at(y_r, &zero, [0.0; 2], theta_r + 1.0),
            at(y_r, &zero, [0.0; 2], theta_r - 1.0),
        );
        let f_omega = core.omega_derivative(y_r, theta_r, omega_r, rate_r);
        let v: [f64; N] = std::array::from_fn(|i| (ta[i] - tb[i]) / 2.0 + kp * f_omega[i]);
        let v_theta = matvec(p1, &v);
        let drive_r2 = y_r[idx::DRIVE].powi(2) + y_r[idx::DRIVE + 1].powi(2);
        let bound = Bound {
            theta_r,
            kp,
            drive_r2,
            grad_theta: [-y_r[idx::DRIVE + 1] / drive_r2, y_r[idx::DRIVE] / drive_r2],
            a_theta: size(&v_theta),
            v_theta,
            m_omega,
            m_rate,
            a_omega,
            a_rate,
            a_pp,
            a_force,
            inv_wq: std::array::from_fn(|k| 1.0 / w[idx::MECH + k]),
        };
        bound.is_finite().then_some(bound)
    }

    /// The force terms' factors of an interval's noise: `Σⱼ a_force[p][j] |Fⱼ|` for `p = ω, Ω`.
    #[inline]
    fn noise_factors(&self, n: &[f64; NOISE_INPUTS]) -> (f64, f64) {
        let (mut w, mut r) = (0.0, 0.0);
        for k in 0..4 {
            w += self.a_force[0][k] * n[k].abs();
            r += self.a_force[1][k] * n[k].abs();
        }
        (w, r)
    }

    fn is_finite(&self) -> bool {
        let v = [self.theta_r, self.drive_r2, self.a_theta];
        v.iter()
            .chain(&self.grad_theta)
            .chain(&self.v_theta)
            .chain(self.m_omega.iter().flatten())
            .chain(self.m_rate.iter().flatten())
            .chain(&self.a_omega)
            .chain(&self.a_rate)
            .chain(self.a_pp.iter().flatten())
            .chain(self.a_force.iter().flatten())
            .chain(&self.inv_wq)
            .all(|x| x.is_finite())
            && self.drive_r2 > 0.0
    }
}
