//! The closed-loop gyroscope ([`Gyro`]): device, drive PLL, displacement-feedback tuning,
//! sense demodulation and rate estimate, in two fidelities from one set of parameters.
//!
//! # Carrier fidelity
//! The full real-valued model at the 3.15 MHz carrier, state `(q, v, w)` plus the electronics
//! of [`electronics`](crate::electronics):
//!
//! ```text
//! m q'' = η_d u_in (V_d cos φ + k_fb w) − (C + Ω G) q' − K q,     w' = i_d = η_d u_out · q'
//! ```
//!
//! `w` is the integrated pickoff current (the paper's displacement signal) and
//! `k_fb = g k_ref / η_d²` the tuning feedback gain, so that the feedback force is exactly the
//! stiffness `−g k_ref u_in u_outᵀ` of [`device`](crate::device) (`w = η_d u_out · q` holds for
//! all time because it holds at the start and both sides have the same derivative).
//! Integrated with [`Dop853`](solver::ode::Dop853).
//!
//! The right-hand side runs ~3.6e5 times per simulated millisecond, so it avoids work that
//! does not change the equations: when the inputs are held over the segment (no input
//! derivatives, fixed device matrices) its mechanical coefficients are formed once per
//! segment, already divided by `m` (`(C + Ω G)/m`, `K/m`, `b V_d/m`, `b k_fb/m`), and without
//! noise the noise products are skipped; otherwise they are formed at each `τ` from the
//! interpolated inputs (a test checks both paths agree to the bit). The phase detector and
//! the NCO sine/cosine take the cheap paths of [`electronics`](crate::electronics) (equal
//! to `atan2` and `sin_cos` to rounding). The state slices are cut to their length once so
//! that constant indices carry no bounds checks, and the derivatives are written in pairs
//! (`idx`: `[I, Q, I', Q']` per filter, `(z, ψ)`, `q`, `v`) that each leave as one 16-byte
//! store — the integrator reads the stage back with 16-byte loads, which would otherwise
//! wait for two 8-byte stores to retire (the pairs took ~8 % off a step).
//!
//! # Envelope fidelity
//! Writing `q = Re(Q e^{jφ})` in the frame of the NCO (`φ' = ω`) and dropping `Q''` (first-
//! order averaging; relative error of order `(envelope rate / 2ω)`, ~1e-5 here) turns Eq. 2
//! into an ODE for the complex amplitudes `Q ∈ ℂ²`, derived from the same matrices:
//!
//! ```text
//! (2jω M + C + Ω G) Q' = η_d u_in V_d − (K_g − ω² M + jω (C + Ω G)) Q,
//! i_d = Re(η_d u_out · (jωQ + Q') e^{jφ}),   i_s likewise with η_s s_out,
//! ```
//!
//! with the tuned stiffness `K_g`. The demodulators see the phasors `η_d u_out·(jωQ + Q')`
//! and `η_s s_out·(jωQ + Q') e^{−jφ_s}` directly (their `2ω` products are what the filters
//! remove in the carrier fidelity). The carrier is gone: the step size is set by the
//! mismatch, filter and loop dynamics.
//!
//! The envelope system is linear except for the PLL and the bilinear `Ω G` terms, so it is
//! propagated exponentially ([`ExponentialEuler`](solver::ode::ExponentialEuler)): each communication step is
//! split into `⌈h / 1 ms⌉` equal substeps, each an exponential Rosenbrock–Euler step with
//! a cached linear operator (the Jacobian at an earlier state, recomputed when the substep
//! size changes or the step's error test fails) and a nonlinear correction whose size is
//! the error test. The equations are the same; only the propagation differs. When the PLL
//! is not locked (acquisition), when the exponential step fails after recomputing the
//! operator, or when the device matrices vary within the step (temperature or coefficient
//! derivatives), the substep is integrated with [`Dop853`](solver::ode::Dop853) instead (not stiff: its fastest
//! eigenvalue is the filter's `ω_f`).
//!
//! Ahead of that, while the device matrices and the drive voltage are held, the loop is near
//! its locked operating point and the rate changes slowly (only the rate may vary within the
//! step), each step without noise, or each noise-grid interval with it, takes the
//! held-coefficient fast path (`fast.rs`): one precomputed exact transition of the
//! loop linearized at its locked steady state (rate first-order hold and the interval's noise
//! included), its leading second-order terms added, accepted when an a-priori bound on the rest
//! is within half a tolerance unit; where it declines (acquisition, a rate step, a new
//! coefficient or temperature while the loop follows) the exponential substeps take the
//! interval. [`Gyro::set_fast_propagation`] switches it off, [`Gyro::fast_stats`] counts it.
//!
//! # Initialization
//! At construction the device is calibrated at the initial inputs: with `auto_align` the
//! closed-form `α_in`, `α_out`, tuning gain are applied (then the corresponding inputs are
//! ignored; [`Gyro::applied`] tells what is in use); `α` is quantized to `alpha_resolution`,
//! the tuning gain to `tuning_gain_resolution` and clipped to `tuning_gain_limit`
//! ([`calibrate_for`](crate::calibrate::calibrate_for), as the population studies calibrate).
//! The scale factor is computed at that operating point ([`OperatingPoint`](crate::analysis::OperatingPoint)) and the drive
//! resonance found. With `start_locked` the state starts at the steady operating point: the
//! mechanical phasor of the frequency response, the filters at their DC values, the PI
//! integrator at the lock frequency. The NCO centre frequency is `f₀ (1 + TCF ΔT)`.
//!
//! # Inputs over a step
//! [`Gyro::advance`] integrates over one communication step with the inputs held, or varying
//! linearly with the derivatives given by [`Gyro::set_input_derivatives`]. A failed step
//! (bad input, integration error) leaves the state exactly as it was.
//!
//! # Files
//! - `io.rs`: the configuration, inputs and outputs ([`GyroConfig`], [`Inputs`], [`Outputs`]).
//! - `model.rs`: the step model and the two right-hand sides.
//! - `linearize.rs`: the envelope's right-hand side with `θ`, `ω` and the rate given, and the
//!   fast path's linearization of it (steady state, Jacobian, derivatives).
//! - `fast.rs`: the envelope fidelity's held-coefficient fast path and its operators.
//! - `gyro.rs`: the [`Gyro`] itself — initialization, `advance`, segments, outputs.
//!   Its unit tests that need private parts are in `gyro_tests.rs`.
//! - `serialize.rs`: saving and restoring a [`Gyro`].
//! - `work.rs`: the work budget of a step, what each kind of internal work is charged
//!   ([`WORK_UNITS_PER_STEP`] units to an internal step).
//!
//! In dependency order: `io` ← `model` ← `linearize` ← `fast` ← `gyro` ← `serialize`, and
//! `work` ← `gyro`; this file only re-exports.

mod fast;
mod gyro;
mod io;
mod linearize;
mod model;
mod outputs;
mod serialize;
mod work;

pub use fast::FastStats;
pub use gyro::{Calibrated, Gyro};
pub use io::{Fidelity, GyroConfig, Input, Inputs, Outputs, RTOL_RANGE};
pub use model::{CARRIER_DIM, ENVELOPE_DIM};
pub use work::{DEFAULT_MAX_INTERNAL_STEPS, WORK_UNITS_PER_STEP};
