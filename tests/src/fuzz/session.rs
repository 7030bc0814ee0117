//! One fuzzing process: seeded random call sequences on both packaged FMUs through their
//! C functions, every call judged against the standard's rules ([`standard`](super::standard))
//! and the arguments the fuzzer chose, with a shadow of each instance's state kept from
//! the statuses the FMU returned (never from the FMU's own bookkeeping).
//!
//! A call is *wrong* when its status is outside `fmi2Status`, `fmi2Pending` or `fmi2Fatal`;
//! not `fmi2Error` for a call the state does not allow or a pointer that is not a live
//! instance; `fmi2Discard` from a function that may not return it; a success for
//! arguments the standard or the model description makes invalid; not a success for a
//! call that cannot fail (a getter of declared variables, `fmi2Reset`, the FMU-state
//! functions on good states and buffers, ...); a refused value that was still applied; a
//! `fmi2LastSuccessfulTime` outside the discarded step. Every other status is accepted
//! where the model may refuse (a parameter outside its physics, a step beyond its budget).
//! Besides: a non-finite Real with a success is `non_finite_ok`, a failure without a
//! message from the instance is `unlogged`, and each call's wall time is measured.

use std::ffi::{c_char, CString};

mod foreign;
mod states;
mod values;
use std::ptr;
use std::time::{Duration, Instant};

use fmi_host::ffi::{
    Fmi2CallbackFunctions, Fmi2Component, Fmi2FmuState, Fmi2Functions, Fmi2Status,
    FMI2_CO_SIMULATION, FMI2_DISCARD, FMI2_ERROR, FMI2_FALSE, FMI2_FATAL, FMI2_OK, FMI2_TRUE,
    FMI2_WARNING,
};
use fmi_host::{Echo, Fmu, MessageLog};

use super::iface::{Base, Iface};
use super::rng::Rng;
use super::standard::{Func, St};

/// What one process found.
#[derive(Debug, Default, Clone)]
pub struct Tally {
    /// FMI calls made.
    pub calls: u64,
    /// Statuses the standard (and the arguments) rule out.
    pub wrong_status: u64,
    /// Non-finite Reals returned with a success.
    pub non_finite_ok: u64,
    /// Failures the instance reported without a message.
    pub unlogged: u64,
    /// The slowest call (wall time).
    pub slowest: Duration,
    /// Which function that was.
    pub slowest_call: &'static str,
    /// The most processor time of one call (this thread's: the work the call did,
    /// without the time a loaded machine gave to other processes).
    pub slowest_cpu: Duration,
    /// Its arguments and the state it was called in.
    pub slowest_args: String,
    /// The number of the slowest call.
    slowest_at: u64,
    /// Per function (in the order of [`Func::ALL`]): how often each status (0..=5)
    /// came back from a live instance.
    pub statuses: [[u64; 6]; 31],
}

impl Tally {
    /// The statuses per function, one line each (functions never called left out).
    pub fn status_table(&self) -> String {
        let mut out = String::from(
            "function                       OK  Warning  Discard  Error  Fatal  Pending\n",
        );
        for (f, row) in Func::ALL.iter().zip(&self.statuses) {
            if row.iter().any(|&n| n > 0) {
                out.push_str(&format!(
                    "{:<28}{:>5}{:>9}{:>9}{:>7}{:>7}{:>9}\n",
                    f.name(),
                    row[0],
                    row[1],
                    row[2],
                    row[3],
                    row[4],
                    row[5]
                ));
            }
        }
        out
    }
}

/// What the arguments let a call return (the state is judged separately).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// A success (`fmi2OK` or `fmi2Warning`).
    Ok,
    /// A refusal (`fmi2Discard` where allowed, or `fmi2Error`).
    Refused,
    /// Whatever the model decides.
    Any,
}

impl Want {
    fn and(self, other: Want) -> Want {
        use Want::*;
        match (self, other) {
            (Refused, _) | (_, Refused) => Refused,
            (Any, _) | (_, Any) => Any,
            _ => Ok,
        }
    }
}

/// The instance state an FMU state was taken in (`None`: a crafted buffer the FMU
/// accepted, whose contents the fuzzer does not know; such a state is never set).
#[derive(Debug, Clone, Copy)]
struct Rec {
    st: St,
    time: Option<f64>,
    stop: Option<f64>,
}

#[derive(Debug)]
struct Snap {
    p: Fmi2FmuState,
    rec: Option<Rec>,
}

#[derive(Debug)]
struct Buf {
    bytes: Vec<u8>,
    rec: Option<Rec>,
}

/// The shadow of one live instance.
#[derive(Debug)]
struct Inst {
    c: Fmi2Component,
    name: String,
    st: St,
    /// The current time, when `fmi2SetupExperiment` (or a step, or a state) defined it.
    time: Option<f64>,
    stop: Option<f64>,
    states: Vec<Snap>,
    /// `(t, t + h)` of the step that returned `fmi2Discard`.
    discard: Option<(f64, f64)>,
    /// Whether it has our logger (else its failures cannot be seen).
    logs: bool,
}

/// One FMU and its instances.
#[derive(Debug)]
struct Target {
    /// Keeps the library loaded.
    _fmu: Fmu,
    f: Fmi2Functions,
    iface: Iface,
    log: Box<MessageLog>,
    callbacks: Box<Fmi2CallbackFunctions>,
    no_logger: Box<Fmi2CallbackFunctions>,
    live: Vec<Inst>,
    freed: Vec<Fmi2Component>,
    dead_states: Vec<Fmi2FmuState>,
    bufs: Vec<Buf>,
    made: u64,
}

impl Target {
    fn open(identifier: &str) -> Result<Self, String> {
        let path = crate::fmu_dir().join(format!("{identifier}.fmu"));
        let fmu = Fmu::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let iface = Iface::new(&fmu)?;
        let log = Box::new(MessageLog::new(Echo::Silent));
        let callbacks = Box::new(log.callbacks());
        let mut no_logger = Box::new(log.callbacks());
        no_logger.logger = None;
        Ok(Target {
            f: *fmu.functions(),
            _fmu: fmu,
            iface,
            log,
            callbacks,
            no_logger,
            live: Vec::new(),
            freed: Vec::new(),
            dead_states: Vec::new(),
            bufs: Vec::new(),
            made: 0,
        })
    }

    fn is_live_state(&self, p: Fmi2FmuState) -> bool {
        self.live.iter().any(|i| i.states.iter().any(|s| s.p == p))
    }
}

/// Time `call`, counting it in `tally`.
fn timed<T>(tally: &mut Tally, f: Func, call: impl FnOnce() -> T) -> T {
    timed_named(tally, f.name(), call)
}

/// This thread's processor time.
fn thread_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    Duration::new(
        ts.tv_sec.max(0) as u64,
        ts.tv_nsec.clamp(0, 999_999_999) as u32,
    )
}

fn timed_named<T>(tally: &mut Tally, name: &'static str, call: impl FnOnce() -> T) -> T {
    let (t0, c0) = (Instant::now(), thread_cpu());
    let r = call();
    let (dt, dc) = (t0.elapsed(), thread_cpu().saturating_sub(c0));
    tally.calls += 1;
    tally.slowest_cpu = tally.slowest_cpu.max(dc);
    if dt > tally.slowest {
        tally.slowest = dt;
        tally.slowest_call = name;
        tally.slowest_at = tally.calls;
        tally.slowest_args.clear();
    }
    r
}

fn ok(status: Fmi2Status) -> bool {
    status == FMI2_OK || status == FMI2_WARNING
}

/// Most failures described on standard error per process.
const REPORTED: usize = 20;

/// One fuzzing process.
#[derive(Debug)]
pub struct Session {
    seed: u64,
    rng: Rng,
    targets: Vec<Target>,
    tally: Tally,
    reported: usize,
    /// Forged instances and states (boxed: the pointers given to the FMU must not move).
    #[allow(clippy::vec_box)]
    forged: Vec<Box<[u64; 32]>>,
    /// The instance whose calls are written to standard error (`FMU_FUZZ_TRACE=name`).
    trace: Option<String>,
}

impl Session {
    /// Open both packaged FMUs (`cargo xtask fmu` makes them).
    pub fn new(seed: u64) -> Result<Self, String> {
        Ok(Session {
            seed,
            rng: Rng::new(seed),
            targets: vec![Target::open("EigenGyro")?, Target::open("VehicleYaw")?],
            tally: Tally::default(),
            reported: 0,
            forged: Vec::new(),
            trace: std::env::var("FMU_FUZZ_TRACE").ok(),
        })
    }

    /// Make at least `calls` calls, then free every instance; what was found.
    pub fn run(mut self, calls: u64) -> Tally {
        while self.tally.calls < calls {
            self.step();
        }
        for ti in 0..self.targets.len() {
            while !self.targets[ti].live.is_empty() {
                self.free_instance(ti, 0);
            }
        }
        self.tally
    }

    fn step(&mut self) {
        let ti = self.rng.below(self.targets.len());
        let n = self.targets[ti].live.len();
        if n == 0 || (n < 4 && self.rng.chance(0.01)) {
            return self.instantiate(ti);
        }
        if self.rng.chance(0.03) {
            return self.foreign_call(ti);
        }
        let k = self.rng.below(n);
        let st = self.targets[ti].live[k].st;
        let f = if self.rng.chance(0.1) {
            *self.rng.pick(&Func::ALL)
        } else {
            self.policy(st)
        };
        self.call(ti, k, f);
    }

    /// The calls a master would make next in `st` (the out-of-order ones come from the
    /// uniform choice in [`step`](Self::step)).
    fn policy(&mut self, st: St) -> Func {
        use Func::*;
        let table: &[(Func, u32)] = match st {
            St::Instantiated => &[
                (SetupExperiment, 20),
                (EnterInitializationMode, 14),
                (SetReal, 10),
                (SetInteger, 12),
                (SetBoolean, 4),
                (SetString, 1),
                (SetDebugLogging, 1),
                (SetRealInputDerivatives, 1),
                (GetFmuState, 2),
                (Reset, 1),
                (FreeInstance, 1),
            ],
            St::InitializationMode => &[
                (ExitInitializationMode, 25),
                (SetReal, 8),
                (SetInteger, 6),
                (SetBoolean, 2),
                (GetReal, 4),
                (GetInteger, 2),
                (GetFmuState, 2),
                (FreeInstance, 1),
            ],
            St::StepComplete => &[
                (DoStep, 60),
                (GetReal, 15),
                (SetReal, 10),
                (SetInteger, 3),
                (GetInteger, 2),
                (GetBoolean, 1),
                (GetString, 1),
                (GetFmuState, 4),
                (SetFmuState, 4),
                (FreeFmuState, 3),
                (SerializeFmuState, 2),
                (DeSerializeFmuState, 3),
                (SetRealInputDerivatives, 2),
                (GetRealStatus, 1),
                (GetBooleanStatus, 1),
                (Terminate, 1),
                (Reset, 1),
                (FreeInstance, 1),
            ],
            St::StepFailed => &[
                (GetRealStatus, 6),
                (GetBooleanStatus, 3),
                (GetStatus, 1),
                (GetReal, 3),
                (SetFmuState, 8),
                (Reset, 5),
                (Terminate, 3),
                (FreeInstance, 1),
            ],
            St::Terminated => &[
                (Reset, 8),
                (GetReal, 4),
                (GetBooleanStatus, 2),
                (GetFmuState, 1),
                (SetFmuState, 3),
                (FreeInstance, 3),
            ],
            St::Error => &[
                (Reset, 12),
                (SetFmuState, 3),
                (GetReal, 2),
                (GetFmuState, 1),
                (DeSerializeFmuState, 1),
                (FreeInstance, 3),
            ],
            _ => &[(Reset, 1), (FreeInstance, 1)],
        };
        let w: Vec<u32> = table.iter().map(|&(_, w)| w).collect();
        table[self.rng.weighted(&w)].0
    }

    fn call(&mut self, ti: usize, k: usize, f: Func) {
        use Func::*;
        match f {
            FreeInstance => self.free_instance(ti, k),
            SetDebugLogging => self.set_debug_logging(ti, k),
            SetupExperiment => self.setup_experiment(ti, k),
            EnterInitializationMode | ExitInitializationMode | Terminate | Reset | CancelStep => {
                self.simple(ti, k, f)
            }
            GetReal => {
                self.get_values(ti, k, Base::Real);
            }
            GetInteger => {
                self.get_values(ti, k, Base::Integer);
            }
            GetBoolean => {
                self.get_values(ti, k, Base::Boolean);
            }
            GetString => {
                self.get_values(ti, k, Base::String);
            }
            SetReal => self.set_values(ti, k, Base::Real),
            SetInteger => self.set_values(ti, k, Base::Integer),
            SetBoolean => self.set_values(ti, k, Base::Boolean),
            SetString => self.set_values(ti, k, Base::String),
            GetFmuState => self.get_fmu_state(ti, k),
            SetFmuState => self.set_fmu_state(ti, k),
            FreeFmuState => self.free_fmu_state(ti, k),
            SerializedFmuStateSize | SerializeFmuState => self.serialize(ti, k),
            DeSerializeFmuState => self.deserialize(ti, k),
            GetDirectionalDerivative | SetRealInputDerivatives | GetRealOutputDerivatives => {
                self.derivatives(ti, k, f)
            }
            DoStep => self.do_step(ti, k),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                self.status(ti, k, f)
            }
        }
    }

    // ---- judging ------------------------------------------------------------------------

    fn report(&mut self, ti: usize, what: String) {
        if self.reported < REPORTED {
            self.reported += 1;
            eprintln!(
                "fuzz seed {} call {} on {}: {what}",
                self.seed, self.tally.calls, self.targets[ti].iface.identifier
            );
        }
    }

    /// Judge the status of `f` on live instance `k` (state before the call `st`), apply
    /// the failure transitions (`fmi2Error` → error, `fmi2Fatal` → fatal) and check the
    /// messages; `true` for a success. `args` describes the call for a report.
    fn judge(
        &mut self,
        ti: usize,
        k: usize,
        f: Func,
        st: St,
        want: Want,
        status: Fmi2Status,
        args: impl Fn() -> String,
    ) -> bool {
        let allowed = f.allowed_in(st);
        if let (Some(i), Ok(j)) = (
            Func::ALL.iter().position(|&g| g == f),
            usize::try_from(status),
        ) {
            if let Some(n) = self.tally.statuses[i].get_mut(j) {
                *n += 1;
            }
        }
        let why = if !(FMI2_OK..=FMI2_FATAL).contains(&status) {
            Some(format!(
                "status {status} (not an fmi2Status, or fmi2Pending)"
            ))
        } else if status == FMI2_FATAL {
            Some("fmi2Fatal".to_owned())
        } else if !allowed && status != FMI2_ERROR {
            Some(format!(
                "status {status} in state {st:?}, which does not allow the call: want fmi2Error"
            ))
        } else if status == FMI2_DISCARD && !f.may_discard() {
            Some("fmi2Discard, which this function may not return".to_owned())
        } else if allowed && want == Want::Ok && !ok(status) {
            Some(format!("status {status} for a call that cannot fail"))
        } else if allowed && want == Want::Refused && ok(status) {
            Some(format!("status {status}: accepted invalid arguments"))
        } else {
            None
        };
        if self.trace.as_deref() == Some(self.targets[ti].live[k].name.as_str()) {
            eprintln!("trace: {} in {st:?} ({}) = {status}", f.name(), args());
        }
        if self.tally.slowest_at == self.tally.calls {
            self.tally.slowest_args =
                format!("{} in {st:?}: {}", self.targets[ti].live[k].name, args());
        }
        let t = &mut self.targets[ti];
        let msgs = t.log.take();
        let inst = &mut t.live[k];
        let silent =
            status != FMI2_OK && inst.logs && !msgs.iter().any(|m| m.instance == inst.name);
        match status {
            FMI2_ERROR => inst.st = St::Error,
            FMI2_FATAL => inst.st = St::Fatal,
            _ => {}
        }
        let name = inst.name.clone();
        if why.is_some() || silent {
            let text: Vec<String> = msgs.iter().map(|m| m.message.clone()).collect();
            let what = format!(
                "{} on {name} in {st:?} ({}): {}{}; messages {text:?}",
                f.name(),
                args(),
                why.as_deref().unwrap_or(""),
                if silent {
                    " failure without a message"
                } else {
                    ""
                },
            );
            if why.is_some() {
                self.tally.wrong_status += 1;
            }
            if silent {
                self.tally.unlogged += 1;
            }
            self.report(ti, what);
        }
        ok(status)
    }

    fn wrong(&mut self, ti: usize, what: String) {
        self.tally.wrong_status += 1;
        self.report(ti, what);
    }

    fn non_finite(&mut self, ti: usize, f: Func, values: &[f64]) {
        if values.iter().any(|x| !x.is_finite()) {
            self.tally.non_finite_ok += 1;
            self.report(
                ti,
                format!("{} returned {values:?} with a success", f.name()),
            );
        }
    }

    fn inst(&self, ti: usize, k: usize) -> &Inst {
        &self.targets[ti].live[k]
    }

    fn inst_mut(&mut self, ti: usize, k: usize) -> &mut Inst {
        &mut self.targets[ti].live[k]
    }

    // ---- lifecycle ----------------------------------------------------------------------

    fn instantiate(&mut self, ti: usize) {
        let variant = self.rng.weighted(&[80, 3, 3, 3, 3, 3, 2, 3]);
        let other_guid = self.targets[(ti + 1) % self.targets.len()]
            .iface
            .guid
            .clone();
        let t = &mut self.targets[ti];
        t.made += 1;
        let name = format!("{}-{}", t.iface.identifier, t.made);
        let cname = CString::new(name.clone()).unwrap_or_default();
        let empty = CString::default();
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let name_p = match variant {
            1 => ptr::null(),
            2 => empty.as_ptr(),
            _ => cname.as_ptr(),
        };
        let ty = match variant {
            3 => *self.rng.pick(&[0, 7, -1]),
            _ => FMI2_CO_SIMULATION,
        };
        let guid_p = match variant {
            4 if self.rng.chance(0.5) => other_guid.as_ptr(),
            4 => wrong_guid.as_ptr(),
            5 => ptr::null(),
            _ => t.iface.guid.as_ptr(),
        };
        let bad_uri = c"http://example.invalid/resources";
        let res_p = match self.rng.below(8) {
            0 => ptr::null(),
            1 => bad_uri.as_ptr(),
            _ => t.iface.resources.as_ptr(),
        };
        let cb: *const Fmi2CallbackFunctions = match variant {
            6 => ptr::null(),
            7 => &*t.no_logger,
            _ => &*t.callbacks,
        };
        let visible = if self.rng.chance(0.5) {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        let logging = if self.rng.chance(0.05) {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        let f = t.f;
        // SAFETY: the FMU's fmi2Instantiate with strings that live through the call (or
        // NULL, which it must refuse) and callbacks that live as long as the target.
        let c = timed_named(&mut self.tally, "fmi2Instantiate", || unsafe {
            (f.instantiate)(name_p, ty, guid_p, res_p, cb, visible, logging)
        });
        let t = &mut self.targets[ti];
        t.log.take();
        let want = match variant {
            0 => Some(true),
            2 | 7 => None,
            _ => Some(false),
        };
        if !c.is_null() {
            t.live.push(Inst {
                c,
                name,
                st: St::Instantiated,
                time: None,
                stop: None,
                states: Vec::new(),
                discard: None,
                logs: variant != 7,
            });
        }
        match (c.is_null(), want) {
            (true, Some(true)) => self.wrong(
                ti,
                "fmi2Instantiate of valid arguments returned NULL".into(),
            ),
            (false, Some(false)) => self.wrong(
                ti,
                format!("fmi2Instantiate accepted invalid arguments (variant {variant})"),
            ),
            _ => {}
        }
    }

    fn free_instance(&mut self, ti: usize, k: usize) {
        let t = &mut self.targets[ti];
        let inst = t.live.swap_remove(k);
        let f = t.f;
        // SAFETY: a live instance of this FMU (its FMU states go with it).
        timed(&mut self.tally, Func::FreeInstance, || unsafe {
            (f.free_instance)(inst.c)
        });
        let t = &mut self.targets[ti];
        t.log.take();
        t.freed.push(inst.c);
        if t.freed.len() > 16 {
            t.freed.remove(0);
        }
        t.dead_states.extend(inst.states.iter().map(|s| s.p));
        let excess = t.dead_states.len().saturating_sub(64);
        t.dead_states.drain(..excess);
    }

    fn simple(&mut self, ti: usize, k: usize, func: Func) {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let f = self.targets[ti].f;
        let g = match func {
            Func::EnterInitializationMode => f.enter_initialization_mode,
            Func::ExitInitializationMode => f.exit_initialization_mode,
            Func::Terminate => f.terminate,
            Func::Reset => f.reset,
            _ => f.cancel_step,
        };
        let want = match func {
            Func::Terminate | Func::Reset => Want::Ok,
            Func::CancelStep => Want::Refused,
            _ => Want::Any,
        };
        // SAFETY: a live instance of this FMU.
        let s = timed(&mut self.tally, func, || unsafe { g(c) });
        if self.judge(ti, k, func, st, want, s, String::new) && func.allowed_in(st) {
            let inst = self.inst_mut(ti, k);
            match func {
                Func::EnterInitializationMode => inst.st = St::InitializationMode,
                Func::ExitInitializationMode => inst.st = St::StepComplete,
                Func::Terminate => inst.st = St::Terminated,
                Func::Reset => {
                    inst.st = St::Instantiated;
                    inst.time = None;
                    inst.stop = None;
                    inst.discard = None;
                }
                _ => {}
            }
        }
    }

    fn set_debug_logging(&mut self, ti: usize, k: usize) {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let t = &self.targets[ti];
        let f = t.f;
        let unknown = c"noSuchCategory";
        let mut cats: Vec<*const c_char> = Vec::new();
        let variant = self.rng.weighted(&[30, 40, 20, 10]);
        let want = match variant {
            0 => Want::Ok,
            1 => {
                for _ in 0..=self.rng.below(3) {
                    cats.push(self.rng.pick(&t.iface.categories).as_ptr());
                }
                Want::Ok
            }
            2 => {
                cats.push(unknown.as_ptr());
                Want::Refused
            }
            _ => Want::Refused,
        };
        let (p, n) = match variant {
            0 => (ptr::null(), 0),
            3 => (ptr::null(), 2),
            _ => (cats.as_ptr(), cats.len()),
        };
        let on = if self.rng.chance(0.1) {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        // SAFETY: a live instance; `n` category strings at `p` (or NULL, to be refused).
        let s = timed(&mut self.tally, Func::SetDebugLogging, || unsafe {
            (f.set_debug_logging)(c, on, n, p)
        });
        self.judge(ti, k, Func::SetDebugLogging, st, want, s, || {
            format!("variant {variant}, on {on}")
        });
    }

    fn setup_experiment(&mut self, ti: usize, k: usize) {
        let (c, st) = (self.inst(ti, k).c, self.inst(ti, k).st);
        let f = self.targets[ti].f;
        let r = &mut self.rng;
        let tol_defined = r.chance(0.5);
        let tol = *r.pick(&[
            1e-6,
            1e-8,
            1e-4,
            1.0,
            1e-300,
            -1.0,
            0.0,
            f64::NAN,
            f64::INFINITY,
        ]);
        let start = match r.below(10) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => 1e308,
            3 => 1e6,
            4 | 5 => r.uniform(-1e3, 1e3),
            _ => 0.0,
        };
        let stop_defined = r.chance(0.3);
        let stop = match r.below(6) {
            0 => start - 1.0,
            1 => f64::NAN,
            2 => start,
            _ => start + r.uniform(0.01, 100.0),
        };
        let mut want = if tol_defined && !(tol.is_finite() && tol > 0.0 && tol < 1e-2) {
            Want::Any
        } else {
            Want::Ok
        };
        if !start.is_finite() || (stop_defined && !(stop.is_finite() && stop >= start)) {
            want = Want::Refused;
        }
        let b = |x: bool| if x { FMI2_TRUE } else { FMI2_FALSE };
        // SAFETY: a live instance; plain values.
        let s = timed(&mut self.tally, Func::SetupExperiment, || unsafe {
            (f.setup_experiment)(c, b(tol_defined), tol, start, b(stop_defined), stop)
        });
        let args =
            || format!("tolerance {tol_defined} {tol}, start {start}, stop {stop_defined} {stop}");
        if self.judge(ti, k, Func::SetupExperiment, st, want, s, args)
            && Func::SetupExperiment.allowed_in(st)
        {
            let inst = self.inst_mut(ti, k);
            inst.time = Some(start);
            inst.stop = stop_defined.then_some(stop);
        }
    }
}
