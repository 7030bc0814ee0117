//! Side-by-side benchmark of the `solver` crate's integrators against russell_ode
//! (Radau5, DoPri8) and diffsol (BDF) on the same problems, in the same process.
//!
//! `cargo run --release -p solver-bench` prints, per problem and pair of methods, one line
//!
//! ```text
//! bench <problem> <ours> vs <peer>: time ratio R, error ours E1 peer E2
//! ```
//!
//! at the main tolerances (R = our wall time / the peer's, each the median of repeated
//! solves from scratch; errors against the reference at the end point, see [`problems`]),
//! then a work-precision sweep over `rtol` with both libraries' work counters.
//! `cargo run --release -p solver-bench -- reference` recomputes the pinned references;
//! `-- only <vdp|robertson|gyro>` runs one problem's pairs.
//!
//! Every run uses the same problem, tolerances, initial step and analytic Jacobian for
//! all methods; the peers' settings are listed in [`runners`].

mod problems;
mod runners;

use problems::{rel_error, rober_atol, Gyro, MU, ROBER_4E10, ROBER_Y2_SCALE, VDP_3000};
use runners::{DiffsolSetup, Outcome, RussellSetup, Solve};
use russell_ode::{Method, NoArgs, System};
use russell_sparse::{CooMatrix, Sym};
use solver::ode::problems::{Robertson, VanDerPol};
use solver::ode::{Dop853, Dopri5, Options, Radau5, Tolerance};
use std::time::{Duration, Instant};

/// Repetitions per pair: at least `MIN_REPS` of each, then more while the budget lasts
/// (up to `MAX_REPS`).
const MIN_REPS: usize = 9;
const MAX_REPS: usize = 301;
const BUDGET: Duration = Duration::from_millis(600);

/// Median wall times of repeated solves by `a` and by `b`, run alternately (so that both
/// see the same machine load), after one untimed warm-up call each.
fn measure_pair(a: &mut Solve<'_>, b: &mut Solve<'_>) -> Result<[(f64, Outcome); 2], String> {
    let out_a = a()?;
    let out_b = b()?;
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while ta.len() < MIN_REPS || (start.elapsed() < BUDGET && ta.len() < MAX_REPS) {
        let t0 = Instant::now();
        std::hint::black_box(a()?);
        ta.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        std::hint::black_box(b()?);
        tb.push(t0.elapsed().as_secs_f64());
    }
    Ok([(median(&mut ta), out_a), (median(&mut tb), out_b)])
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Initial step used by every method (russell requires `h_ini ≥ 1e-8`).
const H0_STIFF: f64 = 1e-6;
const H0_GYRO: f64 = Gyro::H0;
const VDP_T_END: f64 = 3000.0;
const ROBER_T_END: f64 = 4e10;

fn vdp_russell() -> System<'static, NoArgs> {
    let mut sys = System::new(2, |f, _t, y, _a: &mut NoArgs| {
        f[0] = y[1];
        f[1] = MU * (1.0 - y[0] * y[0]) * y[1] - y[0];
        Ok(())
    });
    sys.set_jacobian(
        Some(3),
        Sym::No,
        |jj: &mut CooMatrix, alpha: f64, _t: f64, y, _a: &mut NoArgs| {
            jj.reset();
            jj.put(0, 1, alpha)?;
            jj.put(1, 0, alpha * (-2.0 * MU * y[0] * y[1] - 1.0))?;
            jj.put(1, 1, alpha * MU * (1.0 - y[0] * y[0]))?;
            Ok(())
        },
    )
    .expect("valid Jacobian set-up");
    sys
}

/// Robertson with `z₂ = S y₂` (see [`ROBER_Y2_SCALE`]).
fn rober_russell() -> System<'static, NoArgs> {
    const S: f64 = ROBER_Y2_SCALE;
    let mut sys = System::new(3, |f, _t, z, _a: &mut NoArgs| {
        f[0] = -0.04 * z[0] + (1e4 / S) * z[1] * z[2];
        f[1] = 0.04 * S * z[0] - 1e4 * z[1] * z[2] - (3e7 / S) * z[1] * z[1];
        f[2] = (3e7 / (S * S)) * z[1] * z[1];
        Ok(())
    });
    sys.set_jacobian(
        Some(7),
        Sym::No,
        |jj: &mut CooMatrix, alpha: f64, _t: f64, z, _a: &mut NoArgs| {
            jj.reset();
            jj.put(0, 0, alpha * -0.04)?;
            jj.put(0, 1, alpha * (1e4 / S) * z[2])?;
            jj.put(0, 2, alpha * (1e4 / S) * z[1])?;
            jj.put(1, 0, alpha * 0.04 * S)?;
            jj.put(1, 1, alpha * (-1e4 * z[2] - 2.0 * (3e7 / S) * z[1]))?;
            jj.put(1, 2, alpha * -1e4 * z[1])?;
            jj.put(2, 1, alpha * 2.0 * (3e7 / (S * S)) * z[1])?;
            Ok(())
        },
    )
    .expect("valid Jacobian set-up");
    sys
}

fn gyro_russell(g: Gyro) -> System<'static, NoArgs> {
    let mut sys = System::new(4, move |f, t, y, _a: &mut NoArgs| {
        g.eval(t, y.as_data(), f.as_mut_data());
        Ok(())
    });
    let j = g.jac();
    sys.set_jacobian(
        Some(10),
        Sym::No,
        move |jj: &mut CooMatrix, alpha: f64, _t: f64, _y, _a: &mut NoArgs| {
            jj.reset();
            for (r, row) in j.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    if *v != 0.0 {
                        jj.put(r, c, alpha * v)?;
                    }
                }
            }
            Ok(())
        },
    )
    .expect("valid Jacobian set-up");
    sys
}

fn vdp_rhs(y: &[f64], _t: f64, d: &mut [f64]) {
    d[0] = y[1];
    d[1] = MU * (1.0 - y[0] * y[0]) * y[1] - y[0];
}
fn vdp_jv(y: &[f64], _t: f64, v: &[f64], o: &mut [f64]) {
    o[0] = v[1];
    o[1] = (-2.0 * MU * y[0] * y[1] - 1.0) * v[0] + MU * (1.0 - y[0] * y[0]) * v[1];
}
fn rober_rhs(y: &[f64], _t: f64, d: &mut [f64]) {
    let r1 = 0.04 * y[0];
    let r2 = 1e4 * y[1] * y[2];
    let r3 = 3e7 * y[1] * y[1];
    d[0] = -r1 + r2;
    d[1] = r1 - r2 - r3;
    d[2] = r3;
}
fn rober_jv(y: &[f64], _t: f64, v: &[f64], o: &mut [f64]) {
    o[0] = -0.04 * v[0] + 1e4 * y[2] * v[1] + 1e4 * y[1] * v[2];
    o[1] = 0.04 * v[0] + (-1e4 * y[2] - 6e7 * y[1]) * v[1] - 1e4 * y[1] * v[2];
    o[2] = 6e7 * y[1] * v[1];
}

/// Which of our methods.
#[derive(Debug, Clone, Copy)]
enum Ours {
    Radau5,
    Dop853,
    Dopri5,
}

impl Ours {
    fn name(self) -> &'static str {
        match self {
            Ours::Radau5 => "radau5",
            Ours::Dop853 => "dop853",
            Ours::Dopri5 => "dopri5",
        }
    }
}

/// Which peer.
#[derive(Debug, Clone, Copy)]
enum Peer {
    RussellRadau5,
    RussellDopri8,
    RussellDopri5,
    DiffsolBdf,
}

impl Peer {
    fn name(self) -> &'static str {
        match self {
            Peer::RussellRadau5 => "russell-radau5",
            Peer::RussellDopri8 => "russell-dopri8",
            Peer::RussellDopri5 => "russell-dopri5",
            Peer::DiffsolBdf => "diffsol-bdf",
        }
    }
    fn russell_method(self) -> Method {
        match self {
            Peer::RussellRadau5 => Method::Radau5,
            Peer::RussellDopri8 => Method::DoPri8,
            _ => Method::DoPri5,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Problem {
    Vdp,
    Rober,
    Gyro,
}

impl Problem {
    fn name(self) -> &'static str {
        match self {
            Problem::Vdp => "vdp",
            Problem::Rober => "robertson",
            Problem::Gyro => "gyro",
        }
    }
}

/// One measured point: median time, end-point error, work.
struct Point {
    time: f64,
    error: f64,
    out: Outcome,
}

struct Bench {
    gyro: Gyro,
    gyro_ref: [f64; 4],
}

impl Bench {
    fn error(&self, p: Problem, y: &[f64]) -> f64 {
        match p {
            Problem::Vdp => rel_error(y, &VDP_3000),
            Problem::Rober => rel_error(y, &ROBER_4E10),
            Problem::Gyro => self.gyro.error(y, &self.gyro_ref),
        }
    }

    fn options(&self, p: Problem, rtol: f64) -> Options {
        let (atol, h) = match p {
            Problem::Vdp => (Tolerance::Scalar(rtol), H0_STIFF),
            Problem::Rober => (Tolerance::Vector(rober_atol(rtol).to_vec()), H0_STIFF),
            Problem::Gyro => (Tolerance::Scalar(Gyro::ATOL_PER_RTOL * rtol), H0_GYRO),
        };
        Options {
            rtol,
            atol,
            h_init: Some(h),
            max_steps: 50_000_000,
            ..Default::default()
        }
    }

    fn y0(p: Problem) -> Vec<f64> {
        match p {
            Problem::Vdp => vec![2.0, 0.0],
            Problem::Rober => vec![1.0, 0.0, 0.0],
            Problem::Gyro => vec![0.0; 4],
        }
    }

    fn t_end(&self, p: Problem) -> f64 {
        match p {
            Problem::Vdp => VDP_T_END,
            Problem::Rober => ROBER_T_END,
            Problem::Gyro => self.gyro.t_end,
        }
    }

    /// One solve by our method `m`.
    fn ours_once(&self, p: Problem, m: Ours, rtol: f64) -> Result<Outcome, String> {
        let o = self.options(p, rtol);
        let y0 = Self::y0(p);
        let te = self.t_end(p);
        let n = y0.len();
        let e = |e: solver::ode::OdeError| e.to_string();
        match (p, m) {
            (Problem::Vdp, Ours::Radau5) => runners::ours(
                Radau5::new(n, o).map_err(e)?,
                &VanDerPol { mu: MU },
                &y0,
                te,
            ),
            (Problem::Rober, Ours::Radau5) => {
                runners::ours(Radau5::new(n, o).map_err(e)?, &Robertson, &y0, te)
            }
            (Problem::Gyro, Ours::Dop853) => {
                runners::ours(Dop853::new(n, o).map_err(e)?, &self.gyro, &y0, te)
            }
            (Problem::Gyro, Ours::Dopri5) => {
                runners::ours(Dopri5::new(n, o).map_err(e)?, &self.gyro, &y0, te)
            }
            _ => Err(format!("{} not set up for {}", m.name(), p.name())),
        }
    }

    /// Time our method `m` and `peer` on problem `p` at `rtol`, alternately.
    fn run_pair(&self, p: Problem, m: Ours, peer: Peer, rtol: f64) -> Result<[Point; 2], String> {
        let y0 = Self::y0(p);
        let te = self.t_end(p);
        let mut ours = || self.ours_once(p, m, rtol);
        let [(ta, oa), (tb, mut ob)] = match peer {
            Peer::DiffsolBdf => {
                let setup = DiffsolSetup {
                    rtol,
                    atol: match p {
                        Problem::Vdp => vec![rtol; 2],
                        Problem::Rober => rober_atol(rtol).to_vec(),
                        Problem::Gyro => vec![Gyro::ATOL_PER_RTOL * rtol; 4],
                    },
                    h0: if p == Problem::Gyro {
                        H0_GYRO
                    } else {
                        H0_STIFF
                    },
                };
                let mut with = |peer_once: &mut Solve<'_>| measure_pair(&mut ours, peer_once);
                match p {
                    Problem::Vdp => {
                        runners::diffsol_bdf(vdp_rhs, vdp_jv, &setup, &y0, te, &mut with)?
                    }
                    Problem::Rober => {
                        runners::diffsol_bdf(rober_rhs, rober_jv, &setup, &y0, te, &mut with)?
                    }
                    Problem::Gyro => {
                        let g = self.gyro;
                        let j = g.jac();
                        runners::diffsol_bdf(
                            move |y: &[f64], t: f64, d: &mut [f64]| g.eval(t, y, d),
                            move |_y: &[f64], _t: f64, v: &[f64], o: &mut [f64]| {
                                for r in 0..4 {
                                    o[r] = (0..4).map(|c| j[r][c] * v[c]).sum();
                                }
                            },
                            &setup,
                            &y0,
                            te,
                            &mut with,
                        )?
                    }
                }
            }
            _ => {
                let (sys, atol, h_ini) = match p {
                    Problem::Vdp => (vdp_russell(), rtol, H0_STIFF),
                    // Scalar atol on the scaled system = rober_atol on the original one.
                    Problem::Rober => (rober_russell(), rober_atol(rtol)[0], H0_STIFF),
                    Problem::Gyro => (gyro_russell(self.gyro), Gyro::ATOL_PER_RTOL * rtol, H0_GYRO),
                };
                let setup = RussellSetup {
                    method: peer.russell_method(),
                    rtol,
                    atol,
                    h_ini,
                };
                measure_pair(&mut ours, &mut || runners::russell(&sys, setup, &y0, te))?
            }
        };
        if p == Problem::Rober && !matches!(peer, Peer::DiffsolBdf) {
            ob.y[1] /= ROBER_Y2_SCALE;
        }
        Ok([
            Point {
                time: ta,
                error: self.error(p, &oa.y),
                out: oa,
            },
            Point {
                time: tb,
                error: self.error(p, &ob.y),
                out: ob,
            },
        ])
    }
}

/// The pairs compared, with their main tolerance and sweep.
fn pairs() -> Vec<(Problem, Ours, Peer, f64, Vec<f64>)> {
    let stiff_sweep = vec![1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let gyro_sweep = vec![1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11];
    vec![
        (
            Problem::Vdp,
            Ours::Radau5,
            Peer::RussellRadau5,
            1e-6,
            stiff_sweep.clone(),
        ),
        (
            Problem::Vdp,
            Ours::Radau5,
            Peer::DiffsolBdf,
            1e-6,
            stiff_sweep.clone(),
        ),
        (
            Problem::Rober,
            Ours::Radau5,
            Peer::RussellRadau5,
            1e-6,
            stiff_sweep.clone(),
        ),
        (
            Problem::Rober,
            Ours::Radau5,
            Peer::DiffsolBdf,
            1e-6,
            stiff_sweep,
        ),
        (
            Problem::Gyro,
            Ours::Dop853,
            Peer::RussellDopri8,
            Gyro::RTOL,
            gyro_sweep.clone(),
        ),
        (
            Problem::Gyro,
            Ours::Dopri5,
            Peer::RussellDopri5,
            Gyro::RTOL,
            gyro_sweep,
        ),
    ]
}

fn bench(only: Option<&str>) -> Result<(), String> {
    let gyro = Gyro::standard();
    let gyro_ref = gyro.reference_expm().map_err(|e| e.to_string())?;
    let modal = gyro.reference_modal()?;
    println!(
        "gyro reference (expm) q = ({:.15e}, {:.15e}), v = ({:.15e}, {:.15e}); modal closed form differs by {:.1e} (phasor-relative)",
        gyro_ref[0],
        gyro_ref[1],
        gyro_ref[2],
        gyro_ref[3],
        gyro.error(&modal, &gyro_ref)
    );
    let b = Bench { gyro, gyro_ref };
    let pairs: Vec<_> = pairs()
        .into_iter()
        .filter(|(p, ..)| only.is_none_or(|o| o == p.name()))
        .collect();
    let mut sweeps = Vec::new();
    for (p, m, peer, main_tol, _) in &pairs {
        let [a, c] = b.run_pair(*p, *m, *peer, *main_tol)?;
        println!(
            "bench {} {} vs {}: time ratio {:.2}, error ours {:.1e} peer {:.1e}",
            p.name(),
            m.name(),
            peer.name(),
            a.time / c.time,
            a.error,
            c.error
        );
    }
    println!();
    for (p, m, peer, _, sweep) in &pairs {
        println!(
            "sweep {} {} vs {} (times: median wall seconds of one solve)",
            p.name(),
            m.name(),
            peer.name()
        );
        let mut rows = Vec::new();
        for &rtol in sweep {
            let [a, c] = b.run_pair(*p, *m, *peer, rtol)?;
            println!(
                "  rtol {rtol:.0e}: time ours {:.3e} peer {:.3e} ratio {:.2}, error ours {:.1e} peer {:.1e}\n      ours [{}]\n      peer [{}]",
                a.time,
                c.time,
                a.time / c.time,
                a.error,
                c.error,
                a.out.work,
                c.out.work
            );
            rows.push((a.time, a.error, c.time, c.error));
        }
        sweeps.push((*p, *m, *peer, rows));
    }
    println!();
    // Equal-error comparison: our time interpolated (log–log) at each peer error.
    for (p, m, peer, rows) in &sweeps {
        let ours: Vec<(f64, f64)> = rows.iter().map(|r| (r.1, r.0)).collect();
        let mut parts = Vec::new();
        for r in rows {
            if let Some(t) = time_at_error(&ours, r.3) {
                parts.push(format!("{:.0e}: {:.2}", r.3, t / r.2));
            }
        }
        println!(
            "equal-error {} {} vs {}: our time / peer time at the peer's achieved error {}",
            p.name(),
            m.name(),
            peer.name(),
            if parts.is_empty() {
                "(no overlap)".to_string()
            } else {
                parts.join(", ")
            }
        );
    }
    Ok(())
}

/// Time our method needs for `err` by log–log interpolation between sweep points
/// (`(error, time)` pairs); `None` outside the measured error range.
fn time_at_error(pts: &[(f64, f64)], err: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for w in pts.windows(2) {
        let ((e0, t0), (e1, t1)) = (w[0], w[1]);
        let (lo, hi) = (e0.min(e1), e0.max(e1));
        if err >= lo && err <= hi && e0 > 0.0 && e1 > 0.0 {
            let t = if e0 == e1 {
                t0.min(t1)
            } else {
                let s = (err.ln() - e0.ln()) / (e1.ln() - e0.ln());
                (t0.ln() + s * (t1.ln() - t0.ln())).exp()
            };
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
    }
    best
}

/// One untimed solve of one side of a pair (for `perf` / `valgrind --tool=callgrind`):
/// `profile <problem> <0 = ours | 1 = peer> <rtol>`, first pair of that problem.
fn profile(args: Vec<String>) -> Result<(), String> {
    let [p, side, rtol] = args.as_slice() else {
        return Err("profile takes <problem> <0|1> <rtol>".to_string());
    };
    let rtol: f64 = rtol.parse().map_err(|e| format!("rtol: {e}"))?;
    let (prob, m, peer, ..) = pairs()
        .into_iter()
        .find(|(q, ..)| q.name() == p)
        .ok_or_else(|| format!("unknown problem {p}"))?;
    let gyro = Gyro::standard();
    let b = Bench {
        gyro,
        gyro_ref: gyro.reference_expm().map_err(|e| e.to_string())?,
    };
    let out = if side == "0" {
        b.ours_once(prob, m, rtol)?
    } else {
        let y0 = Bench::y0(prob);
        let te = b.t_end(prob);
        let sys = match prob {
            Problem::Vdp => vdp_russell(),
            Problem::Rober => rober_russell(),
            Problem::Gyro => gyro_russell(gyro),
        };
        let atol = match prob {
            Problem::Vdp => rtol,
            Problem::Rober => rober_atol(rtol)[0],
            Problem::Gyro => Gyro::ATOL_PER_RTOL * rtol,
        };
        let h_ini = if prob == Problem::Gyro {
            H0_GYRO
        } else {
            H0_STIFF
        };
        let setup = RussellSetup {
            method: peer.russell_method(),
            rtol,
            atol,
            h_ini,
        };
        runners::russell(&sys, setup, &y0, te)?
    };
    println!(
        "{} {}: [{}]",
        prob.name(),
        if side == "0" { m.name() } else { peer.name() },
        out.work
    );
    Ok(())
}

/// Recompute the references with independent methods at tight tolerances.
fn reference() -> Result<(), String> {
    let b = Bench {
        gyro: Gyro::standard(),
        gyro_ref: [0.0; 4],
    };
    let e = |e: solver::ode::OdeError| e.to_string();
    let show = |name: &str, y: &[f64], w: &runners::Work| {
        let ys: Vec<String> = y.iter().map(|v| format!("{v:.16e}")).collect();
        println!("{name}: y = ({}) [{w}]", ys.join(", "));
    };
    // Van der Pol: explicit DOP853 (stability-limited in the slow phases, so it needs many
    // steps, but it shares nothing with the implicit codes) and the Radau5 codes.
    let vdp = VanDerPol { mu: MU };
    let y0 = [2.0, 0.0];
    for tol in [1e-12, 1e-13, 1e-14] {
        let o = b.options(Problem::Vdp, tol);
        let r = runners::ours(Dop853::new(2, o).map_err(e)?, &vdp, &y0, VDP_T_END)?;
        show(&format!("vdp ours dop853 tol {tol:.0e}"), &r.y, &r.work);
    }
    for tol in [1e-12, 1e-13] {
        let o = b.options(Problem::Vdp, tol);
        let r = runners::ours(Radau5::new(2, o).map_err(e)?, &vdp, &y0, VDP_T_END)?;
        show(&format!("vdp ours radau5 tol {tol:.0e}"), &r.y, &r.work);
        for method in [Method::DoPri8, Method::Radau5] {
            let s = RussellSetup {
                method,
                rtol: tol,
                atol: tol,
                h_ini: H0_STIFF,
            };
            let r = runners::russell(&vdp_russell(), s, &y0, VDP_T_END)?;
            show(
                &format!("vdp russell {method:?} tol {tol:.0e}"),
                &r.y,
                &r.work,
            );
        }
    }
    // Robertson: both Radau5 codes at tight tolerances, to 4e10 and to 1e11.
    for t_end in [4e10, 1e11] {
        for tol in [1e-10, 1e-11, 1e-12] {
            let o = b.options(Problem::Rober, tol);
            let r = runners::ours(
                Radau5::new(3, o).map_err(e)?,
                &Robertson,
                &[1.0, 0.0, 0.0],
                t_end,
            )?;
            show(
                &format!("robertson t={t_end:.0e} ours radau5 rtol {tol:.0e}"),
                &r.y,
                &r.work,
            );
            let s = RussellSetup {
                method: Method::Radau5,
                rtol: tol,
                atol: rober_atol(tol)[0],
                h_ini: H0_STIFF,
            };
            let mut r = runners::russell(&rober_russell(), s, &[1.0, 0.0, 0.0], t_end)?;
            r.y[1] /= ROBER_Y2_SCALE;
            show(
                &format!("robertson t={t_end:.0e} russell radau5 rtol {tol:.0e}"),
                &r.y,
                &r.work,
            );
        }
    }
    println!("robertson t=1e11 Hairer test set: y = (2.083340149701255e-8, 8.333360770334713e-14, 9.999999791665050e-1)");
    let g = Gyro::standard();
    let a = g.reference_expm().map_err(|e| e.to_string())?;
    let m = g.reference_modal()?;
    println!(
        "gyro expm : {a:?}\ngyro modal: {m:?}\nphasor-relative difference {:.2e}",
        g.error(&m, &a)
    );
    Ok(())
}

fn main() {
    let arg = std::env::args().nth(1);
    let r = match arg.as_deref() {
        None => bench(None),
        Some("reference") => reference(),
        Some("only") => match std::env::args().nth(2) {
            Some(p) if ["vdp", "robertson", "gyro"].contains(&p.as_str()) => bench(Some(&p)),
            _ => Err("`only` takes one of vdp, robertson, gyro".to_string()),
        },
        Some("profile") => profile(std::env::args().skip(2).collect()),
        Some(other) => Err(format!(
            "unknown argument `{other}` (expected none, `reference`, `only <problem>` or `profile <problem> <pair index 0|1> <rtol>`)"
        )),
    };
    if let Err(e) = r {
        eprintln!("solver-bench: {e}");
        std::process::exit(1);
    }
}
