//! The other sweep solvers of [`PackedMdp`]: value iteration on an `f32` copy of the model with
//! an exact finish, Gauss-Seidel value iteration, and modified policy iteration.
//!
//! All three stop by the rule of [`StoppingRule`] applied to an exact Jacobi sweep
//! `V' = T V` of the full-precision model (thesis eq. (2.19)), so that what they report holds for
//! the model as given: for any `V`, `max_s |T V(s) - V*(s)| <= γ/(1-γ) · max_s |T V(s) - V(s)|`
//! (the argument of thesis eq. (2.21), which uses only that `T` is a γ-contraction), and the
//! greedy policy of `T V` is ε-optimal once `span(T V - V) < ε(1-γ)/γ` (Puterman 1994,
//! Theorem 6.6.6, MacQueen's bounds). None of them needs the iterate `V` to come from plain value
//! iteration; each uses a cheaper way to reach a `V` that passes the test.

use rayon::prelude::*;

use super::{PackedMdp, STATES_PER_TASK, StoppingRule, SweepConfig, SweepDelta, SweepSolution};
use crate::error::{Error, Result};

/// An `f32` copy of a [`PackedMdp`] for [`PackedMdp::value_iteration_compact`]: 8 instead of 12
/// bytes per stored transition, same row layout.
#[derive(Debug, Clone, PartialEq)]
pub struct CompactModel {
    model: PackedMdp<f32>,
}

/// Which copy of the values the `f32` sweeps of [`PackedMdp::value_iteration_compact`] read for
/// the successor states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GatherPrecision {
    /// The `f64` values themselves.
    F64,
    /// An `f32` copy (rounded once per sweep): half the bytes of the random reads, so the
    /// vector stays in the per-core L2 cache for twice as many states.
    F32,
}

impl CompactModel {
    /// Rounds the probabilities of `exact` to `f32` (see [`PackedMdp::to_f32`]).
    #[must_use]
    pub fn new(exact: &PackedMdp<f64>) -> Self {
        CompactModel { model: exact.to_f32() }
    }

    /// The `f32` model.
    #[must_use]
    pub fn model(&self) -> &PackedMdp<f32> {
        &self.model
    }
}

impl PackedMdp<f64> {
    /// Value iteration from `V_0 = 0` whose sweeps run on the `f32` copy `compact` until the
    /// stopping rule is met or predicted to be met at the next sweep (its measure shrinking by
    /// the same factor as at the last one), or stops shrinking; then exact sweeps on this model
    /// until an exact sweep meets the rule.
    ///
    /// The returned values, change, bound and greedy policy are therefore those of an exact sweep
    /// `V_n = T V_{n-1}` of this model, and every guarantee of [`PackedMdp::value_iteration`]
    /// holds for them (see the module doc); only `V_{n-1}` carries the `f32` rounding, and the
    /// greedy policy may differ from plain value iteration's after the same number of sweeps in
    /// states whose best two actions are within that rounding. `compact_sweeps` counts the
    /// `f32` sweeps.
    ///
    /// Deviation: not in the thesis; an option for models whose sweep is limited by memory
    /// traffic. With [`GatherPrecision::F32`] the `f32` sweeps also read an `f32` copy of the
    /// values (sums are still accumulated in `f64`).
    pub fn value_iteration_compact(&self, compact: &CompactModel, gather: GatherPrecision, config: &SweepConfig) -> Result<SweepSolution> {
        config.check()?;
        let c = &compact.model;
        if c.n_states != self.n_states || c.n_actions != self.n_actions || c.row_ptr != self.row_ptr || c.discount != self.discount {
            return Err(Error::InvalidConfig(format!(
                "compact model ({} states, {} actions, {} transitions) is not a copy of this one ({} states, {} actions, {} transitions)",
                c.n_states,
                c.n_actions,
                c.nnz(),
                self.n_states,
                self.n_actions,
                self.nnz()
            )));
        }
        let gamma = self.discount;
        let n = self.n_states;
        let threshold = config.stopping.threshold(gamma);
        let mut values = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut policy = vec![0u32; n];
        let mut rounded = vec![0f32; if gather == GatherPrecision::F32 { n } else { 0 }];
        let mut iterations = 0;
        let mut previous = f64::INFINITY;
        // Keep the last allowed sweep for the exact model.
        while iterations + 1 < config.max_iterations {
            let delta = match gather {
                // From V_0 = 0 the first sweep needs only the (exact) rewards.
                _ if iterations == 0 => self.sweep_from_zero(&mut next, &mut policy),
                GatherPrecision::F64 => c.sweep(&values, &mut next, &mut policy)?,
                GatherPrecision::F32 => {
                    rounded.par_iter_mut().zip(values.par_iter()).for_each(|(r, v)| *r = *v as f32);
                    c.sweep_gathering(&rounded, &values, &mut next, &mut policy)?
                }
            };
            std::mem::swap(&mut values, &mut next);
            iterations += 1;
            let measure = config.stopping.measure(&delta);
            let predicted = if previous.is_finite() && measure < previous { measure * (measure / previous) } else { f64::INFINITY };
            // Stalled (f32 rounding, or a slow phase): the exact sweeps take over.
            if config.stopping.is_met(&delta, gamma) || predicted < threshold || measure >= previous {
                break;
            }
            previous = measure;
        }
        // The first of them read only the exact rewards.
        let compact_sweeps = iterations.saturating_sub(1);
        let mut delta = SweepDelta { max: 0.0, min: 0.0 };
        let mut converged = false;
        while iterations < config.max_iterations {
            delta = self.sweep(&values, &mut next, &mut policy)?;
            std::mem::swap(&mut values, &mut next);
            iterations += 1;
            converged = config.stopping.is_met(&delta, gamma);
            if converged {
                break;
            }
        }
        let bound = delta.sup_norm() * gamma / (1.0 - gamma);
        Ok(SweepSolution { values, policy, iterations, delta, converged, bound, discount: gamma, compact_sweeps, evaluation_sweeps: 0, eliminated_pairs: 0 })
    }

    /// Gauss-Seidel value iteration from `V_0 = 0`, as pymdptoolbox's `ValueIterationGS`: each
    /// sweep updates the states in index order in place, so a state's backup already reads the
    /// new values of the states before it. Once a Gauss-Seidel sweep's change meets the stopping
    /// rule, one exact Jacobi sweep `T V` certifies it (see the module doc); if that sweep fails
    /// the rule, Gauss-Seidel sweeps go on from its values. `iterations` counts both kinds; the
    /// last sweep is always a Jacobi sweep, whose change, bound and greedy policy are reported.
    ///
    /// The Gauss-Seidel sweeps run on one thread (each state waits for the ones before it);
    /// results do not depend on the thread count.
    ///
    /// Deviation: not in the thesis (it names Gauss-Seidel updates as a variant in §2.2.2 without
    /// a stopping rule); pymdptoolbox stops on the Gauss-Seidel change itself and then does one
    /// Gauss-Seidel pass for the policy, which certifies nothing.
    pub fn gauss_seidel(&self, config: &SweepConfig) -> Result<SweepSolution> {
        config.check()?;
        let gamma = self.discount;
        let n = self.n_states;
        let mut values = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut policy = vec![0u32; n];
        let mut delta = SweepDelta { max: 0.0, min: 0.0 };
        let mut iterations = 0;
        let mut converged = false;
        while iterations < config.max_iterations {
            let certify = if iterations + 1 < config.max_iterations {
                let gs = self.gauss_seidel_sweep(&mut values);
                iterations += 1;
                config.stopping.is_met(&gs, gamma)
            } else {
                true
            };
            if certify && iterations < config.max_iterations {
                delta = self.sweep(&values, &mut next, &mut policy)?;
                std::mem::swap(&mut values, &mut next);
                iterations += 1;
                converged = config.stopping.is_met(&delta, gamma);
                if converged {
                    break;
                }
            }
        }
        let bound = delta.sup_norm() * gamma / (1.0 - gamma);
        Ok(SweepSolution { values, policy, iterations, delta, converged, bound, discount: gamma, compact_sweeps: 0, evaluation_sweeps: 0, eliminated_pairs: 0 })
    }

    /// Modified policy iteration (Puterman 1994, §6.5), as pymdptoolbox's
    /// `PolicyIterationModified`: from `V_0 = 0` when every state has an action of non-negative
    /// reward, else from pymdptoolbox's `V_0 = min_{s,a} r(s, a) / (1 - γ)` (either way
    /// `T V_0 >= V_0`, so the iterates increase to V*), alternate one exact Bellman sweep `T V`
    /// (the policy improvement, whose change is the stopping test) with up to `evaluation_sweeps`
    /// sweeps `V <- r_π + γ P_π V` of the greedy policy π, stopped early once their sup-norm
    /// change is below `ε(1-γ)/γ` (pymdptoolbox's rule). An evaluation sweep reads one row per
    /// state instead of A, so on models with many actions most of the work is the Bellman sweeps.
    ///
    /// `iterations` counts the Bellman sweeps, `evaluation_sweeps` the others; the reported
    /// values, change, bound and policy are those of the last Bellman sweep (see the module doc).
    ///
    /// Deviation: not in the thesis, which gives value and policy iteration (§2.2.2); this is
    /// their interpolation.
    pub fn modified_policy_iteration(&self, config: &SweepConfig, evaluation_sweeps: usize) -> Result<SweepSolution> {
        config.check()?;
        let gamma = self.discount;
        let n = self.n_states;
        // Any V_0 with T V_0 >= V_0 makes the iterates increase to V* (Puterman Theorem 6.5.5).
        // V_0 = 0 qualifies when every state's best reward is non-negative, and then the first
        // Bellman sweep reads only the rewards; otherwise min r / (1 - γ), as pymdptoolbox.
        let zero_start = self.rewards.chunks_exact(self.n_actions.max(1)).all(|r| r.iter().any(|x| *x >= 0.0));
        let r_min = self.rewards.iter().copied().fold(f64::INFINITY, f64::min);
        let mut values = vec![if zero_start { 0.0 } else { r_min / (1.0 - gamma) }; n];
        let mut next = vec![0.0; n];
        let mut policy = vec![0u32; n];
        let mut delta = SweepDelta { max: 0.0, min: 0.0 };
        let mut iterations = 0;
        let mut evaluations = 0;
        let mut converged = false;
        let evaluation_tolerance = config.stopping.epsilon() * (1.0 - gamma) / gamma;
        while iterations < config.max_iterations {
            delta = if iterations == 0 && zero_start { self.sweep_from_zero(&mut next, &mut policy) } else { self.sweep(&values, &mut next, &mut policy)? };
            std::mem::swap(&mut values, &mut next);
            iterations += 1;
            converged = config.stopping.is_met(&delta, gamma);
            if converged || iterations == config.max_iterations {
                break;
            }
            if evaluation_sweeps > 0 {
                let rows = self.policy_rows(&policy);
                for _ in 0..evaluation_sweeps {
                    let change = rows.evaluation_sweep(gamma, &values, &mut next);
                    std::mem::swap(&mut values, &mut next);
                    evaluations += 1;
                    if change < evaluation_tolerance {
                        break;
                    }
                }
            }
        }
        let bound = delta.sup_norm() * gamma / (1.0 - gamma);
        Ok(SweepSolution { values, policy, iterations, delta, converged, bound, discount: gamma, compact_sweeps: 0, evaluation_sweeps: evaluations, eliminated_pairs: 0 })
    }

    /// One in-place Gauss-Seidel sweep in state order; returns the change of each state against
    /// its value before its own backup.
    fn gauss_seidel_sweep(&self, values: &mut [f64]) -> SweepDelta {
        let mut delta = SweepDelta::NONE;
        for state in 0..self.n_states {
            let (best, _) = self.backup(state, values);
            let change = best - values[state];
            delta.max = delta.max.max(change);
            delta.min = delta.min.min(change);
            values[state] = best;
        }
        delta
    }

    /// `max_a Q(s, a)` and its lowest maximising action, over the CSR rows.
    fn backup(&self, state: usize, values: &[f64]) -> (f64, u32) {
        let mut best = f64::NEG_INFINITY;
        let mut best_idx = 0u32;
        for action in 0..self.n_actions {
            let q = self.q_value(state, action, values);
            if q > best {
                best = q;
                best_idx = action as u32;
            }
        }
        (best, best_idx)
    }

    /// `Q(s, a) = r(s, a) + γ sum_s' P_ss'(a) V(s')` (thesis eq. (2.19)), summed in storage order
    /// as the sweeps do.
    #[must_use]
    pub fn q_value(&self, state: usize, action: usize, values: &[f64]) -> f64 {
        let row = state * self.n_actions + action;
        let (lo, hi) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
        self.rewards[row] + self.discount * super::row_sum(&self.successors[lo..hi], &self.probabilities[lo..hi], values)
    }

    /// The rows of `policy`'s actions, copied into one contiguous CSR matrix so that the
    /// evaluation sweeps stream them instead of seeking one row per state.
    ///
    /// Each row is a seek into the model, so the blocks of states are copied in parallel and
    /// then joined in state order.
    fn policy_rows(&self, policy: &[u32]) -> PolicyRows {
        let blocks: Vec<PolicyRows> = policy
            .par_chunks(STATES_PER_TASK)
            .enumerate()
            .map(|(block, actions)| {
                let first = block * STATES_PER_TASK;
                let mut rows = PolicyRows { row_ptr: Vec::with_capacity(actions.len()), successors: Vec::new(), probabilities: Vec::new(), rewards: Vec::new() };
                for (local, action) in actions.iter().enumerate() {
                    let row = (first + local) * self.n_actions + *action as usize;
                    let (lo, hi) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
                    rows.successors.extend_from_slice(&self.successors[lo..hi]);
                    rows.probabilities.extend_from_slice(&self.probabilities[lo..hi]);
                    rows.rewards.push(self.rewards[row]);
                    rows.row_ptr.push(rows.successors.len());
                }
                rows
            })
            .collect();
        let nnz = blocks.iter().map(|b| b.successors.len()).sum();
        let mut joined = PolicyRows {
            row_ptr: Vec::with_capacity(self.n_states + 1),
            successors: Vec::with_capacity(nnz),
            probabilities: Vec::with_capacity(nnz),
            rewards: Vec::with_capacity(self.n_states),
        };
        joined.row_ptr.push(0);
        for block in blocks {
            let base = joined.successors.len();
            joined.row_ptr.extend(block.row_ptr.iter().map(|end| base + end));
            joined.successors.extend_from_slice(&block.successors);
            joined.probabilities.extend_from_slice(&block.probabilities);
            joined.rewards.extend_from_slice(&block.rewards);
        }
        joined
    }
}

/// The transition rows and rewards of one policy, `P_π` and `r_π` (thesis eq. (2.18)).
struct PolicyRows {
    row_ptr: Vec<usize>,
    successors: Vec<u32>,
    probabilities: Vec<f64>,
    rewards: Vec<f64>,
}

impl PolicyRows {
    /// `next = r_π + γ P_π values`, each row summed in storage order as the sweeps do; returns
    /// `max_s |next(s) - values(s)|`. Parallel over blocks of states, deterministic.
    fn evaluation_sweep(&self, gamma: f64, values: &[f64], next: &mut [f64]) -> f64 {
        next.par_chunks_mut(STATES_PER_TASK)
            .enumerate()
            .map(|(block, chunk)| {
                let first = block * STATES_PER_TASK;
                let mut change = 0.0f64;
                for (local, out) in chunk.iter_mut().enumerate() {
                    let state = first + local;
                    let (lo, hi) = (self.row_ptr[state], self.row_ptr[state + 1]);
                    *out = self.rewards[state] + gamma * super::row_sum(&self.successors[lo..hi], &self.probabilities[lo..hi], values);
                    change = change.max((*out - values[state]).abs());
                }
                change
            })
            .reduce(|| 0.0, f64::max)
    }
}

impl StoppingRule {
    /// The threshold the rule's measure is compared with: ε (sup-norm) or ε(1-γ)/γ (span).
    #[must_use]
    pub fn threshold(&self, gamma: f64) -> f64 {
        match *self {
            StoppingRule::SupNorm { epsilon } => epsilon,
            StoppingRule::Span { epsilon } => {
                if gamma == 0.0 {
                    f64::INFINITY
                } else {
                    epsilon * (1.0 - gamma) / gamma
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::RandomMdpConfig;
    use crate::{EvaluationMethod, Policy, PolicyIterationConfig, evaluate_policy, policy_iteration};

    fn model(n_states: usize, n_actions: usize, discount: f64, seed: u64) -> PackedMdp {
        PackedMdp::random(&RandomMdpConfig { n_states, n_actions, min_successors: 1, max_successors: 6, discount, seed }).unwrap()
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    /// V* from a very tight plain value iteration (its own bound below 1e-11).
    fn v_star(m: &PackedMdp) -> Vec<f64> {
        let sol = m.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-13 }, max_iterations: 100_000 }).unwrap();
        assert!(sol.converged && sol.bound < 1e-10);
        sol.values
    }

    /// The exact value of a policy, by the crate's dense policy evaluation.
    fn policy_value(m: &PackedMdp, policy: &[u32]) -> Vec<f64> {
        let mdp = m.to_discounted().unwrap();
        let policy = Policy::new(policy.iter().map(|a| *a as usize).collect());
        evaluate_policy(&mdp, &policy, EvaluationMethod::Exact).unwrap().values.values().to_vec()
    }

    #[test]
    fn every_solver_meets_its_bound_and_an_eps_optimal_policy() {
        for (seed, discount) in [(1, 0.9), (2, 0.95), (3, 0.99)] {
            let m = model(120, 4, discount, seed);
            let star = v_star(&m);
            let compact = CompactModel::new(&m);
            for rule in [StoppingRule::SupNorm { epsilon: 1e-4 }, StoppingRule::Span { epsilon: 1e-2 }] {
                let config = SweepConfig { stopping: rule, max_iterations: 100_000 };
                let runs = [
                    ("vi", m.value_iteration(&config).unwrap()),
                    ("vi-eliminating", m.value_iteration_eliminating(&config).unwrap()),
                    ("gs", m.gauss_seidel(&config).unwrap()),
                    ("mpi", m.modified_policy_iteration(&config, 10).unwrap()),
                    ("compact", m.value_iteration_compact(&compact, GatherPrecision::F64, &config).unwrap()),
                    ("compact-f32-gather", m.value_iteration_compact(&compact, GatherPrecision::F32, &config).unwrap()),
                ];
                for (name, sol) in runs {
                    assert!(sol.converged, "{name} seed {seed}");
                    assert!(rule.is_met(&sol.delta, discount), "{name}: reported change fails the rule");
                    let err = max_diff(&sol.values, &star);
                    assert!(err <= sol.bound + 1e-9, "{name} seed {seed} {rule:?}: error {err} above bound {}", sol.bound);
                    let (mid, mid_bound) = sol.midpoint_values();
                    let mid_err = max_diff(&mid, &star);
                    assert!(mid_err <= mid_bound + 1e-9, "{name}: midpoint error {mid_err} above {mid_bound}");
                    // The greedy policy is eps-optimal (Puterman Theorem 6.6.6 for the span rule;
                    // for the sup-norm rule 2 eps gamma / (1 - gamma), Puterman Theorem 6.3.1).
                    let eps_pi = match rule {
                        StoppingRule::Span { epsilon } => epsilon,
                        StoppingRule::SupNorm { epsilon } => 2.0 * epsilon * discount / (1.0 - discount),
                    };
                    let v_pi = policy_value(&m, &sol.policy);
                    let loss = star.iter().zip(&v_pi).map(|(s, v)| s - v).fold(0.0, f64::max);
                    assert!(loss <= eps_pi + 1e-9, "{name} seed {seed} {rule:?}: policy loses {loss} > {eps_pi}");
                }
            }
        }
    }

    #[test]
    fn tight_solvers_find_the_policy_iteration_optimum() {
        for seed in 0..4 {
            let m = model(60, 5, 0.9, 10 + seed);
            let pi = policy_iteration(&m.to_discounted().unwrap(), &PolicyIterationConfig { evaluation: EvaluationMethod::Exact, max_iterations: 1000 }, &|_, _| {})
                .unwrap();
            let expected: Vec<u32> = pi.policy.actions().iter().map(|a| *a as u32).collect();
            let config = SweepConfig { stopping: StoppingRule::Span { epsilon: 1e-10 }, max_iterations: 100_000 };
            let compact = CompactModel::new(&m);
            assert_eq!(m.value_iteration(&config).unwrap().policy, expected, "vi seed {seed}");
            assert_eq!(m.value_iteration_eliminating(&config).unwrap().policy, expected, "vi-eliminating seed {seed}");
            assert_eq!(m.gauss_seidel(&config).unwrap().policy, expected, "gs seed {seed}");
            assert_eq!(m.modified_policy_iteration(&config, 10).unwrap().policy, expected, "mpi seed {seed}");
            assert_eq!(m.value_iteration_compact(&compact, GatherPrecision::F32, &config).unwrap().policy, expected, "compact seed {seed}");
        }
    }

    #[test]
    fn policy_rows_join_the_blocks_in_state_order() {
        let m = model(2 * STATES_PER_TASK + 77, 3, 0.9, 8);
        let policy: Vec<u32> = (0..m.n_states).map(|s| (s * 7 % 3) as u32).collect();
        let rows = m.policy_rows(&policy);
        assert_eq!(rows.row_ptr.len(), m.n_states + 1);
        for (state, action) in policy.iter().enumerate() {
            let (cols, probs) = m.successors(state, *action as usize);
            let (lo, hi) = (rows.row_ptr[state], rows.row_ptr[state + 1]);
            assert_eq!((&rows.successors[lo..hi], &rows.probabilities[lo..hi]), (cols, probs), "state {state}");
            assert_eq!(rows.rewards[state], m.reward(state, *action as usize));
        }
    }

    #[test]
    fn mpi_starts_below_v_star_whatever_the_sign_of_the_rewards() {
        // Shifting every reward by -2 shifts V* by -2 / (1 - γ) and keeps the optimal policy; MPI
        // then cannot start from 0 (T 0 < 0) and takes min r / (1 - γ).
        let m = model(80, 4, 0.9, 31);
        let shifted = PackedMdp::from_state_major(
            m.n_states,
            m.n_actions,
            m.discount,
            m.row_ptr.iter().map(|p| u64::from(*p)).collect(),
            m.successors.clone(),
            m.probabilities.clone(),
            m.rewards.iter().map(|r| r - 2.0).collect(),
        )
        .unwrap();
        let config = SweepConfig { stopping: StoppingRule::Span { epsilon: 1e-10 }, max_iterations: 100_000 };
        let (plain, moved) = (m.modified_policy_iteration(&config, 10).unwrap(), shifted.modified_policy_iteration(&config, 10).unwrap());
        assert!(plain.converged && moved.converged);
        assert_eq!(plain.policy, moved.policy);
        let star = v_star(&shifted);
        assert!(max_diff(&moved.values, &star) <= moved.bound + 1e-9);
        let expected: Vec<f64> = v_star(&m).iter().map(|v| v - 2.0 / (1.0 - 0.9)).collect();
        assert!(max_diff(&star, &expected) < 1e-8);
    }

    #[test]
    fn cheaper_iterates_need_fewer_full_sweeps() {
        let m = model(400, 6, 0.99, 21);
        let config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-6 }, max_iterations: 100_000 };
        let vi = m.value_iteration(&config).unwrap();
        let gs = m.gauss_seidel(&config).unwrap();
        let mpi = m.modified_policy_iteration(&config, 20).unwrap();
        // Gauss-Seidel contracts faster per sweep; MPI replaces most Bellman sweeps by one-row
        // evaluation sweeps.
        assert!(gs.iterations < vi.iterations, "gs {} vs vi {}", gs.iterations, vi.iterations);
        assert!(mpi.iterations * 4 < vi.iterations && mpi.evaluation_sweeps > 0, "mpi {} (+{}) vs vi {}", mpi.iterations, mpi.evaluation_sweeps, vi.iterations);
        // The compact run does most sweeps in f32 and ends on exact ones.
        let compact = m.value_iteration_compact(&CompactModel::new(&m), GatherPrecision::F32, &config).unwrap();
        assert!(compact.compact_sweeps > 0 && compact.compact_sweeps < compact.iterations);
        assert!(compact.iterations <= vi.iterations + 2, "compact {} vs vi {}", compact.iterations, vi.iterations);
    }

    #[test]
    fn iteration_limits_end_on_an_exact_sweep() {
        let m = model(80, 3, 0.99, 5);
        let config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-12 }, max_iterations: 7 };
        let star = v_star(&m);
        let compact = CompactModel::new(&m);
        for (name, sol) in [
            ("gs", m.gauss_seidel(&config).unwrap()),
            ("mpi", m.modified_policy_iteration(&config, 3).unwrap()),
            ("compact", m.value_iteration_compact(&compact, GatherPrecision::F32, &config).unwrap()),
        ] {
            assert!(!sol.converged, "{name}");
            assert_eq!(sol.iterations, 7, "{name}");
            assert!(max_diff(&sol.values, &star) <= sol.bound + 1e-9, "{name}: bound must hold at the limit");
        }
        let other = model(80, 4, 0.99, 5);
        let err = m.value_iteration_compact(&CompactModel::new(&other), GatherPrecision::F64, &config).unwrap_err();
        assert!(err.to_string().contains("is not a copy of this one"), "{err}");
    }
}
