//! Exponential Rosenbrock–Euler propagation of a mildly nonlinear system of fixed size `N`,
//! with a cached linear operator and an error test ([`ExponentialEuler`]).
//!
//! # Method
//! For `y' = f(y, τ)`, `y ∈ ℝᴺ`, that is linear up to a small remainder, take a matrix `L`
//! (the Jacobian of `f` at some earlier state and time; any `L` gives a consistent method, a
//! good one makes the remainder small) and write
//!
//! ```text
//! y' = L y + r(y, τ),      y(h) = e^{hL} y₀ + ∫₀ʰ e^{(h−s)L} r(y(s), s) ds.
//! ```
//!
//! With `φ₁(z) = (e^z − 1)/z`, `φ₂(z) = (e^z − 1 − z)/z²` and `P₁ = hφ₁(hL)`,
//! `P₂ = hφ₂(hL)`, one step from `(τ₀, y₀)` is (exponential Rosenbrock–Euler with a
//! linear-in-time forcing term and one nonlinear correction stage):
//!
//! ```text
//! f₀ = f(y₀, τ₀),   f_h = f(y₀, τ₀ + h),
//! U = y₀ + P₁ f₀ + P₂ (f_h − f₀),                         (exact if r is affine in τ only)
//! g = f(U, τ₀ + h) − f_h − L (U − y₀),                     (nonlinear remainder at the end)
//! y₁ = U + P₂ g.
//! ```
//!
//! `U` is the exact solution of `y' = f(y₀, τ₀) + L (y − y₀) + (f_h − f₀) (τ − τ₀)/h`, i.e.
//! of the system linearized about `y₀` with the secant in time of the forcing; `y₁` adds the
//! remainder interpolated linearly in time (zero at `τ₀` by construction, `g` at `τ₀ + h`).
//! So the step is exact (up to rounding) when `f` is affine in `y` with Jacobian `L` and
//! affine in `τ`; for a system whose nonlinearity is weak near the states it visits (a
//! feedback loop in lock, a bilinear coupling to a slow input) the remainder is second order
//! in the deviations from the point `L` was taken at. Each step costs two or three
//! evaluations of `f` and four matrix–vector products.
//!
//! # Error control
//! The correction `P₂ g` is the whole effect of the nonlinearity (and of `L` differing from
//! the current Jacobian) over the step. [`ExponentialEuler::attempt`] accepts a step when
//! its weighted RMS norm
//!
//! ```text
//! err = sqrt( (1/N) Σᵢ ( (P₂ g)ᵢ / (atolᵢ + rtol · max(|y₀ᵢ|, |y₁ᵢ|)) )² ) ≤ 1
//! ```
//!
//! (the weights of the adaptive integrators) and `y₁` is finite: then the
//! neglected part, the deviation of the remainder from a linear function of time, is smaller
//! still by a factor of order `h‖J − L‖` plus the relative curvature of the remainder over
//! the step. The estimate grows like `h²` for a fixed `L` taken at the step's start.
//!
//! # Operator and fallback
//! [`ExponentialEuler::refresh`] recomputes `L` at the current state by central differences
//! of `f` (perturbation `6e-6 · atolⱼ / rtol` in component `j`, where truncation and rounding
//! errors balance) and its `φ`s for the step `h`. [`ExponentialEuler::step`] is the whole
//! policy: it recomputes the operator when `h` changed, tries the step, and after a
//! rejection recomputes the operator at the current state and tries once more; if that
//! fails too (or the `φ`s are not finite) it declines, and declines the next
//! [`COOLDOWN`](ExponentialEuler::COOLDOWN) steps without trying, so that a caller in a
//! strongly nonlinear phase does not pay a refresh per step. A declined step is the caller's
//! to integrate otherwise (for example with [`Dop853`](super::dop853::Dop853)); the caller also
//! says when the system is far from linear (`linearizable = false`), which declines too.
//!
//! # φ-functions
//! In coordinates scaled by the absolute tolerances (`X = h S⁻¹ L S`, `S = diag(atol)`) and
//! balanced by a diagonal similarity of powers of two, `φ₂(X/2ˢ)` by its Taylor series to
//! degree [`TAYLOR_DEGREE`] (12) with `‖X/2ˢ‖₁ ≤ ½` (truncation below `2⁻¹³/15! ≈ 1e-16`),
//! `φ₁ = I + Xφ₂`, `φ₀ = I + Xφ₁`, then `s` doublings
//!
//! ```text
//! φ₀(2X) = φ₀(X)²,   φ₁(2X) = ½ (φ₀(X) + I) φ₁(X),   φ₂(2X) = ¼ ((φ₀(X) + I) φ₂(X) + φ₁(X)).
//! ```
//!
//! As in scaling and squaring for `e^X`, each doubling about doubles the relative rounding
//! error, so the `φ`s carry a relative error of order `2ˢ N ε ≈ 2 ‖X‖₁ N ε` (times the
//! growth of `‖e^{X/2ᵏ}‖` for a non-normal `X`); [`phi12`] is public so that this can be
//! checked against [`expm`](crate::linalg::expm) of the augmented matrix
//! `[[X, I, 0], [0, 0, I], [0, 0, 0]]`, whose exponential holds `e^X`, `φ₁(X)` and `φ₂(X)`
//! in its first block row.
//!
//! Everything is fixed-size on the stack (`N` is a const generic): no step or refresh
//! allocates.

use super::error::OdeError;
use super::system::OdeSystem;

/// A square matrix stored by columns: `m[j][i]` is row `i`, column `j`.
pub type Matrix<const N: usize> = [[f64; N]; N];

/// Degree of the Taylor polynomial of `φ₂` at `‖X‖₁ ≤ ½`.
pub const TAYLOR_DEGREE: usize = 12;

/// Relative perturbation of the central-difference Jacobian (`ε^{1/3}`: truncation and
/// rounding errors balance near 1e-11 relative). Only efficiency depends on it.
const FD_REL: f64 = 6e-6;

fn zero<const N: usize>() -> Matrix<N> {
    [[0.0; N]; N]
}

fn identity<const N: usize>() -> Matrix<N> {
    let mut m = zero();
    for (i, col) in m.iter_mut().enumerate() {
        col[i] = 1.0;
    }
    m
}

/// `a b` (column storage: column `j` of the product is `a` times column `j` of `b`).
fn matmul<const N: usize>(a: &Matrix<N>, b: &Matrix<N>) -> Matrix<N> {
    let mut c = zero();
    for (cj, bj) in c.iter_mut().zip(b) {
        for (ak, &bkj) in a.iter().zip(bj) {
            for (ci, &aik) in cj.iter_mut().zip(ak) {
                *ci += aik * bkj;
            }
        }
    }
    c
}

/// `a x` (the product every propagation step of this module and of its users makes).
#[inline]
pub fn matvec<const N: usize>(a: &Matrix<N>, x: &[f64; N]) -> [f64; N] {
    let mut y = [0.0; N];
    for (ak, &xk) in a.iter().zip(x) {
        for (yi, &aik) in y.iter_mut().zip(ak) {
            *yi += aik * xk;
        }
    }
    y
}

fn lin<const N: usize>(a: f64, x: &Matrix<N>, b: f64, y: &Matrix<N>) -> Matrix<N> {
    std::array::from_fn(|j| std::array::from_fn(|i| a * x[j][i] + b * y[j][i]))
}

fn norm_1<const N: usize>(a: &Matrix<N>) -> f64 {
    a.iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Diagonal `d` (powers of two) such that `D⁻¹ X D` has balanced row and column norms
/// (Parlett–Reinsch, as LAPACK's `gebal` without permutations). The similarity is exact in
/// floating point; it lowers `‖X‖₁` (and so the doublings) where the tolerance scaling leaves
/// one-way couplings large.
fn balance<const N: usize>(x: &mut Matrix<N>) -> [f64; N] {
    let mut d = [1.0; N];
    for _sweep in 0..32 {
        let mut converged = true;
        for i in 0..N {
            let c: f64 = (0..N).filter(|&j| j != i).map(|j| x[i][j].abs()).sum();
            let r: f64 = (0..N).filter(|&j| j != i).map(|j| x[j][i].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut cc, mut f) = (c, 1.0);
            let s = c + r;
            while cc < 0.5 * r && f < 1e150 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc > 2.0 * r && f > 1e-150 {
                f *= 0.5;
                cc *= 0.25;
            }
            // Column i is scaled by f and row i by 1/f: the new sum is c f + r / f.
            if c * f + r / f < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..N {
                    x[i][j] *= f;
                    x[j][i] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// `(φ₁(X), φ₂(X))` of a matrix stored by columns (see the module docs); `None` for a
/// non-finite `X` or result.
pub fn phi12<const N: usize>(x: &Matrix<N>) -> Option<(Matrix<N>, Matrix<N>)> {
    phi12_counted(x, &mut 0)
}

/// [`phi12`], adding to `products` the `N × N` matrix products it forms (`TAYLOR_DEGREE + 2`,
/// and 3 per doubling but the last's 2): a measure of its work that does not depend on the
/// machine, for callers that budget it (`s` doublings cost about `3s` products more).
pub fn phi12_counted<const N: usize>(
    x: &Matrix<N>,
    products: &mut u64,
) -> Option<(Matrix<N>, Matrix<N>)> {
    let mut xb = *x;
    let d = balance(&mut xb);
    let (p1, p2) = phi12_balanced(&xb, products)?;
    // φ(X) = D φ(D⁻¹ X D) D⁻¹: entry (i, j) times d_i / d_j.
    let undo = |f: &Matrix<N>| -> Matrix<N> {
        std::array::from_fn(|j| std::array::from_fn(|i| f[j][i] * d[i] / d[j]))
    };
    Some((undo(&p1), undo(&p2)))
}

/// The algebra the `φ` recurrences need: a dense matrix, or a block-lower-triangular one
/// ([`Lower`]) whose zero block is never formed.
trait Square: Sized {
    fn eye() -> Self;
    fn mul(&self, b: &Self) -> Self;
    /// `a x + b y`.
    fn lin(a: f64, x: &Self, b: f64, y: &Self) -> Self;
    fn norm_1(&self) -> f64;
    fn all_finite(&self) -> bool;
}

impl<const N: usize> Square for Matrix<N> {
    fn eye() -> Self {
        identity()
    }
    fn mul(&self, b: &Self) -> Self {
        matmul(self, b)
    }
    fn lin(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        lin(a, x, b, y)
    }
    fn norm_1(&self) -> f64 {
        norm_1(self)
    }
    fn all_finite(&self) -> bool {
        self.iter().flatten().all(|v| v.is_finite())
    }
}

/// A block-lower-triangular matrix `[[A, 0], [C, D]]` (`A` of the first `P` coordinates,
/// `D` of the last `Q`; each block by columns): states that only feed the last `Q` (a
/// filter that feeds nothing back). Products, powers and `φ`s keep the zero block, so the
/// recurrences cost `P³ + Q³ + PQ(P + Q)` a product instead of `(P + Q)³`.
#[derive(Debug, Clone, Copy)]
struct Lower<const P: usize, const Q: usize> {
    a: Matrix<P>,
    /// Column `j < P`: rows `P..P + Q`.
    c: [[f64; Q]; P],
    d: Matrix<Q>,
}

impl<const P: usize, const Q: usize> Square for Lower<P, Q> {
    fn eye() -> Self {
        Lower {
            a: identity(),
            c: [[0.0; Q]; P],
            d: identity(),
        }
    }
    fn mul(&self, b: &Self) -> Self {
        // [[A₁, 0], [C₁, D₁]] [[A₂, 0], [C₂, D₂]] = [[A₁A₂, 0], [C₁A₂ + D₁C₂, D₁D₂]].
        let mut c = [[0.0; Q]; P];
        for (cj, (a2j, c2j)) in c.iter_mut().zip(b.a.iter().zip(&b.c)) {
            for (c1k, &x) in self.c.iter().zip(a2j) {
                for (ci, &v) in cj.iter_mut().zip(c1k) {
                    *ci += v * x;
                }
            }
            for (d1k, &x) in self.d.iter().zip(c2j) {
                for (ci, &v) in cj.iter_mut().zip(d1k) {
                    *ci += v * x;
                }
            }
        }
        Lower {
            a: matmul(&self.a, &b.a),
            c,
            d: matmul(&self.d, &b.d),
        }
    }
    fn lin(a: f64, x: &Self, b: f64, y: &Self) -> Self {
        Lower {
            a: lin(a, &x.a, b, &y.a),
            c: std::array::from_fn(|j| std::array::from_fn(|i| a * x.c[j][i] + b * y.c[j][i])),
            d: lin(a, &x.d, b, &y.d),
        }
    }
    fn norm_1(&self) -> f64 {
        let sum = |c: &[f64]| c.iter().map(|v| v.abs()).sum::<f64>();
        let left = self.a.iter().zip(&self.c).map(|(a, c)| sum(a) + sum(c));
        left.chain(self.d.iter().map(|d| sum(d)))
            .fold(0.0, f64::max)
    }
    fn all_finite(&self) -> bool {
        let a = self.a.iter().flatten();
        a.chain(self.c.iter().flatten())
            .chain(self.d.iter().flatten())
            .all(|v| v.is_finite())
    }
}

fn phi12_balanced<M: Square>(x: &M, products: &mut u64) -> Option<(M, M)> {
    let norm = x.norm_1();
    if !norm.is_finite() {
        return None;
    }
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil().min(1000.0) as i32
    } else {
        0
    };
    *products += (TAYLOR_DEGREE + 2) as u64 + (3 * s as u64).saturating_sub(1);
    let xs = M::lin(0.5f64.powi(s), x, 0.0, x);
    let eye = M::eye();
    // 1/(k+2)! for k = 0..=TAYLOR_DEGREE.
    let mut inv_fact = [0.0; TAYLOR_DEGREE + 1];
    let mut f = 2.0;
    for (k, c) in inv_fact.iter_mut().enumerate() {
        *c = 1.0 / f;
        f *= (k + 3) as f64;
    }
    let mut p2 = M::lin(inv_fact[TAYLOR_DEGREE], &eye, 0.0, &eye);
    for &c in inv_fact[..TAYLOR_DEGREE].iter().rev() {
        p2 = M::lin(1.0, &xs.mul(&p2), c, &eye);
    }
    let mut p1 = M::lin(1.0, &eye, 1.0, &xs.mul(&p2));
    let mut p0 = M::lin(1.0, &eye, 1.0, &xs.mul(&p1));
    for level in 0..s {
        let q = M::lin(1.0, &p0, 1.0, &eye);
        let n2 = M::lin(0.25, &q.mul(&p2), 0.25, &p1);
        let n1 = M::lin(0.5, &q.mul(&p1), 0.0, &p1);
        if level + 1 < s {
            p0 = p0.mul(&p0);
        }
        p1 = n1;
        p2 = n2;
    }
    let ok = p1.all_finite() && p2.all_finite();
    ok.then_some((p1, p2))
}

/// [`phi12`] of a matrix whose coordinates `out` (`Q` distinct indices, `P + Q = N`) feed no
/// other coordinate (`x[j][i] = 0` for `j` in `out`, `i` not): the same balancing, Taylor
/// polynomial and doublings on the block-lower-triangular form (loop coordinates in
/// ascending order, then `out`), whose zero block is never formed (about half the work for
/// 9 + 5). The same method as [`phi12`]; the sums run in another order, so the results agree
/// to rounding. `None` where [`phi12`] is, or if `x` does not have that structure.
pub fn phi12_lower<const N: usize, const P: usize, const Q: usize>(
    x: &Matrix<N>,
    out: &[usize; Q],
) -> Option<(Matrix<N>, Matrix<N>)> {
    phi12_lower_counted::<N, P, Q>(x, out, &mut 0)
}

/// [`phi12_lower`], adding to `products` its block products as [`phi12_counted`] counts
/// (each costs about half a dense one for 9 + 5).
pub fn phi12_lower_counted<const N: usize, const P: usize, const Q: usize>(
    x: &Matrix<N>,
    out: &[usize; Q],
    products: &mut u64,
) -> Option<(Matrix<N>, Matrix<N>)> {
    if P + Q != N || out.iter().any(|&k| k >= N) {
        return None;
    }
    let mut is_out = [false; N];
    for &k in out {
        is_out[k] = true;
    }
    let mut perm = [0usize; N];
    let mut p = 0;
    for (k, _) in is_out.iter().enumerate().filter(|(_, o)| !**o) {
        perm[p] = k;
        p += 1;
    }
    if p != P {
        return None; // repeated indices in `out`
    }
    perm[P..].copy_from_slice(out);
    let feeds_back = out
        .iter()
        .any(|&j| (0..N).any(|i| !is_out[i] && x[j][i] != 0.0));
    if feeds_back {
        return None;
    }
    let mut xb = *x;
    let d = balance(&mut xb);
    let at = |m: &Matrix<N>, j: usize, i: usize| m[perm[j]][perm[i]];
    let blocks = Lower::<P, Q> {
        a: std::array::from_fn(|j| std::array::from_fn(|i| at(&xb, j, i))),
        c: std::array::from_fn(|j| std::array::from_fn(|i| at(&xb, j, P + i))),
        d: std::array::from_fn(|j| std::array::from_fn(|i| at(&xb, P + j, P + i))),
    };
    let (f1, f2) = phi12_balanced(&blocks, products)?;
    // Back to the original order, undoing the balancing: entry (i, j) times d_i / d_j.
    let full = |f: &Lower<P, Q>| -> Matrix<N> {
        let mut m: Matrix<N> = zero();
        for j in 0..P {
            for i in 0..P {
                m[perm[j]][perm[i]] = f.a[j][i];
            }
            for i in 0..Q {
                m[perm[j]][perm[P + i]] = f.c[j][i];
            }
        }
        for j in 0..Q {
            for i in 0..Q {
                m[perm[P + j]][perm[P + i]] = f.d[j][i];
            }
        }
        std::array::from_fn(|j| std::array::from_fn(|i| m[j][i] * d[i] / d[j]))
    };
    Some((full(&f1), full(&f2)))
}

/// `X = h S⁻¹ L S` with `S = diag(scale)` and its `(φ₁(X), φ₂(X))` ([`phi12`]): the `φ`s of
/// `hL` in the coordinates scaled by `scale` (the tolerance scales), where their Taylor and
/// doubling arithmetic is balanced.
fn scaled_phi12<const N: usize>(
    l: &Matrix<N>,
    h: f64,
    scale: &[f64; N],
    products: &mut u64,
) -> Option<(Matrix<N>, Matrix<N>, Matrix<N>)> {
    let x = scaled(l, h, scale);
    let (f1, f2) = phi12_counted(&x, products)?;
    Some((x, f1, f2))
}

/// `X = h S⁻¹ L S`, `S = diag(scale)`.
fn scaled<const N: usize>(l: &Matrix<N>, h: f64, scale: &[f64; N]) -> Matrix<N> {
    std::array::from_fn(|j| std::array::from_fn(|i| h * l[j][i] * scale[j] / scale[i]))
}

/// `h S F S⁻¹`: a scaled `φ` back in the original coordinates, times `h`.
fn unscale_times_h<const N: usize>(f: &Matrix<N>, h: f64, scale: &[f64; N]) -> Matrix<N> {
    std::array::from_fn(|j| std::array::from_fn(|i| h * f[j][i] * scale[i] / scale[j]))
}

/// The exact discretization of `x' = L x + b(τ)` over a step `h`: the transition matrix
/// `Φ = e^{hL}` and `P₁ = hφ₁(hL)`, `P₂ = hφ₂(hL)`, so that for an input linear in time,
/// `b(τ) = b₀ + (b₁ − b₀) τ/h`,
///
/// ```text
/// x(h) = Φ x(0) + P₁ b₀ + P₂ (b₁ − b₀)
/// ```
///
/// exactly (`∫₀ʰ e^{(h−s)L} ds = hφ₁(hL)`, `∫₀ʰ e^{(h−s)L} s ds = h²φ₂(hL)`). Computed as the
/// [`ExponentialEuler`]'s operator is, in coordinates scaled by `scale` (`Φ = I + X φ₁(X)`
/// there), with its relative error (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Discretization<const N: usize> {
    /// Step `h`.
    pub h: f64,
    /// `Φ = e^{hL}` (by columns).
    pub phi: Matrix<N>,
    /// `P₁ = hφ₁(hL)`.
    pub p1: Matrix<N>,
    /// `P₂ = hφ₂(hL)`.
    pub p2: Matrix<N>,
}

impl<const N: usize> Discretization<N> {
    /// The discretization of `L` over `h` in the coordinates of `scale` (each > 0); `None`
    /// when the `φ`s are not finite.
    pub fn new(l: &Matrix<N>, h: f64, scale: &[f64; N]) -> Option<Self> {
        Self::new_counted(l, h, scale, &mut 0)
    }

    /// [`new`](Self::new), adding to `products` the matrix products its `φ`s formed
    /// ([`phi12_counted`]) and the one of `Φ`.
    pub fn new_counted(
        l: &Matrix<N>,
        h: f64,
        scale: &[f64; N],
        products: &mut u64,
    ) -> Option<Self> {
        let (x, f1, f2) = scaled_phi12(l, h, scale, products)?;
        *products += 1;
        Some(Self::from_phis(&x, &f1, &f2, h, scale))
    }

    /// [`new`](Self::new) for an `L` whose coordinates `out` feed no other coordinate, by
    /// [`phi12_lower`] (about half the work for 9 + 5); `None` also if `L` does not have that
    /// structure.
    pub fn new_lower<const P: usize, const Q: usize>(
        l: &Matrix<N>,
        h: f64,
        scale: &[f64; N],
        out: &[usize; Q],
    ) -> Option<Self> {
        Self::new_lower_counted::<P, Q>(l, h, scale, out, &mut 0)
    }

    /// [`new_lower`](Self::new_lower), adding to `products` the products its `φ`s formed
    /// ([`phi12_lower_counted`]) and the one of `Φ`.
    pub fn new_lower_counted<const P: usize, const Q: usize>(
        l: &Matrix<N>,
        h: f64,
        scale: &[f64; N],
        out: &[usize; Q],
        products: &mut u64,
    ) -> Option<Self> {
        let x = scaled(l, h, scale);
        let (f1, f2) = phi12_lower_counted::<N, P, Q>(&x, out, products)?;
        *products += 1;
        Some(Self::from_phis(&x, &f1, &f2, h, scale))
    }

    /// `Φ = I + X φ₁(X)`, `P₁`, `P₂` from the scaled `φ`s.
    fn from_phis(x: &Matrix<N>, f1: &Matrix<N>, f2: &Matrix<N>, h: f64, scale: &[f64; N]) -> Self {
        let mut e = matmul(x, f1);
        for (i, col) in e.iter_mut().enumerate() {
            col[i] += 1.0;
        }
        // Φ = S e^X S⁻¹ (no factor h).
        let phi = std::array::from_fn(|j| std::array::from_fn(|i| e[j][i] * scale[i] / scale[j]));
        Discretization {
            h,
            phi,
            p1: unscale_times_h(f1, h, scale),
            p2: unscale_times_h(f2, h, scale),
        }
    }
}

/// Work counters of an [`ExponentialEuler`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExponentialStats {
    /// Accepted exponential steps.
    pub exponential_steps: u64,
    /// Recomputations of the linear operator and its `φ`-functions.
    pub refreshes: u64,
    /// Steps [`ExponentialEuler::step`] declined (the caller integrated them otherwise).
    pub fallbacks: u64,
}

/// The linear operator `L` and its `φ`-functions for one step size.
#[derive(Debug, Clone, PartialEq)]
pub struct Operator<const N: usize> {
    /// Step size the matrices are for (0: none yet).
    pub h: f64,
    /// `L` (by columns).
    pub l: Matrix<N>,
    /// `hφ₁(hL)`.
    pub p1: Matrix<N>,
    /// `hφ₂(hL)`.
    pub p2: Matrix<N>,
}

impl<const N: usize> Operator<N> {
    /// No operator yet (`h = 0`, zero matrices): the next step recomputes it.
    pub fn empty() -> Self {
        Operator {
            h: 0.0,
            l: zero(),
            p1: zero(),
            p2: zero(),
        }
    }
}

/// Outcome of one [`ExponentialEuler::attempt`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Attempt<const N: usize> {
    /// The error test passed: the state at the end of the step and the error norm (≤ 1).
    Accepted {
        /// `y₁`.
        y: [f64; N],
        /// Weighted RMS norm of the correction `P₂ g`.
        err: f64,
    },
    /// The error test failed (`err > 1`, a non-finite state, or no operator for the step).
    Rejected {
        /// Weighted RMS norm of the correction (infinite without an operator).
        err: f64,
    },
}

/// Exponential Rosenbrock–Euler propagator of an `N`-dimensional system (see the module
/// docs): the cached operator, the tolerances of the error test, and counters.
///
/// The operator, cooldown and counters are plain data, so a caller can save and restore
/// them (an FMU state) or roll them back after a failed step.
#[derive(Debug, Clone, PartialEq)]
pub struct ExponentialEuler<const N: usize> {
    /// The cached operator.
    pub operator: Operator<N>,
    atol: [f64; N],
    rtol: f64,
    /// Steps [`step`](Self::step) still declines without trying.
    pub cooldown: u32,
    /// Work counters.
    pub stats: ExponentialStats,
    /// Right-hand-side evaluations and matrix products of the `φ`s so far: the work done,
    /// counted the same on any machine (for a caller's work budget; not part of a state).
    pub work: ExponentialWork,
}

/// Work an [`ExponentialEuler`] has done, in operations whose cost does not vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExponentialWork {
    /// Evaluations of `f` (steps and difference Jacobians).
    pub rhs_evals: u64,
    /// `N × N` matrix products formed for the `φ`s ([`phi12_counted`]).
    pub matrix_products: u64,
    /// Step attempts (each also about four matrix–vector products).
    pub attempts: u64,
}

impl<const N: usize> ExponentialEuler<N> {
    /// Steps declined after a failed retry before the exponential step is tried again.
    pub const COOLDOWN: u32 = 8;

    /// A propagator with absolute tolerances `atol` (also the scaling of the `φ` computation
    /// and of the difference Jacobian; each finite and > 0) and relative tolerance `rtol`
    /// (finite and > 0), without an operator.
    pub fn new(atol: [f64; N], rtol: f64) -> Result<Self, OdeError> {
        if !(rtol.is_finite() && rtol > 0.0) {
            return Err(OdeError::InvalidOptions {
                name: "rtol",
                value: rtol,
                reason: "must be finite and > 0",
            });
        }
        if let Some(&a) = atol.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
            return Err(OdeError::InvalidOptions {
                name: "atol",
                value: a,
                reason: "every component must be finite and > 0",
            });
        }
        Ok(ExponentialEuler {
            operator: Operator::empty(),
            atol,
            rtol,
            cooldown: 0,
            stats: ExponentialStats::default(),
            work: ExponentialWork::default(),
        })
    }

    /// The absolute tolerances.
    pub fn atol(&self) -> &[f64; N] {
        &self.atol
    }

    /// The relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    fn eval<S: OdeSystem + ?Sized>(sys: &S, tau: f64, y: &[f64; N]) -> [f64; N] {
        let mut d = [0.0; N];
        sys.rhs(tau, y, &mut d);
        d
    }

    /// Recompute `L` (the Jacobian of `f` at `(τ₀, y₀)`, central differences) and the `φ`s
    /// for the step `h`. If they are not finite, or `sys.dim()` is not `N`, the operator is
    /// emptied (the next attempt is rejected).
    pub fn refresh<S: OdeSystem + ?Sized>(&mut self, sys: &S, tau0: f64, y0: &[f64; N], h: f64) {
        self.stats.refreshes += 1;
        if sys.dim() != N {
            self.operator = Operator::empty();
            return;
        }
        let mut l = zero();
        for j in 0..N {
            let dj = FD_REL * self.atol[j] / self.rtol;
            let (mut yp, mut ym) = (*y0, *y0);
            yp[j] += dj;
            ym[j] -= dj;
            let (fp, fm) = (Self::eval(sys, tau0, &yp), Self::eval(sys, tau0, &ym));
            self.work.rhs_evals += 2;
            for i in 0..N {
                l[j][i] = (fp[i] - fm[i]) / (yp[j] - ym[j]);
            }
        }
        self.operator = match scaled_phi12(&l, h, &self.atol, &mut self.work.matrix_products) {
            Some((_, f1, f2)) => Operator {
                h,
                l,
                p1: unscale_times_h(&f1, h, &self.atol),
                p2: unscale_times_h(&f2, h, &self.atol),
            },
            None => Operator::empty(),
        };
    }

    /// One exponential step `[τ₀, τ₀ + h]` with the cached operator, `h` its step size.
    ///
    /// `time_varying = false` promises that `f` does not depend on `τ` over the step: then
    /// `f_h = f₀` and one evaluation is saved. Without an operator (`h = 0`) or with a system
    /// whose dimension is not `N` the attempt is rejected without evaluating `f`.
    pub fn attempt<S: OdeSystem + ?Sized>(
        &self,
        sys: &S,
        tau0: f64,
        y0: &[f64; N],
        time_varying: bool,
    ) -> Attempt<N> {
        let c = &self.operator;
        let h = c.h;
        if h == 0.0 || sys.dim() != N {
            return Attempt::Rejected { err: f64::INFINITY };
        }
        let f0 = Self::eval(sys, tau0, y0);
        let fh = if time_varying {
            Self::eval(sys, tau0 + h, y0)
        } else {
            f0
        };
        let df: [f64; N] = std::array::from_fn(|i| fh[i] - f0[i]);
        let a1 = matvec(&c.p1, &f0);
        let a2 = matvec(&c.p2, &df);
        let a: [f64; N] = std::array::from_fn(|i| a1[i] + a2[i]);
        let u: [f64; N] = std::array::from_fn(|i| y0[i] + a[i]);
        let fu = Self::eval(sys, tau0 + h, &u);
        let la = matvec(&c.l, &a);
        let g: [f64; N] = std::array::from_fn(|i| fu[i] - fh[i] - la[i]);
        let corr = matvec(&c.p2, &g);
        let mut y1 = [0.0; N];
        let mut sum = 0.0;
        for i in 0..N {
            y1[i] = u[i] + corr[i];
            let w = self.atol[i] + self.rtol * y0[i].abs().max(y1[i].abs());
            sum += (corr[i] / w).powi(2);
        }
        let err = (sum / N as f64).sqrt();
        if err <= 1.0 && y1.iter().all(|v| v.is_finite()) {
            Attempt::Accepted { y: y1, err }
        } else {
            Attempt::Rejected { err }
        }
    }

    /// One step `[τ₀, τ₀ + h]` by the policy of the module docs: `Some(y₁)` when an
    /// exponential step passed the error test, `None` when the step is declined and the
    /// caller must integrate it otherwise.
    ///
    /// While [`cooldown`](Self::cooldown) is non-zero the step is declined (and the cooldown
    /// counts down); otherwise, when `linearizable` (the caller's judgement that the system
    /// is near enough to linear, e.g. a loop in lock), the operator is recomputed if it is not
    /// for `h`, the step attempted, and after a rejection the operator recomputed at
    /// `(τ₀, y₀)` and the step attempted once more; a second failure sets the cooldown to
    /// [`COOLDOWN`](Self::COOLDOWN). `before_refresh` is called with the operator about to be
    /// replaced before each recomputation (e.g. to keep a copy for rolling back). Counts
    /// [`ExponentialStats::exponential_steps`] or [`ExponentialStats::fallbacks`].
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        tau0: f64,
        y0: &[f64; N],
        h: f64,
        time_varying: bool,
        linearizable: bool,
        mut before_refresh: impl FnMut(&Operator<N>),
    ) -> Option<[f64; N]> {
        let mut accepted = None;
        if self.cooldown > 0 {
            self.cooldown -= 1;
        } else if linearizable {
            let mut refreshed = false;
            if self.operator.h != h {
                before_refresh(&self.operator);
                self.refresh(sys, tau0, y0, h);
                refreshed = true;
            }
            loop {
                if self.operator.h == h {
                    self.work.attempts += 1;
                    self.work.rhs_evals += 2 + u64::from(time_varying);
                    if let Attempt::Accepted { y, .. } = self.attempt(sys, tau0, y0, time_varying) {
                        accepted = Some(y);
                        break;
                    }
                }
                if refreshed {
                    self.cooldown = Self::COOLDOWN;
                    break;
                }
                before_refresh(&self.operator);
                self.refresh(sys, tau0, y0, h);
                refreshed = true;
            }
        }
        match accepted {
            Some(_) => self.stats.exponential_steps += 1,
            None => self.stats.fallbacks += 1,
        }
        accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block-triangular `φ`s against the dense ones on a 9 + 5 matrix whose last five
    /// coordinates (scattered among the others, as the gyro's sense pairs and ψ are) feed
    /// nothing back, at norms from no doubling to ~12: the same method with the sums in
    /// another order, so they agree to the rounding of the doublings (2ˢ N ε relative to the
    /// largest entry); a matrix that feeds back is refused.
    #[test]
    fn block_triangular_phis_are_the_dense_ones() {
        const N: usize = 14;
        let out = [4, 5, 6, 7, 9];
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut unit = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for scale in [0.01, 1.0, 30.0, 1000.0] {
            let mut x = zero::<N>();
            for (j, col) in x.iter_mut().enumerate() {
                for (i, v) in col.iter_mut().enumerate() {
                    let feeds_back = out.contains(&j) && !out.contains(&i);
                    if !feeds_back && unit() > -0.2 {
                        *v = scale * unit() / N as f64;
                    }
                }
                col[j] -= scale * 0.3;
            }
            let (d1, d2) = phi12(&x).expect("dense");
            let (b1, b2) = phi12_lower::<N, 9, 5>(&x, &out).expect("block");
            let s = norm_1(&x).max(1.0).log2().ceil() + 1.0;
            for (d, b) in [(d1, b1), (d2, b2)] {
                let big = d.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                let tol = 2f64.powf(s) * N as f64 * f64::EPSILON * big;
                for (dc, bc) in d.iter().zip(&b) {
                    for (u, v) in dc.iter().zip(bc) {
                        assert!((u - v).abs() <= tol, "scale {scale}: {u:e} vs {v:e}");
                    }
                }
                // The zero block stays exactly zero.
                for &j in &out {
                    assert!((0..N).filter(|i| !out.contains(i)).all(|i| b[j][i] == 0.0));
                }
            }
            let mut coupled = x;
            coupled[4][0] = 1.0;
            assert!(phi12_lower::<N, 9, 5>(&coupled, &out).is_none());
        }
    }

    /// φ₁, φ₂ of a diagonal matrix against the scalar formulas, over the range of norms that
    /// exercises 0 to ~10 doublings; relative error a few ulp times the doubling count.
    #[test]
    fn phi_functions_of_a_diagonal_matrix() {
        const N: usize = 14;
        let mut x = zero::<N>();
        let vals: [f64; N] = std::array::from_fn(|i| -300.0 + 25.0 * i as f64 + 0.3);
        for (i, v) in vals.iter().enumerate() {
            x[i][i] = *v;
        }
        let (p1, p2) = phi12(&x).expect("finite");
        for (i, &z) in vals.iter().enumerate() {
            let e1 = z.exp_m1() / z;
            let e2 = (z.exp_m1() - z) / (z * z);
            assert!(
                (p1[i][i] - e1).abs() <= 1e-13 * e1.abs(),
                "{z}: {}",
                p1[i][i]
            );
            assert!(
                (p2[i][i] - e2).abs() <= 1e-13 * e2.abs(),
                "{z}: {}",
                p2[i][i]
            );
        }
    }

    /// A rotation–decay block (non-normal coupling included) against the integral
    /// definitions `φ₁(X) = ∫₀¹ e^{(1−s)X} ds`, evaluated via the exact 2×2 exponential.
    #[test]
    fn phi_functions_of_a_damped_rotation() {
        let (a, b) = (-1.3, 7.0);
        let mut x = zero::<14>();
        x[0][0] = a;
        x[1][1] = a;
        x[1][0] = b; // row 0, column 1
        x[0][1] = -b;
        let (p1, _) = phi12(&x).expect("finite");
        // φ₁(a + jb) for the complex eigenvalue: the block is [[Re, −Im], [Im, Re]].
        // X = [[a, b], [−b, a]] acts as multiplication by z̄ = a − jb on (re, im), so φ₁(X)
        // = [[Re φ₁(z), Im φ₁(z)], [−Im φ₁(z), Re φ₁(z)]] with z = a + jb.
        let z = (a, b);
        let e = cexp(z);
        let phi = cdiv((e.0 - 1.0, e.1), z);
        // |X| = 7.1: three doublings; the entries are O(0.15), errors a few ulp of 1.
        assert!((p1[0][0] - phi.0).abs() < 1e-14, "{} {}", p1[0][0], phi.0);
        assert!((p1[1][0] - phi.1).abs() < 1e-14, "{} {}", p1[1][0], phi.1);
        assert!((p1[0][1] + phi.1).abs() < 1e-14);
    }
    /// The discretization of a diagonal system with a rotation–decay block steps an affine
    /// input linear in time exactly: each diagonal component against the scalar closed form
    /// `e^{λh} x₀ + (e^{λh} − 1)/λ b₀ + (e^{λh} − 1 − λh)/(λ² h) (b₁ − b₀)`, and the block's
    /// `Φ` against the exact 2×2 exponential.
    #[test]
    fn discretization_is_exact_for_an_affine_input_linear_in_time() {
        const N: usize = 14;
        let h = 1e-3;
        let mut l = zero::<N>();
        let lambdas: [f64; N] = std::array::from_fn(|i| -50.0 - 700.0 * i as f64);
        for (i, v) in lambdas.iter().enumerate().skip(2) {
            l[i][i] = *v;
        }
        let (a, b) = (-300.0, 4000.0);
        l[0][0] = a;
        l[1][1] = a;
        l[1][0] = b;
        l[0][1] = -b;
        let scale: [f64; N] = std::array::from_fn(|i| 10f64.powi(i as i32 % 5 - 2));
        let d = Discretization::new(&l, h, &scale).expect("finite");
        let (x0, b0, b1): ([f64; N], [f64; N], [f64; N]) = (
            std::array::from_fn(|i| 1.0 + i as f64),
            std::array::from_fn(|i| 0.5 - i as f64),
            std::array::from_fn(|i| 2.0 * i as f64),
        );
        let p = matvec(&d.phi, &x0);
        let q1 = matvec(&d.p1, &b0);
        let db: [f64; N] = std::array::from_fn(|i| b1[i] - b0[i]);
        let q2 = matvec(&d.p2, &db);
        for i in 2..N {
            let z = lambdas[i] * h;
            let e = z.exp();
            let exact = e * x0[i]
                + z.exp_m1() / lambdas[i] * b0[i]
                + (z.exp_m1() - z) / (lambdas[i] * lambdas[i] * h) * db[i];
            let got = p[i] + q1[i] + q2[i];
            assert!(
                (got - exact).abs() <= 1e-13 * exact.abs().max(1.0),
                "{i}: {got} vs {exact}"
            );
        }
        // The block [[a, b], [−b, a]]: Φ = e^{ah} [[cos bh, sin bh], [−sin bh, cos bh]].
        let e = cexp((a * h, b * h));
        for (got, want) in [
            (d.phi[0][0], e.0),
            (d.phi[0][1], -e.1),
            (d.phi[1][0], e.1),
            (d.phi[1][1], e.0),
        ] {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }

    fn cexp(z: (f64, f64)) -> (f64, f64) {
        let r = z.0.exp();
        (r * z.1.cos(), r * z.1.sin())
    }
    fn cdiv(p: (f64, f64), q: (f64, f64)) -> (f64, f64) {
        let n = q.0 * q.0 + q.1 * q.1;
        ((p.0 * q.0 + p.1 * q.1) / n, (p.1 * q.0 - p.0 * q.1) / n)
    }
}
