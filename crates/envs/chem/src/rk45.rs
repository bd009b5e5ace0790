//! A hand-written Dormand-Prince 5(4), scipy's `RK45` line for line, on stack arrays: the fast
//! path of the reaction step (thesis §8.5.1, eq. 8.8). The `differential-equations` crate's
//! `dopri5` ([`DormandPrince`](crate::integrator::DormandPrince)) stays as the reference.

use crate::error::{Error, Result};
use crate::integrator::{IntegrationStats, Integrator, OdeSystem, Tolerances, scipy_initial_step};

/// Systems up to this size integrate without touching the heap.
const STACK_SIZE: usize = 16;

/// Dormand-Prince coupling coefficients a_ij (scipy's `RK45.A`, lower triangle). The nodes
/// c_i are not needed: the rate equations are autonomous (eq. 8.8).
const A: [[f64; 5]; 6] = [
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
];

/// Fifth-order weights b_i (scipy's `RK45.B`).
const B: [f64; 6] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0];

/// Error weights e_i = b_i − b̂_i over the six stages and the FSAL stage (scipy's `RK45.E`).
const E: [f64; 7] = [-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0, 17253.0 / 339200.0, -22.0 / 525.0, 1.0 / 40.0];

/// scipy's step-size controller: safety factor, factor clamp, exponent −1/(error order + 1).
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
const ERROR_EXPONENT: f64 = -1.0 / 5.0;

/// scipy's `RK45` (Dormand-Prince 5(4)), hand-written: the fast integrator of the reaction step.
///
/// Thesis §8.5.1 (eq. 8.8) integrates the rate equations with `solve_ivp(method="RK45")`; this
/// is that method with scipy's rules: the initial step of `select_initial_step`, six stages
/// plus the first-same-as-last evaluation f(y_new), the RMS error norm with scale
/// atol + max(|y|, |y_new|)·rtol, step factor 0.9·‖err‖^(−1/5) clamped to [0.2, 10] (no growth
/// right after a rejection), and the last step cut to end exactly at `duration`.
/// Work arrays live on the stack for systems of up to 16 species, so a reaction step does not
/// allocate.
/// The `differential-equations` crate's [`DormandPrince`](crate::integrator::DormandPrince)
/// runs the same method (it re-evaluates f(y_new) once more per step) and is the reference the
/// tests compare against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk45 {
    /// Error tolerances.
    pub tolerances: Tolerances,
    /// Maximum number of step attempts per call before giving up.
    pub max_steps: usize,
}

impl Default for Rk45 {
    fn default() -> Self {
        Rk45 { tolerances: Tolerances::default(), max_steps: 100_000 }
    }
}

/// The integrator's work arrays: the trial state y_new, the stage input and the seven stages.
struct Work<'a> {
    y_new: &'a mut [f64],
    stage: &'a mut [f64],
    k: [&'a mut [f64]; 7],
}

impl Integrator for Rk45 {
    fn integrate(&self, system: &dyn OdeSystem, y: &mut [f64], duration: f64) -> Result<IntegrationStats> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Error::InvalidArgument { what: "integration time", value: duration.to_string() });
        }
        let n = y.len();
        if duration == 0.0 || n == 0 {
            return Ok(IntegrationStats::default());
        }
        let tol = self.tolerances.check()?;
        let mut stack = [0.0f64; 9 * STACK_SIZE];
        let mut heap = Vec::new();
        let buffer: &mut [f64] = if n <= STACK_SIZE {
            &mut stack[..9 * n]
        } else {
            heap.resize(9 * n, 0.0);
            &mut heap
        };
        let mut chunks = buffer.chunks_exact_mut(n);
        let mut next = || chunks.next().unwrap_or_default();
        let y_new = next();
        let stage = next();
        let k = [next(), next(), next(), next(), next(), next(), next()];
        let mut work = Work { y_new, stage, k };
        self.run(system, y, duration, tol, &mut work)
    }
}

impl Rk45 {
    fn run(&self, system: &dyn OdeSystem, y: &mut [f64], duration: f64, tol: Tolerances, work: &mut Work<'_>) -> Result<IntegrationStats> {
        let n = y.len();
        let inv_n = 1.0 / n as f64;
        let Work { y_new, stage, k } = work;
        // As in scipy, f(y0) is evaluated once: `select_initial_step` uses it, and it is the
        // first step's k_0.
        let (h_initial, f0_evals) = scipy_initial_step(system, y, duration, tol, k[0]);
        let mut stats = IntegrationStats { evaluations: f0_evals, ..IntegrationStats::default() };
        let mut t = 0.0f64;
        let mut h_abs = h_initial;
        let mut attempts = 0usize;
        while t < duration {
            let min_step = 10.0 * (next_up(t) - t);
            let mut step_rejected = false;
            loop {
                if h_abs < min_step {
                    return Err(Error::Integration(format!("step size became too small at t = {t}")));
                }
                attempts += 1;
                if attempts > self.max_steps {
                    return Err(Error::Integration(format!("maximum number of steps reached at t = {t}")));
                }
                let mut t_new = t + h_abs;
                if t_new > duration {
                    t_new = duration;
                }
                let h = t_new - t;
                h_abs = h.abs();
                // Stages 1..5: k_s = f(y + h Σ_j a_sj k_j).
                for s in 1..6 {
                    let a = &A[s];
                    for i in 0..n {
                        let mut dy = 0.0;
                        for (j, a_sj) in a.iter().enumerate().take(s) {
                            dy += k[j][i] * a_sj;
                        }
                        stage[i] = y[i] + dy * h;
                    }
                    system.rhs(stage, k[s]);
                }
                for i in 0..n {
                    let mut dy = 0.0;
                    for (j, b_j) in B.iter().enumerate() {
                        dy += k[j][i] * b_j;
                    }
                    y_new[i] = y[i] + h * dy;
                }
                system.rhs(y_new, k[6]);
                stats.evaluations += 6;
                let mut sum = 0.0;
                for i in 0..n {
                    let mut err = 0.0;
                    for (j, e_j) in E.iter().enumerate() {
                        err += k[j][i] * e_j;
                    }
                    let scale = tol.atol + y[i].abs().max(y_new[i].abs()) * tol.rtol;
                    let ratio = err * h / scale;
                    sum += ratio * ratio;
                }
                let error_norm = (sum * inv_n).sqrt();
                if error_norm < 1.0 {
                    let mut factor = if error_norm == 0.0 { MAX_FACTOR } else { MAX_FACTOR.min(SAFETY * error_norm.powf(ERROR_EXPONENT)) };
                    if step_rejected {
                        factor = factor.min(1.0);
                    }
                    h_abs *= factor;
                    stats.accepted += 1;
                    t = t_new;
                    y.copy_from_slice(y_new);
                    // First same as last: f(y_new) is the next step's k_0.
                    let (first, last) = k.split_at_mut(6);
                    first[0].copy_from_slice(last[0]);
                    break;
                }
                h_abs *= MIN_FACTOR.max(SAFETY * error_norm.powf(ERROR_EXPONENT));
                step_rejected = true;
                stats.rejected += 1;
            }
        }
        Ok(stats)
    }
}

/// The next representable f64 above `t` (`np.nextafter(t, inf)` for finite t ≥ 0).
fn next_up(t: f64) -> f64 {
    if t.is_nan() || t == f64::INFINITY {
        return t;
    }
    if t == 0.0 {
        return f64::from_bits(1);
    }
    let bits = t.to_bits();
    f64::from_bits(if t > 0.0 { bits + 1 } else { bits - 1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::DormandPrince;

    /// 2A -> P with rate k[A]^2: [A](t) = A0 / (1 + 2 k A0 t).
    struct SecondOrder {
        k: f64,
    }

    impl OdeSystem for SecondOrder {
        fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
            let rate = self.k * y[0] * y[0];
            dydt[0] = -2.0 * rate;
            dydt[1] = rate;
        }
    }

    /// n independent decays y_i' = -(i+1) y_i with closed form exp(-(i+1) t).
    struct Decays;

    impl OdeSystem for Decays {
        fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
            for (i, (d, v)) in dydt.iter_mut().zip(y).enumerate() {
                *d = -((i + 1) as f64) * v;
            }
        }
    }

    fn check(system: &dyn OdeSystem, y0: &[f64], duration: f64, tol: Tolerances, exact: &[f64], bound: f64) {
        let mut fast = y0.to_vec();
        let fast_stats = Rk45 { tolerances: tol, ..Rk45::default() }.integrate(system, &mut fast, duration).unwrap();
        let mut reference = y0.to_vec();
        let ref_stats = DormandPrince { tolerances: tol, ..DormandPrince::default() }.integrate(system, &mut reference, duration).unwrap();
        for ((f, r), e) in fast.iter().zip(&reference).zip(exact) {
            assert!((f - e).abs() < bound, "rk45 {f} vs exact {e}");
            // Same method, same step sequence: the two implementations differ by rounding only.
            assert!((f - r).abs() <= 1e-12 * r.abs().max(1.0), "rk45 {f} vs ode crate {r}");
        }
        assert_eq!((fast_stats.accepted, fast_stats.rejected), (ref_stats.accepted, ref_stats.rejected));
        // Six evaluations per attempt plus two for the initial step; the crate spends one more
        // per accepted step (it re-evaluates f(y_new)).
        assert_eq!(fast_stats.evaluations, 2 + 6 * (fast_stats.accepted + fast_stats.rejected));
    }

    #[test]
    fn second_order_decay_matches_the_closed_form_and_the_ode_crate() {
        let exact_a = 2.0 / (1.0 + 2.0 * 3.0 * 2.0 * 0.5);
        let exact = [exact_a, (2.0 - exact_a) / 2.0];
        check(&SecondOrder { k: 3.0 }, &[2.0, 0.0], 0.5, Tolerances::default(), &exact, 5e-3);
        check(&SecondOrder { k: 3.0 }, &[2.0, 0.0], 0.5, Tolerances { rtol: 1e-8, atol: 1e-10 }, &exact, 1e-7);
    }

    #[test]
    fn decays_on_the_stack_and_on_the_heap_match_the_closed_form() {
        for n in [3, 16, 20] {
            let exact: Vec<f64> = (0..n).map(|i| (-((i + 1) as f64) * 0.3).exp()).collect();
            check(&Decays, &vec![1.0; n], 0.3, Tolerances { rtol: 1e-9, atol: 1e-12 }, &exact, 1e-8);
        }
    }

    #[test]
    fn rejected_steps_follow_the_reference_controller() {
        // A stiff-ish decay with a large first-step guess forces rejections.
        struct Fast;
        impl OdeSystem for Fast {
            fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
                dydt[0] = -50.0 * y[0];
                dydt[1] = 50.0 * y[0] - y[1];
            }
        }
        let mut y = [1.0, 0.0];
        let stats = Rk45::default().integrate(&Fast, &mut y, 1.0).unwrap();
        let exact_0 = (-50.0f64).exp();
        let exact_1 = 50.0 / 49.0 * ((-1.0f64).exp() - (-50.0f64).exp());
        check(&Fast, &[1.0, 0.0], 1.0, Tolerances::default(), &[exact_0, exact_1], 5e-3);
        assert!(stats.accepted > 5 && stats.rejected > 0, "{stats:?}");
    }

    #[test]
    fn the_last_step_ends_exactly_at_the_duration() {
        // Mass balance A + 2P = 2 holds to rounding whatever the step sequence.
        let mut y = [2.0, 0.0];
        Rk45::default().integrate(&SecondOrder { k: 3.0 }, &mut y, 0.01).unwrap();
        assert!((y[0] + 2.0 * y[1] - 2.0).abs() < 1e-14);
        let exact = 2.0 / (1.0 + 2.0 * 3.0 * 2.0 * 0.01);
        assert!((y[0] - exact).abs() < 1e-5);
    }

    #[test]
    fn bad_inputs_are_errors_and_zero_time_is_a_no_op() {
        let sys = SecondOrder { k: 1.0 };
        let bad = Rk45 { tolerances: Tolerances { rtol: 0.0, atol: 1e-6 }, ..Rk45::default() };
        assert!(bad.integrate(&sys, &mut [1.0, 0.0], 1.0).is_err());
        assert!(Rk45::default().integrate(&sys, &mut [1.0, 0.0], -1.0).is_err());
        let few = Rk45 { max_steps: 2, ..Rk45::default() };
        assert!(few.integrate(&sys, &mut [1.0, 0.0], 100.0).is_err());
        let mut y = [1.0, 0.0];
        assert_eq!(Rk45::default().integrate(&sys, &mut y, 0.0).unwrap(), IntegrationStats::default());
        assert_eq!(y, [1.0, 0.0]);
    }
}
