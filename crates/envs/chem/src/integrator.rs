//! ODE integration behind a small trait: Dormand-Prince 5(4) from the `differential-equations`
//! crate, the RK45 of thesis §8.5.1 (eq. 8.8).

use differential_equations::methods::{DormandPrince as DormandPrinceFamily, ExplicitRungeKutta, Ordinary};
use differential_equations::tolerance::Tolerance;
use differential_equations::ode::{ODE, solve_ode};
use differential_equations::control::ControlFlag;
use differential_equations::interpolate::Interpolation;
use differential_equations::solout::{DefaultSolout, Solout};
use differential_equations::solution::Solution;
use differential_equations::traits::State;

use crate::error::{Error, Result};
use crate::rk45::Rk45;

/// An autonomous system dy/dt = f(y) (thesis eq. 8.8: the rates do not depend on t).
pub trait OdeSystem {
    /// Writes f(y) into `dydt` (same length as `y`).
    fn rhs(&self, y: &[f64], dydt: &mut [f64]);
}

/// Relative and absolute error tolerances of an adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (the original's scipy default is 1e-3).
    pub rtol: f64,
    /// Absolute tolerance in mol/L (the original's scipy default is 1e-6).
    pub atol: f64,
}

impl Default for Tolerances {
    /// scipy `solve_ivp`'s defaults, which the original uses: rtol 1e-3, atol 1e-6.
    fn default() -> Self {
        Tolerances { rtol: 1e-3, atol: 1e-6 }
    }
}

impl Tolerances {
    /// Checks that both tolerances are positive and finite.
    pub fn check(self) -> Result<Tolerances> {
        for (what, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidArgument { what, value: v.to_string() });
            }
        }
        Ok(self)
    }
}

/// Counts of one integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// Integrates an [`OdeSystem`] over `[0, duration]`.
pub trait Integrator: Send + Sync + std::fmt::Debug {
    /// Advances `y` (in place) from t = 0 to t = `duration`.
    fn integrate(&self, system: &dyn OdeSystem, y: &mut [f64], duration: f64) -> Result<IntegrationStats>;
}

/// Dormand-Prince 5(4) with scipy's step-size control, as `scipy.integrate.solve_ivp(method="RK45")`.
///
/// The stepping (tableau, RMS error norm, safety 0.9, factor clamp [0.2, 10], no growth right
/// after a rejection) is the `differential-equations` crate's `dopri5`, which uses the same rules as
/// scipy; the initial step is chosen with scipy's `select_initial_step` (the crate's own
/// estimate uses a max norm), so trajectories agree with the original step for step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince {
    /// Error tolerances.
    pub tolerances: Tolerances,
    /// Maximum number of steps per call before giving up.
    pub max_steps: usize,
}

impl Default for DormandPrince {
    fn default() -> Self {
        DormandPrince { tolerances: Tolerances::default(), max_steps: 100_000 }
    }
}

/// Which implementation of Dormand-Prince 5(4) integrates a reaction step.
///
/// Both run scipy's RK45 rules (same initial step, error norm, controller and tolerances), so
/// their trajectories agree to rounding; the tests assert it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum IntegratorKind {
    /// The hand-written, allocation-free [`Rk45`] (the default; about twice as fast).
    #[default]
    Rk45,
    /// The `differential-equations` crate's `dopri5` through [`DormandPrince`]: the reference.
    OdeCrate,
}

impl IntegratorKind {
    /// Both kinds, fast path first.
    pub const ALL: [IntegratorKind; 2] = [IntegratorKind::Rk45, IntegratorKind::OdeCrate];

    /// The integrator of this kind with `tolerances` (checked) and the default step limit.
    pub fn build(self, tolerances: Tolerances) -> Result<std::sync::Arc<dyn Integrator>> {
        let tolerances = tolerances.check()?;
        Ok(match self {
            IntegratorKind::Rk45 => std::sync::Arc::new(Rk45 { tolerances, ..Rk45::default() }),
            IntegratorKind::OdeCrate => std::sync::Arc::new(DormandPrince { tolerances, ..DormandPrince::default() }),
        })
    }

    /// Short name: `rk45` or `ode-crate`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Rk45 => "rk45",
            IntegratorKind::OdeCrate => "ode-crate",
        }
    }
}

struct Adapter<'a>(&'a dyn OdeSystem);

impl ODE<f64, Vec<f64>> for Adapter<'_> {
    fn diff(&self, _t: f64, y: &Vec<f64>, dydt: &mut Vec<f64>) {
        self.0.rhs(y, dydt);
    }
}

fn rms(values: impl Iterator<Item = f64>, n: usize) -> f64 {
    (values.map(|v| v * v).sum::<f64>() / n as f64).sqrt()
}

/// scipy's `select_initial_step` for an explicit method whose error estimator has order 4.
///
/// Writes f(y0) into `f0` (length of `y0`) and returns the step and the number of right-hand
/// side evaluations (2).
pub(crate) fn scipy_initial_step(system: &dyn OdeSystem, y0: &[f64], duration: f64, tol: Tolerances, f0: &mut [f64]) -> (f64, usize) {
    let n = y0.len();
    let mut buffer = [0.0f64; 3 * PADDED];
    let mut heap = Vec::new();
    let work: &mut [f64] = if n <= PADDED {
        &mut buffer[..3 * n]
    } else {
        heap.resize(3 * n, 0.0);
        &mut heap
    };
    let (scale, rest) = work.split_at_mut(n);
    let (y1, f1) = rest.split_at_mut(n);
    system.rhs(y0, f0);
    for (s, y) in scale.iter_mut().zip(y0) {
        *s = tol.atol + y.abs() * tol.rtol;
    }
    let d0 = rms(y0.iter().zip(scale.iter()).map(|(y, s)| y / s), n);
    let d1 = rms(f0.iter().zip(scale.iter()).map(|(f, s)| f / s), n);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
    h0 = h0.min(duration);
    for ((v, y), f) in y1.iter_mut().zip(y0).zip(f0.iter()) {
        *v = y + h0 * f;
    }
    system.rhs(y1, f1);
    let d2 = rms(f1.iter().zip(f0.iter()).zip(scale.iter()).map(|((a, b), s)| (a - b) / s), n) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(1.0 / 5.0) };
    ((100.0 * h0).min(h1).min(duration), 2)
}

/// Keeps only the state at the end of the interval (the original takes `.y[:, -1]`).
struct FinalState {
    t_end: f64,
}

impl<Y: State<f64>> Solout<f64, Y> for FinalState {
    fn solout<I>(&mut self, t_curr: f64, _t_prev: f64, y_curr: &Y, _y_prev: &Y, _interpolator: &mut I, solution: &mut Solution<f64, Y>) -> ControlFlag<f64, Y>
    where
        I: Interpolation<f64, Y> + ?Sized,
    {
        if (self.t_end - t_curr).abs() <= 10.0 * f64::EPSILON * self.t_end.abs().max(1.0) {
            solution.push(t_curr, y_curr.clone());
        }
        ControlFlag::Continue
    }
}

/// Systems up to this size integrate on a fixed-size stack array.
const PADDED: usize = 16;

type PaddedMethod = ExplicitRungeKutta<Ordinary, DormandPrinceFamily, f64, [f64; PADDED], 5, 7, 7>;

/// The method object is large (tableau and stage arrays); it is built once and copied per call.
fn padded_template() -> &'static PaddedMethod {
    static TEMPLATE: std::sync::OnceLock<PaddedMethod> = std::sync::OnceLock::new();
    TEMPLATE.get_or_init(ExplicitRungeKutta::dopri5)
}

struct Padded<'a> {
    system: &'a dyn OdeSystem,
    n: usize,
}

impl ODE<f64, [f64; PADDED]> for Padded<'_> {
    fn diff(&self, _t: f64, y: &[f64; PADDED], dydt: &mut [f64; PADDED]) {
        self.system.rhs(&y[..self.n], &mut dydt[..self.n]);
        dydt[self.n..].iter_mut().for_each(|d| *d = 0.0);
    }
}

fn describe_vec(err: &differential_equations::error::Error<f64, Vec<f64>>) -> String {
    use differential_equations::error::Error as E;
    match err {
        E::BadInput { msg } => format!("bad input: {msg}"),
        E::MaxSteps { t, .. } => format!("maximum number of steps reached at t = {t}"),
        E::StepSize { t, .. } => format!("step size became too small at t = {t}"),
        E::Stiffness { t, .. } => format!("stiffness detected at t = {t}"),
        _ => "integration failed".to_owned(),
    }
}

fn describe(err: &differential_equations::error::Error<f64, [f64; PADDED]>) -> String {
    use differential_equations::error::Error as E;
    match err {
        E::BadInput { msg } => format!("bad input: {msg}"),
        E::MaxSteps { t, .. } => format!("maximum number of steps reached at t = {t}"),
        E::StepSize { t, .. } => format!("step size became too small at t = {t}"),
        E::Stiffness { t, .. } => format!("stiffness detected at t = {t}"),
        _ => "integration failed".to_owned(),
    }
}

impl Integrator for DormandPrince {
    fn integrate(&self, system: &dyn OdeSystem, y: &mut [f64], duration: f64) -> Result<IntegrationStats> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Error::InvalidArgument { what: "integration time", value: duration.to_string() });
        }
        if duration == 0.0 || y.is_empty() {
            return Ok(IntegrationStats::default());
        }
        let tol = self.tolerances.check()?;
        let n = y.len();
        let mut f0 = vec![0.0; n];
        let (h0, _) = scipy_initial_step(system, y, duration, tol, &mut f0);
        if n <= PADDED {
            // Small systems run on a stack array (no allocation per stage). The zero padding
            // adds nothing to the error sum, and tolerances scaled by sqrt(n / 16) keep the RMS
            // norm that of the n real components.
            let scale = (n as f64 / PADDED as f64).sqrt();
            let mut method = padded_template().clone();
            method.rtol = Tolerance::Scalar(tol.rtol * scale);
            method.atol = Tolerance::Scalar(tol.atol * scale);
            method.h0 = h0;
            method.max_steps = self.max_steps;
            let mut y0 = [0.0; PADDED];
            y0[..n].copy_from_slice(y);
            let adapter = Padded { system, n };
            let mut solout = FinalState { t_end: duration };
            let solution = solve_ode(&mut method, &adapter, 0.0, duration, &y0, &mut solout).map_err(|e| Error::Integration(describe(&e)))?;
            let last = solution.y.last().ok_or_else(|| Error::Integration("the solver returned no state".into()))?;
            y.copy_from_slice(&last[..n]);
            return Ok(IntegrationStats { accepted: solution.steps.accepted, rejected: solution.steps.rejected, evaluations: solution.evals.function });
        }
        let mut method = ExplicitRungeKutta::dopri5().rtol(tol.rtol).atol(tol.atol).h0(h0).max_steps(self.max_steps);
        let mut solout = DefaultSolout::new();
        let y0 = y.to_vec();
        let adapter = Adapter(system);
        let solution = solve_ode(&mut method, &adapter, 0.0, duration, &y0, &mut solout).map_err(|e| Error::Integration(describe_vec(&e)))?;
        let last = solution.y.last().ok_or_else(|| Error::Integration("the solver returned no state".into()))?;
        y.copy_from_slice(last);
        Ok(IntegrationStats {
            accepted: solution.steps.accepted,
            rejected: solution.steps.rejected,
            evaluations: solution.evals.function,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Harmonic oscillator: exact solution cos/sin.
    struct Oscillator;

    impl OdeSystem for Oscillator {
        fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
            dydt[0] = y[1];
            dydt[1] = -y[0];
        }
    }

    fn check_second_order(tol: Tolerances, bound: f64) {
        let mut y = vec![2.0, 0.0];
        let sys = SecondOrder { k: 3.0 };
        let integrator = DormandPrince { tolerances: tol, ..DormandPrince::default() };
        let stats = integrator.integrate(&sys, &mut y, 0.5).unwrap();
        let exact = 2.0 / (1.0 + 2.0 * 3.0 * 2.0 * 0.5);
        assert!((y[0] - exact).abs() < bound, "{} vs {exact}", y[0]);
        // Mass balance of the closed form: A + 2P is invariant.
        assert!((y[0] + 2.0 * y[1] - 2.0).abs() < 1e-12);
        assert!(stats.accepted > 0);
    }

    #[test]
    fn second_order_decay_matches_closed_form_at_each_tolerance() {
        check_second_order(Tolerances::default(), 5e-3);
        check_second_order(Tolerances { rtol: 1e-8, atol: 1e-10 }, 1e-7);
    }

    #[test]
    fn oscillator_over_a_period_returns_to_start() {
        let mut y = vec![1.0, 0.0];
        let integrator = DormandPrince { tolerances: Tolerances { rtol: 1e-10, atol: 1e-12 }, ..DormandPrince::default() };
        integrator.integrate(&Oscillator, &mut y, 2.0 * std::f64::consts::PI).unwrap();
        assert!((y[0] - 1.0).abs() < 1e-8 && y[1].abs() < 1e-8, "{y:?}");
    }

    #[test]
    fn tighter_tolerance_takes_more_steps() {
        let sys = SecondOrder { k: 3.0 };
        let loose = DormandPrince::default().integrate(&sys, &mut [2.0, 0.0], 0.5).unwrap();
        let tight = DormandPrince { tolerances: Tolerances { rtol: 1e-9, atol: 1e-12 }, ..DormandPrince::default() }
            .integrate(&sys, &mut [2.0, 0.0], 0.5)
            .unwrap();
        assert!(tight.accepted > loose.accepted);
    }

    /// 20 independent decays y_i' = -(i+1) y_i: exercises the heap-allocated path (> 16 species).
    struct ManyDecays;

    impl OdeSystem for ManyDecays {
        fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
            for (i, (d, v)) in dydt.iter_mut().zip(y).enumerate() {
                *d = -((i + 1) as f64) * v;
            }
        }
    }

    #[test]
    fn large_systems_match_the_closed_form() {
        let mut y = vec![1.0; 20];
        let integrator = DormandPrince { tolerances: Tolerances { rtol: 1e-9, atol: 1e-12 }, ..DormandPrince::default() };
        integrator.integrate(&ManyDecays, &mut y, 0.3).unwrap();
        for (i, v) in y.iter().enumerate() {
            assert!((v - (-((i + 1) as f64) * 0.3).exp()).abs() < 1e-8, "{i}: {v}");
        }
    }

    #[test]
    fn padding_does_not_change_the_step_sequence() {
        // The padded (n <= 16) and heap paths run the same steps for the same system.
        let sys = SecondOrder { k: 3.0 };
        let padded = DormandPrince::default().integrate(&sys, &mut [2.0, 0.0], 0.5).unwrap();
        struct Wide(SecondOrder);
        impl OdeSystem for Wide {
            fn rhs(&self, y: &[f64], dydt: &mut [f64]) {
                self.0.rhs(&y[..2], &mut dydt[..2]);
                // 18 copies of the same two equations, so the RMS norm is unchanged.
                for c in 1..10 {
                    let (a, b) = (y[2 * c], y[2 * c + 1]);
                    let rate = self.0.k * a * a;
                    dydt[2 * c] = -2.0 * rate;
                    dydt[2 * c + 1] = rate;
                    let _ = b;
                }
            }
        }
        let mut wide = [2.0, 0.0].repeat(10);
        let heap = DormandPrince::default().integrate(&Wide(SecondOrder { k: 3.0 }), &mut wide, 0.5).unwrap();
        assert_eq!(padded.accepted, heap.accepted);
        assert_eq!(padded.rejected, heap.rejected);
    }

    #[test]
    fn bad_tolerance_and_time_are_errors() {
        let sys = SecondOrder { k: 1.0 };
        let bad = DormandPrince { tolerances: Tolerances { rtol: -1.0, atol: 1e-6 }, ..DormandPrince::default() };
        assert!(bad.integrate(&sys, &mut [1.0, 0.0], 1.0).is_err());
        assert!(DormandPrince::default().integrate(&sys, &mut [1.0, 0.0], f64::NAN).is_err());
    }
}
