//! Damped Newton for small fixed-size systems: forward-difference Jacobian,
//! kept (frozen) between solves and refreshed only when convergence slows;
//! step limiting, box bounds and backtracking. Allocation-free: everything
//! lives in fixed-size arrays.

/// Tuning of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when max |residual| ≤ tol.
    pub tol: f64,
    /// Iterations (Jacobian solves) allowed.
    pub max_iter: usize,
    /// Largest change of any unknown per iteration (step limiting).
    pub max_step: f64,
    /// Relative forward-difference step of the Jacobian.
    pub fd_step: f64,
    /// Refresh the Jacobian when one iteration reduces the residual by less
    /// than this factor.
    pub refresh_ratio: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            tol: 1e-10,
            max_iter: 30,
            max_step: 0.1,
            fd_step: 1e-7,
            refresh_ratio: 0.02,
        }
    }
}

/// Why a solve stopped without converging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonFailure {
    pub iterations: usize,
    /// max |residual| at the last accepted point (NaN if never evaluated).
    pub residual: f64,
}

/// LU factors with partial pivoting of an N×N matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lu<const N: usize> {
    a: [[f64; N]; N],
    pivot: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factors `a`; None if singular.
    fn factor(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut pivot = [0; N];
        for k in 0..N {
            let mut p = k;
            for i in k + 1..N {
                if a[i][k].abs() > a[p][k].abs() {
                    p = i;
                }
            }
            if a[p][k].is_nan() || a[p][k].abs() <= 1e-300 {
                return None;
            }
            a.swap(k, p);
            pivot[k] = p;
            for i in k + 1..N {
                let f = a[i][k] / a[k][k];
                a[i][k] = f;
                for j in k + 1..N {
                    a[i][j] -= f * a[k][j];
                }
            }
        }
        Some(Lu { a, pivot })
    }

    /// Solves A x = b in place.
    fn solve(&self, b: &mut [f64; N]) {
        for k in 0..N {
            b.swap(k, self.pivot[k]);
        }
        for i in 0..N {
            for j in 0..i {
                b[i] -= self.a[i][j] * b[j];
            }
        }
        for i in (0..N).rev() {
            for j in i + 1..N {
                b[i] -= self.a[i][j] * b[j];
            }
            b[i] /= self.a[i][i];
        }
    }
}

/// max |r_i|, NaN-propagating.
#[inline]
pub fn max_abs<const N: usize>(r: &[f64; N]) -> f64 {
    let mut m = 0.0f64;
    for v in r {
        if !v.is_finite() {
            return f64::NAN;
        }
        m = m.max(v.abs());
    }
    m
}

/// A Newton solver for N unknowns that remembers its Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Newton<const N: usize> {
    pub options: NewtonOptions,
    pub lower: [f64; N],
    pub upper: [f64; N],
    lu: Option<Lu<N>>,
    /// Iterations of the last solve.
    pub last_iterations: usize,
    /// Residual evaluations of the last solve (Jacobian columns included).
    pub last_evaluations: usize,
    /// Jacobian refreshes since construction.
    pub refreshes: u64,
}

impl<const N: usize> Newton<N> {
    pub fn new(options: NewtonOptions, lower: [f64; N], upper: [f64; N]) -> Self {
        Newton {
            options,
            lower,
            upper,
            lu: None,
            last_iterations: 0,
            last_evaluations: 0,
            refreshes: 0,
        }
    }

    /// Solves J x = b with the frozen Jacobian, in place; false if none.
    pub fn solve_linear(&self, b: &mut [f64; N]) -> bool {
        match &self.lu {
            Some(lu) => {
                lu.solve(b);
                true
            }
            None => false,
        }
    }

    /// Whether a frozen Jacobian is at hand.
    pub fn has_jacobian(&self) -> bool {
        self.lu.is_some()
    }

    /// Forgets the frozen Jacobian (e.g. after the operating point jumped).
    pub fn reset_jacobian(&mut self) {
        self.lu = None;
    }

    fn clamp(&self, v: &mut [f64; N]) {
        for i in 0..N {
            v[i] = v[i].clamp(self.lower[i], self.upper[i]);
        }
    }

    /// Forward-difference Jacobian at v (residual r0 already known).
    fn refresh<F>(&mut self, f: &mut F, v: &[f64; N], r0: &[f64; N]) -> bool
    where
        F: FnMut(&[f64; N], &mut [f64; N]) -> bool,
    {
        let mut jac = [[0.0; N]; N];
        let mut r = [0.0; N];
        // Last unknown first: a residual whose late unknowns enter only its
        // late stages (the gas path's) can then recompute only those for
        // each column; the columns are independent, so the order does not
        // change the Jacobian.
        for j in (0..N).rev() {
            let mut h = self.options.fd_step * v[j].abs().max(1.0);
            if v[j] + h > self.upper[j] {
                h = -h;
            }
            let mut vp = *v;
            vp[j] += h;
            self.last_evaluations += 1;
            if !f(&vp, &mut r) {
                return false;
            }
            for i in 0..N {
                jac[i][j] = (r[i] - r0[i]) / h;
            }
        }
        self.refreshes += 1;
        self.lu = Lu::factor(jac);
        self.lu.is_some()
    }

    /// Solves f(v) = 0 from the warm start in `v`, which holds the answer on
    /// success (and the last accepted point on failure). `f` returns false
    /// outside its domain. The residual at the answer is left in `r`.
    pub fn solve<F>(
        &mut self,
        mut f: F,
        v: &mut [f64; N],
        r: &mut [f64; N],
    ) -> Result<usize, NewtonFailure>
    where
        F: FnMut(&[f64; N], &mut [f64; N]) -> bool,
    {
        self.last_iterations = 0;
        self.last_evaluations = 1;
        self.clamp(v);
        let fail = |it, res| NewtonFailure {
            iterations: it,
            residual: res,
        };
        if !f(v, r) {
            return Err(fail(0, f64::NAN));
        }
        let mut norm = max_abs(r);
        let mut fresh = false;
        for it in 1..=self.options.max_iter {
            if norm <= self.options.tol {
                return Ok(it - 1);
            }
            if self.lu.is_none() {
                if !self.refresh(&mut f, v, r) {
                    return Err(fail(it - 1, norm));
                }
                fresh = true;
            }
            self.last_iterations = it;
            match self.damped_step(&mut f, v, r, norm) {
                Some(new_norm) => {
                    if new_norm > self.options.refresh_ratio * norm {
                        self.lu = None;
                    }
                    norm = new_norm;
                    fresh = false;
                }
                None if fresh => return Err(fail(it, norm)),
                None => {
                    self.lu = None;
                }
            }
        }
        if norm <= self.options.tol {
            Ok(self.options.max_iter)
        } else {
            Err(fail(self.options.max_iter, norm))
        }
    }

    /// One Newton step, limited and backtracked; the new max |residual| if
    /// it decreased.
    fn damped_step<F>(
        &mut self,
        f: &mut F,
        v: &mut [f64; N],
        r: &mut [f64; N],
        norm: f64,
    ) -> Option<f64>
    where
        F: FnMut(&[f64; N], &mut [f64; N]) -> bool,
    {
        let lu = self.lu.as_ref()?;
        let mut dv = *r;
        lu.solve(&mut dv);
        let largest = max_abs(&dv);
        if !largest.is_finite() {
            return None;
        }
        let mut lambda = if largest > self.options.max_step {
            self.options.max_step / largest
        } else {
            1.0
        };
        let mut trial_r = [0.0; N];
        for _ in 0..10 {
            let mut trial = *v;
            for i in 0..N {
                trial[i] -= lambda * dv[i];
            }
            self.clamp(&mut trial);
            self.last_evaluations += 1;
            if f(&trial, &mut trial_r) {
                let new_norm = max_abs(&trial_r);
                if new_norm < norm {
                    *v = trial;
                    *r = trial_r;
                    return Some(new_norm);
                }
            }
            lambda *= 0.5;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_nonlinear_pair_and_reuses_the_jacobian() {
        let mut newton = Newton::<2>::new(NewtonOptions::default(), [-10.0; 2], [10.0; 2]);
        let f = |c: f64| {
            move |v: &[f64; 2], r: &mut [f64; 2]| {
                r[0] = v[0] * v[0] + v[1] - c;
                r[1] = v[0] - v[1].exp() + 1.0;
                true
            }
        };
        let (mut v, mut r) = ([1.0, 0.5], [0.0; 2]);
        newton.solve(f(3.0), &mut v, &mut r).unwrap();
        assert!(max_abs(&r) <= 1e-10);
        let refreshes = newton.refreshes;
        newton.solve(f(3.0001), &mut v, &mut r).unwrap();
        assert!(max_abs(&r) <= 1e-10);
        assert_eq!(
            newton.refreshes, refreshes,
            "a nearby solve should keep the Jacobian"
        );
    }

    #[test]
    fn reports_failure_outside_the_domain() {
        let mut newton = Newton::<1>::new(NewtonOptions::default(), [-1.0], [1.0]);
        let (mut v, mut r) = ([0.5], [0.0]);
        let err = newton
            .solve(
                |v, r| {
                    r[0] = v[0] * v[0] + 1.0;
                    true
                },
                &mut v,
                &mut r,
            )
            .unwrap_err();
        assert!(err.residual >= 1.0);
    }
}
