//! Linear single-track ("bicycle") model of a car's lateral and yaw dynamics, driven
//! by a steering scenario. Physics only: no FMI here.
//!
//! # Model
//! Body-fixed axes, constant forward speed `u`, small angles. States: lateral velocity
//! `v_y` (m/s), yaw rate `r` (rad/s), yaw angle `ψ` (rad) and lateral position `Y` (m)
//! in the road frame. With the road-wheel steering angle `δ(t)`:
//!
//! ```text
//! F_yf = C_f (δ − (v_y + a r)/u)          front axle lateral force (N)
//! F_yr = C_r (−(v_y − b r)/u)              rear axle lateral force (N)
//! m (v_y' + u r) = F_yf + F_yr
//! I_z r'         = a F_yf − b F_yr
//! ψ' = r,    Y' = v_y + u ψ                (linearised kinematics)
//! a_y = v_y' + u r = (F_yf + F_yr)/m       lateral acceleration at the centre of mass
//! ```
//!
//! `m` mass, `I_z` yaw inertia, `a`/`b` distances of the front/rear axle from the
//! centre of mass, `L = a + b`, `C_f`/`C_r` axle cornering stiffnesses. The steady-state
//! yaw-rate gain and the understeer gradient are
//!
//! ```text
//! r/δ = u / (L (1 + K u²)),      K = m (b C_r − a C_f) / (L² C_f C_r).
//! ```
//!
//! # Steering
//! `δ = (δ_sw,scenario(t) + δ_sw,input(t)) / i_s`: the steering-wheel angle of the
//! scenario plus an external input (held, or extrapolated linearly from its time
//! derivative), divided by the steering ratio `i_s`. Scenarios (`τ = t − t₀`, `A`
//! amplitude, `T = 1/f`, `D` dwell):
//! * step steer: `A` for `τ ≥ 0`;
//! * sine steer: `A sin(2π f τ)` for `τ ≥ 0`;
//! * double lane change (ISO 3888-style): one full sine period `A sin(2π τ/T)` to change
//!   lane, a straight dwell `D`, and the mirrored period `−A sin(2π (τ − T − D)/T)` to
//!   change back; zero before and after.
//!
//! # Integration
//! The system is linear with a piecewise-smooth input. A step `[t, t + h]` is split at
//! the scenario's breakpoints (where the input or its derivative jumps); each piece is
//! integrated with [`Dop853`] (8th order), the input formula of that piece being used
//! up to and including its end points, so no stage sees the other side of a jump. The
//! integrator's step size carries over between steps and is reset at breakpoints.

use solver::ode::{Dop853, Integrator, OdeError, OdeSystem, Options, StepMemory, Tolerance};
use solver::subnormal::FlushSubnormals;

/// Why a vehicle could not be built or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A parameter is outside its domain.
    #[error("parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value.
        value: f64,
        /// Domain.
        reason: &'static str,
    },
    /// A saved state value outside its domain (a crafted or corrupt state).
    #[error("state {name} = {value}: {reason}")]
    InvalidState {
        /// Which value.
        name: &'static str,
        /// Value.
        value: f64,
        /// Domain.
        reason: &'static str,
    },
    /// A step needed more work than its budget ([`Vehicle::advance_within`]); the vehicle
    /// is at the last accepted time.
    #[error("the step needs more work than its budget of {limit} internal steps (one internal step: the work of 12 right-hand-side evaluations; see max_internal_steps); it was stopped at t = {reached}")]
    WorkLimit {
        /// The internal steps it was given.
        limit: u64,
        /// The time reached (s).
        reached: f64,
    },
    /// The integrator failed.
    #[error("integration failed: {0}")]
    Integration(#[from] OdeError),
}

/// Most attempted integrator steps in one call of the integrator, whatever the budget of
/// the step ([`Options`]' default).
const INTEGRATOR_MAX_STEPS: usize = 1_000_000;

/// Right-hand-side evaluations in one internal step, the unit of a step's work budget:
/// one attempted DOP853 step (0.3–0.5 µs for this system on a 2020s x86-64 core).
pub const EVALUATIONS_PER_STEP: u64 = 12;

/// Evaluations charged for one call of the integrator besides its own (its set-up and
/// reset at a steering breakpoint).
const EVALUATIONS_PER_CALL: u64 = 4;

/// Vehicle parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleParams {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Yaw moment of inertia `I_z` (kg m²).
    pub yaw_inertia: f64,
    /// Centre of mass to front axle `a` (m).
    pub cg_to_front_axle: f64,
    /// Centre of mass to rear axle `b` (m).
    pub cg_to_rear_axle: f64,
    /// Front axle cornering stiffness `C_f` (N/rad).
    pub cornering_stiffness_front: f64,
    /// Rear axle cornering stiffness `C_r` (N/rad).
    pub cornering_stiffness_rear: f64,
    /// Forward speed `u` (m/s).
    pub speed: f64,
    /// Steering ratio `i_s` (steering-wheel angle / road-wheel angle).
    pub steering_ratio: f64,
}

impl Default for VehicleParams {
    /// A mid-size passenger car at 72 km/h (slightly understeering).
    fn default() -> Self {
        VehicleParams {
            mass: 1500.0,
            yaw_inertia: 2500.0,
            cg_to_front_axle: 1.2,
            cg_to_rear_axle: 1.6,
            cornering_stiffness_front: 80_000.0,
            cornering_stiffness_rear: 90_000.0,
            speed: 20.0,
            steering_ratio: 16.0,
        }
    }
}

impl VehicleParams {
    /// Check every parameter is finite and positive.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let checks = [
            ("mass", self.mass),
            ("yaw_inertia", self.yaw_inertia),
            ("cg_to_front_axle", self.cg_to_front_axle),
            ("cg_to_rear_axle", self.cg_to_rear_axle),
            ("cornering_stiffness_front", self.cornering_stiffness_front),
            ("cornering_stiffness_rear", self.cornering_stiffness_rear),
            ("speed", self.speed),
            ("steering_ratio", self.steering_ratio),
        ];
        for (name, value) in checks {
            if !(value.is_finite() && value > 0.0) {
                return Err(VehicleError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        // Derived quantities: finite parameters can still overflow in the model's
        // combinations of them (1e308 kg, a stiffness of 1e308 N/rad, ...).
        let (a, b) = self.state_space();
        let derived = [
            ("wheelbase", self.wheelbase()),
            ("understeer_gradient", self.understeer_gradient()),
            ("yaw_rate_gain", self.yaw_rate_gain()),
        ];
        let entries = a.iter().flatten().chain(b.iter());
        for (name, value) in derived
            .into_iter()
            .chain(entries.map(|&x| ("state-space matrix entry", x)))
        {
            if !value.is_finite() {
                return Err(VehicleError::InvalidParameter {
                    name,
                    value,
                    reason: "derived from the parameters, must be finite (a parameter is outside the model's domain)",
                });
            }
        }
        Ok(())
    }

    /// Check that the road-wheel angle `delta` (from the steering value `name` = `value`)
    /// gives a finite front axle force, lateral acceleration and yaw acceleration (steering
    /// that overflows them is outside the model's domain).
    pub fn check_steering(
        &self,
        name: &'static str,
        value: f64,
        delta: f64,
    ) -> Result<(), VehicleError> {
        let force = self.cornering_stiffness_front * delta;
        let accel = force / self.mass;
        let turn = self.cg_to_front_axle * force / self.yaw_inertia;
        if [delta, force, accel, turn].iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(VehicleError::InvalidParameter {
                name,
                value,
                reason: "its road-wheel angle gives a non-finite tyre force or acceleration",
            })
        }
    }

    /// Wheelbase `L = a + b` (m).
    pub fn wheelbase(&self) -> f64 {
        self.cg_to_front_axle + self.cg_to_rear_axle
    }

    /// Understeer gradient `K = m (b C_r − a C_f)/(L² C_f C_r)` (rad s²/m²).
    pub fn understeer_gradient(&self) -> f64 {
        let l = self.wheelbase();
        self.mass
            * (self.cg_to_rear_axle * self.cornering_stiffness_rear
                - self.cg_to_front_axle * self.cornering_stiffness_front)
            / (l * l * self.cornering_stiffness_front * self.cornering_stiffness_rear)
    }

    /// Steady-state yaw-rate gain `r/δ = u/(L (1 + K u²))` (1/s, per rad of road-wheel
    /// angle).
    pub fn yaw_rate_gain(&self) -> f64 {
        let u = self.speed;
        u / (self.wheelbase() * (1.0 + self.understeer_gradient() * u * u))
    }

    /// The system `x' = A x + B δ` with `x = [v_y, r, ψ, Y]`, as `(A, B)`.
    pub fn state_space(&self) -> ([[f64; 4]; 4], [f64; 4]) {
        let VehicleParams {
            mass: m,
            yaw_inertia: iz,
            cg_to_front_axle: a,
            cg_to_rear_axle: b,
            cornering_stiffness_front: cf,
            cornering_stiffness_rear: cr,
            speed: u,
            ..
        } = *self;
        let am = [
            [
                -(cf + cr) / (m * u),
                (b * cr - a * cf) / (m * u) - u,
                0.0,
                0.0,
            ],
            [
                (b * cr - a * cf) / (iz * u),
                -(a * a * cf + b * b * cr) / (iz * u),
                0.0,
                0.0,
            ],
            [0.0, 1.0, 0.0, 0.0],
            [1.0, 0.0, u, 0.0],
        ];
        let bm = [cf / m, a * cf / iz, 0.0, 0.0];
        (am, bm)
    }

    /// Axle forces `(F_yf, F_yr)` at state `(v_y, r)` and road-wheel angle `δ`.
    pub fn axle_forces(&self, vy: f64, r: f64, delta: f64) -> (f64, f64) {
        let u = self.speed;
        let fyf = self.cornering_stiffness_front * (delta - (vy + self.cg_to_front_axle * r) / u);
        let fyr = -self.cornering_stiffness_rear * (vy - self.cg_to_rear_axle * r) / u;
        (fyf, fyr)
    }
}

/// The steering scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// No scenario: only the external input steers.
    External = 1,
    /// Step steer.
    StepSteer = 2,
    /// Continuous sine steer.
    SineSteer = 3,
    /// ISO 3888-style double lane change.
    DoubleLaneChange = 4,
}

impl Scenario {
    /// From the enumeration value.
    pub fn from_value(v: i32) -> Option<Self> {
        Some(match v {
            1 => Scenario::External,
            2 => Scenario::StepSteer,
            3 => Scenario::SineSteer,
            4 => Scenario::DoubleLaneChange,
            _ => return None,
        })
    }
}

/// Scenario parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steering {
    /// Which scenario.
    pub scenario: Scenario,
    /// Steering-wheel amplitude `A` (rad).
    pub amplitude: f64,
    /// Start time `t₀` (s).
    pub start_time: f64,
    /// Frequency `f` (Hz) of the sine steer; `1/f` is the duration of one lane change.
    pub frequency: f64,
    /// Straight dwell `D` between the two lane changes (s).
    pub dwell: f64,
}

impl Default for Steering {
    fn default() -> Self {
        Steering {
            scenario: Scenario::DoubleLaneChange,
            amplitude: 30f64.to_radians(),
            start_time: 1.0,
            frequency: 0.5,
            dwell: 1.0,
        }
    }
}

/// The smooth piece of a scenario that applies on an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    Zero,
    Constant(f64),
    /// `sign · A sin(2π f (t − origin))`.
    Sine {
        origin: f64,
        sign: f64,
    },
}

impl Steering {
    /// Check the scenario parameters.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let bad = |name, value, reason| {
            Err(VehicleError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if !self.amplitude.is_finite() {
            return bad("steering_amplitude", self.amplitude, "must be finite");
        }
        if !self.start_time.is_finite() {
            return bad("steering_start_time", self.start_time, "must be finite");
        }
        if !(self.frequency.is_finite() && self.frequency > 0.0) {
            return bad(
                "steering_frequency",
                self.frequency,
                "must be finite and > 0",
            );
        }
        if !(self.dwell.is_finite() && self.dwell >= 0.0) {
            return bad("lane_change_dwell", self.dwell, "must be finite and >= 0");
        }
        let (bps, n) = self.breakpoints();
        if let Some(&b) = bps[..n].iter().find(|b| !b.is_finite()) {
            return bad(
                "steering_start_time",
                b,
                "gives a non-finite scenario breakpoint",
            );
        }
        Ok(())
    }

    /// Check that the scenario can be evaluated from time `t` on: its sine's phase
    /// `2π f (t − t₀)` (also at the last breakpoint) is finite.
    pub fn check_time(&self, t: f64) -> Result<(), VehicleError> {
        let (bps, n) = self.breakpoints();
        let last = bps[..n].iter().copied().fold(t, f64::max);
        for x in [t, last] {
            let phase = std::f64::consts::TAU * self.frequency * (x - self.start_time);
            if !phase.is_finite() {
                return Err(VehicleError::InvalidParameter {
                    name: "startTime",
                    value: t,
                    reason: "the scenario's phase 2 pi f (t - t0) overflows from there",
                });
            }
        }
        Ok(())
    }

    /// Times where the scenario's input or its derivative is not smooth.
    pub fn breakpoints(&self) -> ([f64; 4], usize) {
        let t0 = self.start_time;
        let period = 1.0 / self.frequency;
        match self.scenario {
            Scenario::External => ([0.0; 4], 0),
            Scenario::StepSteer | Scenario::SineSteer => ([t0, 0.0, 0.0, 0.0], 1),
            Scenario::DoubleLaneChange => (
                [
                    t0,
                    t0 + period,
                    t0 + period + self.dwell,
                    t0 + 2.0 * period + self.dwell,
                ],
                4,
            ),
        }
    }

    /// The piece that applies at `t` (right-continuous at breakpoints).
    fn piece(&self, t: f64) -> Piece {
        let t0 = self.start_time;
        if t < t0 {
            return Piece::Zero;
        }
        let period = 1.0 / self.frequency;
        match self.scenario {
            Scenario::External => Piece::Zero,
            Scenario::StepSteer => Piece::Constant(self.amplitude),
            Scenario::SineSteer => Piece::Sine {
                origin: t0,
                sign: 1.0,
            },
            Scenario::DoubleLaneChange => {
                let t1 = t0 + period;
                let t2 = t1 + self.dwell;
                let t3 = t2 + period;
                if t < t1 {
                    Piece::Sine {
                        origin: t0,
                        sign: 1.0,
                    }
                } else if t < t2 {
                    Piece::Zero
                } else if t < t3 {
                    Piece::Sine {
                        origin: t2,
                        sign: -1.0,
                    }
                } else {
                    Piece::Zero
                }
            }
        }
    }

    fn eval(&self, piece: Piece, t: f64) -> f64 {
        match piece {
            Piece::Zero => 0.0,
            Piece::Constant(c) => c,
            Piece::Sine { origin, sign } => {
                sign * self.amplitude
                    * (std::f64::consts::TAU * self.frequency * (t - origin)).sin()
            }
        }
    }

    /// Steering-wheel angle of the scenario at `t` (rad).
    pub fn wheel_angle(&self, t: f64) -> f64 {
        self.eval(self.piece(t), t)
    }
}

/// The external steering-wheel input: `u(t) = value + rate (t − since)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputRamp {
    /// Value at `since` (rad).
    pub value: f64,
    /// Time derivative (rad/s).
    pub rate: f64,
    /// Time the value was set (s).
    pub since: f64,
}

impl InputRamp {
    /// The input at `t`.
    pub fn at(&self, t: f64) -> f64 {
        self.value + self.rate * (t - self.since)
    }

    /// The three numbers with their names (for checks of saved states).
    pub fn named(&self) -> [(&'static str, f64); 3] {
        [
            ("steering_input value", self.value),
            ("steering_input rate", self.rate),
            ("steering_input since", self.since),
        ]
    }
}

/// The right-hand side on one smooth piece.
struct Rhs<'a> {
    p: &'a VehicleParams,
    steering: &'a Steering,
    piece: Piece,
    input: InputRamp,
}

impl Rhs<'_> {
    fn delta(&self, t: f64) -> f64 {
        (self.steering.eval(self.piece, t) + self.input.at(t)) / self.p.steering_ratio
    }
}

impl OdeSystem for Rhs<'_> {
    fn dim(&self) -> usize {
        4
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let p = self.p;
        let (vy, r, psi) = (y[0], y[1], y[2]);
        let (fyf, fyr) = p.axle_forces(vy, r, self.delta(t));
        dydt[0] = (fyf + fyr) / p.mass - p.speed * r;
        dydt[1] = (p.cg_to_front_axle * fyf - p.cg_to_rear_axle * fyr) / p.yaw_inertia;
        dydt[2] = r;
        dydt[3] = vy + p.speed * psi;
    }
}

/// Absolute tolerance of the states (m/s, rad/s, rad, m): far below any value of
/// interest, so the relative tolerance governs.
pub const ATOL: f64 = 1e-12;

/// A vehicle in motion: parameters, scenario, input, state and integrator.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Parameters.
    pub params: VehicleParams,
    /// Steering scenario.
    pub steering: Steering,
    /// External steering-wheel input.
    pub input: InputRamp,
    /// Time (s).
    pub t: f64,
    /// State `[v_y, r, ψ, Y]`.
    pub x: [f64; 4],
    rtol: f64,
    integrator: Dop853,
    /// Right-hand-side evaluations charged to the last [`advance_within`]
    /// (Self::advance_within), its call overheads included (derived data, not state).
    pub work_spent: u64,
}

impl Vehicle {
    /// A vehicle at rest laterally (`x = 0`) at time `t`, integrating with relative
    /// tolerance `rtol`.
    pub fn new(
        params: VehicleParams,
        steering: Steering,
        rtol: f64,
        t: f64,
    ) -> Result<Self, VehicleError> {
        params.validate()?;
        steering.validate()?;
        steering.check_time(t)?;
        let amplitude = steering.amplitude;
        let delta = amplitude.abs() / params.steering_ratio;
        params.check_steering("steering_amplitude", amplitude, delta)?;
        let integrator = Dop853::new(4, options(rtol))?;
        Ok(Vehicle {
            params,
            steering,
            input: InputRamp {
                since: t,
                ..InputRamp::default()
            },
            t,
            x: [0.0; 4],
            rtol,
            integrator,
            work_spent: 0,
        })
    }

    /// Relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// Road-wheel angle `δ` at the current time (rad).
    pub fn steering_angle(&self) -> f64 {
        (self.steering.wheel_angle(self.t) + self.input.at(self.t)) / self.params.steering_ratio
    }

    /// Lateral acceleration `a_y = (F_yf + F_yr)/m` at the current time (m/s²).
    pub fn lateral_acceleration(&self) -> f64 {
        let (fyf, fyr) = self
            .params
            .axle_forces(self.x[0], self.x[1], self.steering_angle());
        (fyf + fyr) / self.params.mass
    }

    /// Advance from the current time to `t_end`, splitting at the scenario's
    /// breakpoints. Returns the breakpoints crossed. On error the vehicle is at the
    /// last accepted time.
    pub fn advance(&mut self, t_end: f64) -> Result<usize, VehicleError> {
        self.advance_within(t_end, u64::MAX)
    }

    /// [`advance`](Self::advance) with a work budget of `max_internal_steps` internal steps
    /// of [`EVALUATIONS_PER_STEP`] right-hand-side evaluations each, over every piece
    /// between breakpoints (each integrator call charged its evaluations, the initial step
    /// size's and rejected steps' included, and [`EVALUATIONS_PER_CALL`] more), so that a
    /// step of any size returns in bounded time; one that needs more fails with
    /// [`VehicleError::WorkLimit`], the vehicle at the last accepted time. The count is
    /// deterministic (the same on any machine).
    pub fn advance_within(
        &mut self,
        t_end: f64,
        max_internal_steps: u64,
    ) -> Result<usize, VehicleError> {
        let (bps, nbp) = self.steering.breakpoints();
        let mut crossed = 0;
        // A vehicle coming to rest must not cost a hundred times more.
        let _flush = FlushSubnormals::new();
        let budget = max_internal_steps.saturating_mul(EVALUATIONS_PER_STEP);
        let mut left = budget;
        self.work_spent = 0;
        while self.t < t_end {
            let next_bp = bps[..nbp]
                .iter()
                .copied()
                .filter(|&b| b > self.t && b < t_end)
                .fold(f64::INFINITY, f64::min);
            let seg_end = next_bp.min(t_end);
            let piece = self.steering.piece(0.5 * (self.t + seg_end));
            let rhs = Rhs {
                p: &self.params,
                steering: &self.steering,
                piece,
                input: self.input,
            };
            let mut t = self.t;
            let steps_left = left.saturating_sub(EVALUATIONS_PER_CALL) / EVALUATIONS_PER_STEP;
            let cap = steps_left.min(INTEGRATOR_MAX_STEPS as u64);
            let exhausted = |reached| VehicleError::WorkLimit {
                limit: max_internal_steps,
                reached,
            };
            if cap == 0 {
                return Err(exhausted(t));
            }
            self.integrator.set_max_steps(cap as usize);
            let before = self.integrator.stats().rhs_evals as u64;
            let result = self
                .integrator
                .integrate(&rhs, &mut t, &mut self.x, seg_end);
            let evals = self.integrator.stats().rhs_evals as u64 - before;
            self.t = t;
            // May overrun what was left by the initial step's evaluations and the last
            // attempt's: the next piece then finds nothing left.
            left = left.saturating_sub(evals + EVALUATIONS_PER_CALL);
            self.work_spent = budget - left;
            match result {
                Err(OdeError::TooManySteps { .. }) if cap < INTEGRATOR_MAX_STEPS as u64 => {
                    return Err(exhausted(t))
                }
                r => r?,
            }
            self.t = seg_end;
            if seg_end < t_end {
                crossed += 1;
                self.integrator.reset();
            }
        }
        Ok(crossed)
    }

    /// The integrator's step memory (for saving a state).
    pub fn step_memory(&self) -> StepMemory {
        self.integrator.memory()
    }

    /// Rebuild from saved numbers (the inverse of reading `params`, `steering`,
    /// `input`, `t`, `x`, [`rtol`](Self::rtol) and [`step_memory`](Self::step_memory)),
    /// refusing any a running vehicle never holds: parameters as [`Vehicle::new`]
    /// checks them, a non-finite time, state or input, a step memory that is not finite
    /// and positive.
    pub fn from_parts(
        params: VehicleParams,
        steering: Steering,
        input: InputRamp,
        t: f64,
        x: [f64; 4],
        rtol: f64,
        memory: StepMemory,
    ) -> Result<Self, VehicleError> {
        let names = ["v_y", "r", "psi", "Y"];
        let values = [("t", t)]
            .into_iter()
            .chain(names.into_iter().zip(x))
            .chain(input.named());
        for (name, value) in values {
            if !value.is_finite() {
                let reason = "must be finite";
                return Err(VehicleError::InvalidState {
                    name,
                    value,
                    reason,
                });
            }
        }
        let positive = [
            ("h_next", memory.h_next.unwrap_or(1.0)),
            ("h_prev", memory.h_prev),
            ("err_prev", memory.err_prev),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value >= 0.0) {
                let reason = "must be finite and >= 0";
                return Err(VehicleError::InvalidState {
                    name,
                    value,
                    reason,
                });
            }
        }
        let mut v = Vehicle::new(params, steering, rtol, t)?;
        v.input = input;
        v.x = x;
        v.integrator.restore(memory);
        Ok(v)
    }
}

fn options(rtol: f64) -> Options {
    Options {
        rtol,
        atol: Tolerance::Scalar(ATOL),
        ..Options::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use solver::linalg::expm;

    /// `e^{A t} x0 + ∫₀ᵗ e^{A s} ds B δ` for a constant `δ`, through the exponential of
    /// the augmented 5 × 5 matrix `[[A, B δ], [0, 0]]` (Van Loan), computed by the
    /// solver's scaling-and-squaring `expm` — independent of the ODE integrator.
    fn exact_constant_input(p: &VehicleParams, delta: f64, t: f64) -> [f64; 4] {
        let (a, b) = p.state_space();
        let m = faer::Mat::<f64>::from_fn(5, 5, |i, j| {
            if i < 4 && j < 4 {
                a[i][j] * t
            } else if i < 4 && j == 4 {
                b[i] * delta * t
            } else {
                0.0
            }
        });
        let e = expm(m.as_ref()).expect("expm");
        [e[(0, 4)], e[(1, 4)], e[(2, 4)], e[(3, 4)]]
    }

    #[test]
    fn defaults_are_valid_and_understeer() {
        let p = VehicleParams::default();
        p.validate().unwrap();
        // K = 1500 (1.6·90000 − 1.2·80000)/(2.8² · 80000 · 90000) = 1.27551e-3 s²/m².
        let k = p.understeer_gradient();
        assert!((k - 1500.0 * 48_000.0 / (7.84 * 7.2e9)).abs() < 1e-15);
        assert!(k > 0.0);
    }

    #[test]
    fn step_steer_settles_at_the_closed_form_yaw_gain() {
        let p = VehicleParams::default();
        let amp = 0.2; // steering-wheel rad
        let steering = Steering {
            scenario: Scenario::StepSteer,
            amplitude: amp,
            start_time: 0.5,
            ..Steering::default()
        };
        let mut v = Vehicle::new(p, steering, 1e-10, 0.0).unwrap();
        v.advance(20.0).unwrap();
        let delta = amp / p.steering_ratio;
        let r_ss = p.yaw_rate_gain() * delta;
        // The slowest eigenvalue of the (v_y, r) block has |Re λ| ≈ 7 1/s here, so 19.5 s
        // after the step the transient is below e^{-100}; the integrator error (rtol
        // 1e-10) bounds the difference.
        assert!(
            (v.x[1] - r_ss).abs() <= 1e-9 * r_ss.abs(),
            "{} vs {r_ss}",
            v.x[1]
        );
        // At steady state a_y = u r.
        assert!((v.lateral_acceleration() - p.speed * r_ss).abs() <= 1e-8 * (p.speed * r_ss).abs());
    }

    #[test]
    fn step_steer_transient_matches_the_matrix_exponential() {
        let p = VehicleParams::default();
        let amp = 0.3;
        let steering = Steering {
            scenario: Scenario::StepSteer,
            amplitude: amp,
            start_time: 0.25,
            ..Steering::default()
        };
        let mut v = Vehicle::new(p, steering, 1e-11, 0.0).unwrap();
        let delta = amp / p.steering_ratio;
        // Communication points that do not line up with the step time.
        let mut t = 0.0;
        for k in 1..=120 {
            let t_next = k as f64 * 0.0173;
            v.advance(t_next).unwrap();
            t = t_next;
            let exact = if t <= 0.25 {
                [0.0; 4]
            } else {
                exact_constant_input(&p, delta, t - 0.25)
            };
            for i in 0..4 {
                // Dop853 at rtol 1e-11 (global error a small multiple of rtol over a
                // few time constants) against expm (accurate to a few ulps times the
                // norm of A t, below 1e-13 here).
                let scale = exact[i].abs().max(1e-3);
                assert!(
                    (v.x[i] - exact[i]).abs() <= 1e-9 * scale,
                    "t = {t}, x[{i}] = {} vs {}",
                    v.x[i],
                    exact[i]
                );
            }
        }
        assert!(t > 2.0);
    }

    #[test]
    fn lane_change_matches_an_independent_fine_fixed_step_integration() {
        // Classical RK4 with 20 000 steps per second over the smooth pieces
        // (error ~ C h⁴ ≈ 1e-13 relative), stepping exactly onto the breakpoints.
        let p = VehicleParams::default();
        let s = Steering::default();
        let mut v = Vehicle::new(p, s, 1e-11, 0.0).unwrap();
        v.advance(6.0).unwrap();
        let (bps, n) = s.breakpoints();
        let mut knots = vec![0.0];
        knots.extend_from_slice(&bps[..n]);
        knots.push(6.0);
        let mut x = [0.0; 4];
        for w in knots.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            let rhs = Rhs {
                p: &p,
                steering: &s,
                piece: s.piece(0.5 * (t0 + t1)),
                input: InputRamp::default(),
            };
            let steps = ((t1 - t0) * 20_000.0).ceil() as usize;
            let h = (t1 - t0) / steps as f64;
            let mut t = t0;
            let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
                ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
            for _ in 0..steps {
                rhs.rhs(t, &x, &mut k1);
                for i in 0..4 {
                    tmp[i] = x[i] + 0.5 * h * k1[i];
                }
                rhs.rhs(t + 0.5 * h, &tmp, &mut k2);
                for i in 0..4 {
                    tmp[i] = x[i] + 0.5 * h * k2[i];
                }
                rhs.rhs(t + 0.5 * h, &tmp, &mut k3);
                for i in 0..4 {
                    tmp[i] = x[i] + h * k3[i];
                }
                rhs.rhs(t + h, &tmp, &mut k4);
                for i in 0..4 {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                t += h;
            }
        }
        for i in 0..4 {
            let scale = x[i].abs().max(1e-3);
            assert!(
                (v.x[i] - x[i]).abs() <= 1e-8 * scale,
                "x[{i}]: {} vs {}",
                v.x[i],
                x[i]
            );
        }
        // Between the two lane changes the car is in the other lane, driving nearly
        // straight; after the second one it is back near its original line.
        let mut mid = Vehicle::new(p, s, 1e-11, 0.0).unwrap();
        mid.advance(3.5).unwrap();
        assert!(mid.x[3] > 1.0, "lateral offset {}", mid.x[3]);
        assert!(mid.x[2].abs() < 0.01, "heading {}", mid.x[2]);
        assert!(v.x[3].abs() < 0.1 * mid.x[3], "final offset {}", v.x[3]);
    }

    #[test]
    fn ramp_input_equals_the_same_ramp_as_a_scenario_free_integration() {
        // External ramp u(t) = 0.1 t: compare the Dop853 run against expm of the
        // system augmented with the input as two extra states (u' = rate, rate' = 0).
        let p = VehicleParams::default();
        let s = Steering {
            scenario: Scenario::External,
            ..Steering::default()
        };
        let mut v = Vehicle::new(p, s, 1e-11, 0.0).unwrap();
        v.input = InputRamp {
            value: 0.0,
            rate: 0.1,
            since: 0.0,
        };
        v.advance(1.5).unwrap();
        let (a, b) = p.state_space();
        let t = 1.5;
        // z = [x(4), u, rate]; x' = A x + B u / i_s.
        let m = faer::Mat::<f64>::from_fn(6, 6, |i, j| {
            (if i < 4 && j < 4 {
                a[i][j]
            } else if i < 4 && j == 4 {
                b[i] / p.steering_ratio
            } else if i == 4 && j == 5 {
                1.0
            } else {
                0.0
            }) * t
        });
        let e = expm(m.as_ref()).unwrap();
        for i in 0..4 {
            let exact = e[(i, 5)] * 0.1;
            assert!(
                (v.x[i] - exact).abs() <= 1e-9 * exact.abs().max(1e-3),
                "x[{i}]"
            );
        }
    }

    #[test]
    fn restored_step_memory_replays_bit_identically() {
        let p = VehicleParams::default();
        let mut a = Vehicle::new(p, Steering::default(), 1e-8, 0.0).unwrap();
        a.advance(1.7).unwrap();
        let mut b = Vehicle::from_parts(
            a.params,
            a.steering,
            a.input,
            a.t,
            a.x,
            a.rtol(),
            a.step_memory(),
        )
        .unwrap();
        a.advance(4.0).unwrap();
        b.advance(4.0).unwrap();
        assert_eq!(a.x.map(f64::to_bits), b.x.map(f64::to_bits));
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        let p = VehicleParams {
            speed: 0.0,
            ..VehicleParams::default()
        };
        assert!(matches!(
            Vehicle::new(p, Steering::default(), 1e-8, 0.0),
            Err(VehicleError::InvalidParameter { name: "speed", .. })
        ));
        let s = Steering {
            frequency: -1.0,
            ..Steering::default()
        };
        assert!(Vehicle::new(VehicleParams::default(), s, 1e-8, 0.0).is_err());
    }

    /// A step beyond the work budget, on the default vehicle, a stiff one (1 kg, 1 kg m²,
    /// 1e8 N/rad tyres at 0.1 m/s) and a lane change of 100 Hz (an integrator call per
    /// breakpoint), fails with `WorkLimit` having spent its budget (in evaluations) and no
    /// more than one integrator call's overrun (its set-up, initial step and last attempt),
    /// the same units on every run.
    #[test]
    fn a_step_beyond_the_budget_stops_having_spent_it() {
        let stiff = VehicleParams {
            mass: 1.0,
            yaw_inertia: 1.0,
            cornering_stiffness_front: 1e8,
            cornering_stiffness_rear: 1e8,
            speed: 0.1,
            ..VehicleParams::default()
        };
        let fast = Steering {
            frequency: 100.0,
            dwell: 0.0,
            start_time: 0.0,
            ..Steering::default()
        };
        let budget = 20_000;
        let units = budget * EVALUATIONS_PER_STEP;
        for (what, p, s) in [
            ("default", VehicleParams::default(), Steering::default()),
            ("stiff", stiff, Steering::default()),
            ("100 Hz lane change", VehicleParams::default(), fast),
        ] {
            let run = || {
                let mut v = Vehicle::new(p, s, 1e-8, 0.0).unwrap();
                let e = v.advance_within(1e6, budget).unwrap_err();
                (e.to_string(), v.work_spent, v.t)
            };
            let (e, spent, t) = run();
            assert!(e.contains("internal steps"), "{what}: {e}");
            assert!(t < 1e6, "{what}: {t}");
            // The last call stops when what is left pays for no attempt: less than its
            // set-up and one attempt is left; a rejected attempt evaluates 11, not 12.
            let slack = EVALUATIONS_PER_CALL + EVALUATIONS_PER_STEP;
            assert!(
                12 * (spent + slack) >= 11 * units,
                "{what}: {spent} of {units}"
            );
            let overrun = EVALUATIONS_PER_CALL + 2 + EVALUATIONS_PER_STEP;
            assert!(spent <= units + overrun, "{what}: {spent} of {units}");
            assert_eq!(run(), (e, spent, t), "{what}");
        }
    }
}
