//! A small equality-constrained SQP: Han–Powell's quasi-Newton method (Powell 1978), the method the paper used to
//! refine the scan's rotation axis (the authors called SciPy's SLSQP). No crate of the stack has a constrained
//! solver (argmin's are unconstrained), so it is written here, with finite-difference derivatives.
//!
//! Minimise f(x) subject to c(x) = 0 (m constraints). Each iteration solves the quadratic model
//! `min ½ pᵀB p + ∇fᵀp  s.t.  c + ∇c p = 0` by its KKT system, takes a backtracking step on the exact L1 merit
//! function `f + μ ‖c‖₁` (μ kept above the multipliers, Powell's rule), and updates the Lagrangian's Hessian
//! approximation B by damped BFGS (Powell's damping keeps B positive definite). Gradients are central differences.
//! The objective need not be smooth everywhere (a bounding box is piecewise linear in its parameters): a failed
//! line search ends the run with the best point found.

use nalgebra::{DMatrix, DVector};

use crate::error::{PerceptError, Result};

/// Settings of [`sqp`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SqpParams {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when the step's norm falls below this (in the units of x) and the constraints hold to `constraint_tol`.
    pub step_tol: f64,
    /// Largest |c_i| accepted as feasible.
    pub constraint_tol: f64,
    /// Central-difference step for gradients.
    pub fd_step: f64,
}

impl Default for SqpParams {
    fn default() -> Self {
        Self { max_iterations: 100, step_tol: 1e-9, constraint_tol: 1e-9, fd_step: 1e-6 }
    }
}

/// The outcome of [`sqp`].
#[derive(Debug, Clone, PartialEq)]
pub struct SqpResult {
    /// The solution.
    pub x: DVector<f64>,
    /// f there.
    pub f: f64,
    /// max |c_i| there.
    pub constraint_violation: f64,
    /// Iterations run.
    pub iterations: usize,
    /// True when the step and constraint tolerances were met (false: iteration cap or a failed line search).
    pub converged: bool,
    /// Objective evaluations.
    pub evaluations: usize,
}

fn grad(f: &dyn Fn(&DVector<f64>) -> f64, x: &DVector<f64>, h: f64, count: &mut usize) -> DVector<f64> {
    let mut g = DVector::zeros(x.len());
    let mut xp = x.clone();
    for i in 0..x.len() {
        let xi = x[i];
        xp[i] = xi + h;
        let fp = f(&xp);
        xp[i] = xi - h;
        let fm = f(&xp);
        xp[i] = xi;
        g[i] = (fp - fm) / (2.0 * h);
    }
    *count += 2 * x.len();
    g
}

fn jac(c: &dyn Fn(&DVector<f64>) -> DVector<f64>, x: &DVector<f64>, m: usize, h: f64) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(m, x.len());
    let mut xp = x.clone();
    for i in 0..x.len() {
        let xi = x[i];
        xp[i] = xi + h;
        let cp = c(&xp);
        xp[i] = xi - h;
        let cm = c(&xp);
        xp[i] = xi;
        a.set_column(i, &((cp - cm) / (2.0 * h)));
    }
    a
}

/// Minimises `f` subject to `c(x) = 0` from `x0`; see the module docs. Errors: a non-finite start, or constraints
/// of inconsistent length.
pub fn sqp(
    f: &dyn Fn(&DVector<f64>) -> f64,
    c: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    x0: &DVector<f64>,
    params: &SqpParams,
) -> Result<SqpResult> {
    let n = x0.len();
    let mut x = x0.clone();
    let mut fx = f(&x);
    let mut cx = c(&x);
    let m = cx.len();
    if !fx.is_finite() || x.iter().chain(cx.iter()).any(|v| !v.is_finite()) {
        return Err(PerceptError::InvalidParameter {
            name: "x0",
            message: "objective or constraints not finite".into(),
        });
    }
    let h = params.fd_step;
    let mut evals = 1;
    let mut b = DMatrix::<f64>::identity(n, n);
    let mut g = grad(f, &x, h, &mut evals);
    let mut a = jac(c, &x, m, h);
    let mut mu: f64 = 0.0;
    let mut converged = false;
    let mut it = 0;
    while it < params.max_iterations {
        it += 1;
        // KKT system [B Aᵀ; A 0] [p; λ] = [−g; −c]
        let mut k = DMatrix::zeros(n + m, n + m);
        k.view_mut((0, 0), (n, n)).copy_from(&b);
        k.view_mut((0, n), (n, m)).copy_from(&a.transpose());
        k.view_mut((n, 0), (m, n)).copy_from(&a);
        let mut rhs = DVector::zeros(n + m);
        rhs.rows_mut(0, n).copy_from(&(-&g));
        rhs.rows_mut(n, m).copy_from(&(-&cx));
        let Some(sol) = k.lu().solve(&rhs) else { break };
        let p = sol.rows(0, n).into_owned();
        let lambda = sol.rows(n, m).into_owned();
        // Powell's rule for the penalty weight
        mu = mu.max(1.1 * lambda.amax() + 1e-12);
        let merit = |fv: f64, cv: &DVector<f64>| fv + mu * cv.iter().map(|v| v.abs()).sum::<f64>();
        let phi0 = merit(fx, &cx);
        let dphi = g.dot(&p) - mu * cx.iter().map(|v| v.abs()).sum::<f64>();
        let mut alpha = 1.0;
        let mut accepted = None;
        while alpha > 1e-10 {
            let xn = &x + &p * alpha;
            let (fn_, cn) = (f(&xn), c(&xn));
            evals += 1;
            if fn_.is_finite() && merit(fn_, &cn) <= phi0 + 1e-4 * alpha * dphi.min(0.0) {
                accepted = Some((xn, fn_, cn));
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, fn_, cn)) = accepted else { break };
        let step = (&xn - &x).norm();
        let gn = grad(f, &xn, h, &mut evals);
        let an = jac(c, &xn, m, h);
        // damped BFGS on the Lagrangian's gradient
        let s = &xn - &x;
        let y = (&gn + an.transpose() * &lambda) - (&g + a.transpose() * &lambda);
        let bs = &b * &s;
        let sbs = s.dot(&bs);
        if sbs > 1e-300 {
            let sy = s.dot(&y);
            let r = if sy >= 0.2 * sbs {
                y
            } else {
                let theta = 0.8 * sbs / (sbs - sy);
                &y * theta + &bs * (1.0 - theta)
            };
            let sr = s.dot(&r);
            if sr > 1e-300 {
                b = &b - (&bs * bs.transpose()) / sbs + (&r * r.transpose()) / sr;
            }
        }
        x = xn;
        fx = fn_;
        cx = cn;
        g = gn;
        a = an;
        if step < params.step_tol && cx.amax() <= params.constraint_tol {
            converged = true;
            break;
        }
    }
    let cv = if m == 0 { 0.0 } else { cx.amax() };
    Ok(SqpResult { x, f: fx, constraint_violation: cv, iterations: it, converged, evaluations: evals })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_objective_on_a_circle() {
        // min x + y  s.t.  x² + y² = 2   ->  (−1, −1)
        let f = |x: &DVector<f64>| x[0] + x[1];
        let c = |x: &DVector<f64>| DVector::from_vec(vec![x[0] * x[0] + x[1] * x[1] - 2.0]);
        let r = sqp(&f, &c, &DVector::from_vec(vec![0.5, -1.5]), &SqpParams::default()).unwrap();
        assert!(r.converged, "{r:?}");
        assert!((r.x[0] + 1.0).abs() < 1e-6 && (r.x[1] + 1.0).abs() < 1e-6, "{r:?}");
    }

    #[test]
    fn projection_onto_a_plane() {
        // min |x − (1, 2, 0)|²  s.t.  x0 + x1 + x2 = 1   ->  (1/3, 4/3, −2/3)
        let f = |x: &DVector<f64>| (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + x[2] * x[2];
        let c = |x: &DVector<f64>| DVector::from_vec(vec![x[0] + x[1] + x[2] - 1.0]);
        let r = sqp(&f, &c, &DVector::from_vec(vec![5.0, -3.0, 2.0]), &SqpParams::default()).unwrap();
        let want = [1.0 / 3.0, 4.0 / 3.0, -2.0 / 3.0];
        for (k, w) in want.iter().enumerate() {
            assert!((r.x[k] - w).abs() < 1e-6, "{r:?}");
        }
    }

    #[test]
    fn rosenbrock_on_a_unit_circle() {
        // min (1 − x)² + 100 (y − x²)²  s.t.  x² + y² = 1: the optimum is near (0.7864, 0.6177)
        let f = |x: &DVector<f64>| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let c = |x: &DVector<f64>| DVector::from_vec(vec![x[0] * x[0] + x[1] * x[1] - 1.0]);
        let r =
            sqp(&f, &c, &DVector::from_vec(vec![0.0, 1.0]), &SqpParams { max_iterations: 200, ..Default::default() })
                .unwrap();
        assert!((r.x[0] - 0.7864).abs() < 1e-3 && (r.x[1] - 0.6177).abs() < 1e-3, "{r:?}");
        assert!(r.constraint_violation < 1e-8);
    }
}
