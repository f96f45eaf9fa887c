//! Classic fixed-step fourth-order Runge–Kutta, generic over the model.
//!
//! The model writes its derivative into a caller-provided buffer; all stage
//! buffers live in [`Rk4`] and are allocated once, so a step never allocates.

/// An ODE ẏ = f(t, w, y) driven by an input `w` (the command).
pub trait OdeSystem {
    /// Writes f(t, w, y) into `dy` (both as long as the state the integrator holds).
    fn deriv(&mut self, t: f64, input: &[f64], y: &[f64], dy: &mut [f64]);
}

/// Stage buffers of one RK4 integrator.
#[derive(Clone, Debug)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// Buffers for a state of length `dim`.
    pub fn new(dim: usize) -> Self {
        Rk4 {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// Advances `y` from time `t` by one step `h`. `inputs` are the input at
    /// the start, the middle and the end of the step (equal for a zero-order
    /// hold).
    #[inline]
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        inputs: [&[f64]; 3],
    ) {
        let n = y.len();
        let (k1, k2, k3, k4, tmp) = (
            &mut self.k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
            &mut self.tmp[..n],
        );
        let half = 0.5 * h;
        sys.deriv(t, inputs[0], y, k1);
        for i in 0..n {
            tmp[i] = y[i] + half * k1[i];
        }
        sys.deriv(t + half, inputs[1], tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + half * k2[i];
        }
        sys.deriv(t + half, inputs[1], tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + h * k3[i];
        }
        sys.deriv(t + h, inputs[2], tmp, k4);
        let sixth = h / 6.0;
        for i in 0..n {
            y[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// ẏ = λ y + w: exact solution known, so the order can be measured.
    struct Linear {
        lambda: f64,
    }
    impl OdeSystem for Linear {
        fn deriv(&mut self, _t: f64, input: &[f64], y: &[f64], dy: &mut [f64]) {
            dy[0] = self.lambda * y[0] + input[0];
        }
    }

    fn error_at_one(h: f64) -> f64 {
        let mut sys = Linear { lambda: -2.0 };
        let mut rk = Rk4::new(1);
        let mut y = [1.0];
        let steps = (1.0 / h).round() as usize;
        let zero = [0.0];
        for _ in 0..steps {
            rk.step(&mut sys, 0.0, &mut y, h, [&zero, &zero, &zero]);
        }
        (y[0] - (-2.0f64).exp()).abs()
    }

    #[test]
    fn fourth_order_convergence() {
        let ratio = error_at_one(0.1) / error_at_one(0.05);
        // RK4: error ∝ h⁴, so halving h divides it by ≈ 16.
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn constant_input_steady_state() {
        let mut sys = Linear { lambda: -1.0 };
        let mut rk = Rk4::new(1);
        let mut y = [0.0];
        let w = [3.0];
        for _ in 0..4000 {
            // 40 s: e^-40 is below round-off, so y has reached its steady state.
            rk.step(&mut sys, 0.0, &mut y, 0.01, [&w, &w, &w]);
        }
        assert_relative_eq!(y[0], 3.0, epsilon = 1e-9);
    }
}
