//! Exact POMDP dynamic programming over alpha-vectors: finite horizon (thesis eq. (2.47)) and
//! discounted value iteration (thesis eq. (2.52)) with the stopping rule and bound of eqs.
//! (2.53)-(2.54).
//!
//! One backup maps the alpha-vectors of `V_{t+1}` to those of `V_t` by incremental pruning
//! (Cassandra, Littman and Zhang 1997): for each action `a` and observation `o` the back-projected
//! set `Γ^{a,o} = {γ Σ_s' P(s, s'|a) B(s', o|a) α(s')}` is pruned, the cross-sum over observations is
//! built one observation at a time and pruned after each step, `r(a)` is added, and the union over
//! actions is pruned once more. Every prune is exact (Lark's filter with witness linear programs,
//! see [`crate::pomdp::prune`]), so the result is the parsimonious set of the exact `V_t`.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pomdp::alpha::{AlphaPolicy, AlphaSet, AlphaVector, prune};
use crate::pomdp::model::{DiscountedPomdp, FiniteHorizonPomdp, PomdpStage};

/// Options of the exact solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactConfig {
    /// Largest number of alpha-vectors any intermediate set may hold before the solve gives up
    /// (exact POMDP DP is exponential in the worst case; use point-based value iteration then).
    pub max_vectors: usize,
}

/// Options of discounted value iteration (exact or point-based).
#[derive(Debug, Clone, PartialEq)]
pub struct ValueIterationConfig {
    /// Stop once `sup_ρ |V_n(ρ) − V_{n−1}(ρ)| ≤ epsilon` (thesis eq. (2.53)); must be positive.
    pub epsilon: f64,
    /// Give up (unconverged) after this many backups.
    pub max_iterations: usize,
    /// Largest alpha-vector set allowed during an exact backup.
    pub max_vectors: usize,
}

/// What the `bound` of a [`DiscountedSolution`] certifies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BoundKind {
    /// `sup_ρ |V_n(ρ) − V*(ρ)| ≤ bound = ε γ / (1 − γ)` over the whole simplex, thesis eq. (2.54).
    SupNorm,
    /// `0 ≤ V*(ρ_0) − V_n(ρ_0) ≤ bound` at the initial belief: the gap between the point-based lower
    /// bound and the QMDP upper bound.
    InitialBeliefGap,
    /// `max_s |V_n^MDP(s) − V^MDP(s)| ≤ bound` for the underlying MDP's values (QMDP); the QMDP
    /// value is an upper bound on the POMDP value, not an approximation with this error.
    QmdpMdpValues,
}

/// The result of a finite-horizon solve: `V_t` for `t = 0..T−1` and the terminal reward.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonSolution {
    /// `V_t` as alpha-vectors, index `t`.
    pub value_functions: Vec<AlphaSet>,
    /// `r_T`, the value at `t = T` (thesis: `V_T(ρ) = r_T^T ρ`).
    pub terminal_reward: Vec<f64>,
}

impl FiniteHorizonSolution {
    /// `V_t(ρ)` for `t ≤ T`.
    #[must_use]
    pub fn value(&self, t: usize, belief: &[f64]) -> f64 {
        match self.value_functions.get(t) {
            Some(v) => v.value(belief),
            None => crate::pomdp::belief::dot(&self.terminal_reward, belief),
        }
    }

    /// The time-dependent belief policy `π_t*` of thesis eq. (2.47).
    pub fn policy(&self) -> Result<AlphaPolicy> {
        AlphaPolicy::new(self.value_functions.clone())
    }
}

/// The result of discounted value iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscountedSolution {
    /// `V_n` as alpha-vectors.
    pub value_function: AlphaSet,
    /// Number of backups `n`.
    pub iterations: usize,
    /// The last change: `sup_ρ |V_n − V_{n−1}|` for exact value iteration, the largest change over
    /// the belief set for point-based value iteration.
    pub residual: f64,
    /// The error bound, see `bound_kind`.
    pub bound: f64,
    /// What `bound` certifies.
    pub bound_kind: BoundKind,
    /// Whether the stopping rule was met before `max_iterations`.
    pub converged: bool,
}

impl DiscountedSolution {
    /// The stationary policy `π*(ρ)` of thesis eq. (2.51).
    pub fn policy(&self) -> Result<AlphaPolicy> {
        AlphaPolicy::new(vec![self.value_function.clone()])
    }
}

/// Exact finite-horizon POMDP dynamic programming, thesis eq. (2.47).
///
/// `progress(done, total)` is called after each epoch.
pub fn solve_finite_horizon(
    model: &FiniteHorizonPomdp,
    config: &ExactConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<FiniteHorizonSolution> {
    let horizon = model.horizon();
    let mut next = vec![AlphaVector { action: 0, values: model.terminal_reward().to_vec() }];
    let mut value_functions = Vec::with_capacity(horizon);
    for (done, t) in (0..horizon).rev().enumerate() {
        let current = exact_backup(model.stage(t), &next, 1.0, config.max_vectors)?;
        value_functions.push(AlphaSet::new(current.clone())?);
        next = current;
        progress(done + 1, horizon);
    }
    value_functions.reverse();
    Ok(FiniteHorizonSolution { value_functions, terminal_reward: model.terminal_reward().to_vec() })
}

/// Exact discounted POMDP value iteration from `V_0 = 0`, thesis eq. (2.52).
///
/// Stops when `sup_ρ |V_n − V_{n−1}| ≤ epsilon` (computed exactly with witness programs), and then
/// `sup_ρ |V_n − V*| ≤ ε γ / (1 − γ)` (thesis eqs. (2.53)-(2.54)); the bound uses the measured
/// residual, which is at most ε. `progress(n, max_iterations)` is called after each backup.
pub fn solve_discounted_exact(
    model: &DiscountedPomdp,
    config: &ValueIterationConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<DiscountedSolution> {
    check_vi_config(config)?;
    let gamma = model.discount();
    let mut current = AlphaSet::new(vec![AlphaVector { action: 0, values: vec![0.0; model.n_states()] }])?;
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < config.max_iterations {
        let next = AlphaSet::new(exact_backup(model.stage(), current.vectors(), gamma, config.max_vectors)?)?;
        residual = next.sup_distance(&current)?;
        current = next;
        iterations += 1;
        progress(iterations, config.max_iterations);
        if residual <= config.epsilon {
            break;
        }
    }
    Ok(DiscountedSolution {
        value_function: current,
        iterations,
        residual,
        bound: residual * gamma / (1.0 - gamma),
        bound_kind: BoundKind::SupNorm,
        converged: residual <= config.epsilon,
    })
}

pub(crate) fn check_vi_config(config: &ValueIterationConfig) -> Result<()> {
    if !(config.epsilon > 0.0 && config.epsilon.is_finite()) {
        return Err(Error::PomdpSolver(format!("epsilon {} must be positive and finite", config.epsilon)));
    }
    if config.max_iterations == 0 {
        return Err(Error::PomdpSolver("max_iterations must be at least 1".into()));
    }
    Ok(())
}

/// One exact backup `Γ_t = prune(∪_a [r(a) + ⊕_o Γ^{a,o}])` with discount `gamma` (1 for finite
/// horizons), by incremental pruning.
pub(crate) fn exact_backup(
    stage: &PomdpStage,
    next: &[AlphaVector],
    gamma: f64,
    max_vectors: usize,
) -> Result<Vec<AlphaVector>> {
    let per_action: Vec<Result<Vec<AlphaVector>>> =
        (0..stage.n_actions()).into_par_iter().map(|a| action_backup(stage, next, gamma, a, max_vectors)).collect();
    let mut union = Vec::new();
    for part in per_action {
        union.extend(part?);
    }
    prune(union)
}

fn action_backup(
    stage: &PomdpStage,
    next: &[AlphaVector],
    gamma: f64,
    action: usize,
    max_vectors: usize,
) -> Result<Vec<AlphaVector>> {
    let n_states = stage.n_states();
    let mut acc: Option<Vec<AlphaVector>> = None;
    for o in 0..stage.n_observations() {
        let projected: Vec<AlphaVector> = next
            .iter()
            .map(|alpha| {
                let mut values = vec![0.0; n_states];
                stage.back_project(action, o, &alpha.values, &mut values);
                values.iter_mut().for_each(|v| *v *= gamma);
                AlphaVector { action, values }
            })
            .collect();
        let projected = prune(projected)?;
        acc = Some(match acc {
            None => projected,
            Some(prev) => {
                let size = prev.len() * projected.len();
                if size > max_vectors {
                    return Err(Error::PomdpSolver(format!(
                        "exact backup needs a cross-sum of {size} alpha-vectors, more than max_vectors {max_vectors}; use point-based value iteration"
                    )));
                }
                let mut sum = Vec::with_capacity(size);
                for p in &prev {
                    for q in &projected {
                        sum.push(AlphaVector {
                            action,
                            values: p.values.iter().zip(&q.values).map(|(x, y)| x + y).collect(),
                        });
                    }
                }
                prune(sum)?
            }
        });
    }
    let reward = stage.reward(action);
    let mut out = acc.unwrap_or_default();
    for v in &mut out {
        v.values.iter_mut().zip(reward).for_each(|(x, r)| *x += r);
    }
    Ok(out)
}
