//! Value iteration with action elimination (MacQueen 1967; Puterman 1994, §6.7.2): sweeps stop
//! reading the rows of state-action pairs that are provably not optimal.
//!
//! Sweep n computes `Q_n(s, a) = r(s, a) + γ P(s, a) V_n` and `V_{n+1}(s) = max_a Q_n(s, a)`
//! (thesis eq. (2.19)), with change `Δ = V_{n+1} - V_n` between `L = min Δ` and `U = max Δ`.
//! MacQueen's bounds (Puterman Theorem 6.6.3) put V* in `V_{n+1} + γL/(1-γ) <= V* <= V_{n+1} +
//! γU/(1-γ)`, so `L/(1-γ) <= V* - V_n <= U/(1-γ)`, and since `Q*(s, a) - Q_n(s, a) =
//! γ P(s, a) (V* - V_n)`,
//!
//! `Q*(s, a) <= Q_n(s, a) + γU/(1-γ)` and `V*(s) >= max_b Q*(s, b) >= max_b Q_n(s, b) + γL/(1-γ)`.
//!
//! So when the gap `max_b Q_n(s, b) - Q_n(s, a)` exceeds `γ/(1-γ) · span(Δ)`, `Q*(s, a) < V*(s)`:
//! `a` is not optimal in `s`, and is dropped for good. Every optimal action survives, so the
//! reduced model has the same V*; its Bellman operator is a γ-contraction, so the stopping rules,
//! eq. (2.21)'s bound and MacQueen's bounds all hold for the later sweeps (the argument repeats on
//! the reduced model), and the greedy policy of the last sweep is ε-optimal for the full model
//! (its value is the same in both).
//!
//! The test needs the span of the change, known only once a sweep has finished, so sweep n
//! tests its own `Q_n` against the bounds from sweep n-1's change: `V* - V_n` lies between
//! `γL_{n-1}/(1-γ)` and `γU_{n-1}/(1-γ)`, and a pair goes when its gap exceeds
//! `γ²/(1-γ) · span(Δ_{n-1})`. The threshold starts near γ²/(1-γ) times the rewards' spread and
//! shrinks with the span, so the first sweeps read everything: on the benchmark's random model
//! (S = 1e5, A = 96, γ = 0.99) nothing goes before sweep 5 of 11, 98% of the pairs are gone by the
//! end, and the run is 7% shorter than plain value iteration (docs/benchmarks.md).

use rayon::prelude::*;

use super::{Layout, PackedMdp, STATES_PER_TASK, SweepConfig, SweepDelta, SweepSolution};
use crate::error::Result;

/// Relative slack of the elimination test, far above the rounding of a row sum and far below any
/// gap the test could use: a pair is only dropped when its gap clears the threshold by this much.
const SLACK: f64 = 1e-6;

/// Compact a state's live rows once at most this fraction of its actions survive.
const COMPACT_FRACTION: f64 = 0.0625;

/// `offset` of a state whose rows are still read from the model.
const IN_MODEL: u32 = u32::MAX;

/// The live pairs of one block of [`STATES_PER_TASK`] states (the unit of parallel work).
///
/// A state's rows are read from the model while many of its actions live, its live actions
/// listed in `model_live` (or all of them, while `count == A`); once at most
/// [`COMPACT_FRACTION`] of them are left, the survivors' rows are copied into `compact`, which
/// every later sweep streams and rewrites without the pairs it drops. A few scattered rows per
/// state read from the model pull in whole cache lines of dead rows; the compact copy is read
/// front to back. Compacting earlier costs more than it saves: the copy's first writes fault in
/// fresh pages (measured, docs/benchmarks.md).
struct Block {
    /// Live pairs of each state.
    count: Vec<u32>,
    /// First pair of each state in `compact`, or [`IN_MODEL`].
    offset: Vec<u32>,
    /// Live actions (ascending) of the states read from the model, `A` slots per state.
    model_live: Vec<u32>,
    compact: CompactRows,
    /// The next sweep's `compact`, written while this one is read.
    spare: CompactRows,
}

/// Live pairs of compacted states in state order: action, reward and the row padded to the
/// store's width (probability 0, successor 0 past the row's end).
#[derive(Default)]
struct CompactRows {
    actions: Vec<u32>,
    rewards: Vec<f64>,
    successors: Vec<u32>,
    probabilities: Vec<f64>,
}

impl CompactRows {
    /// Room for `pairs` pairs of rows of `width` entries.
    fn reserve(&mut self, pairs: usize, width: usize) {
        self.actions.reserve(pairs);
        self.rewards.reserve(pairs);
        self.successors.reserve(pairs * width);
        self.probabilities.reserve(pairs * width);
    }

    fn clear(&mut self) {
        self.actions.clear();
        self.rewards.clear();
        self.successors.clear();
        self.probabilities.clear();
    }
}

/// The live pairs of every state of a run.
struct LiveSets {
    blocks: Vec<Block>,
}

impl LiveSets {
    fn new(n_states: usize, n_actions: usize) -> Self {
        let blocks = (0..n_states.div_ceil(STATES_PER_TASK))
            .map(|b| {
                let states = STATES_PER_TASK.min(n_states - b * STATES_PER_TASK);
                Block {
                    count: vec![n_actions as u32; states],
                    offset: vec![IN_MODEL; states],
                    model_live: vec![0; states * n_actions],
                    compact: CompactRows::default(),
                    spare: CompactRows::default(),
                }
            })
            .collect();
        LiveSets { blocks }
    }

    fn live_pairs(&self) -> u64 {
        self.blocks.iter().flat_map(|b| &b.count).map(|c| u64::from(*c)).sum()
    }

    /// The live actions of `state`, ascending.
    #[cfg(test)]
    fn live(&self, state: usize) -> Vec<u32> {
        let block = &self.blocks[state / STATES_PER_TASK];
        let local = state % STATES_PER_TASK;
        let k = block.count[local] as usize;
        let n_actions = block.model_live.len() / block.count.len();
        match block.offset[local] {
            IN_MODEL if k == n_actions => (0..k as u32).collect(),
            IN_MODEL => block.model_live[local * n_actions..][..k].to_vec(),
            first => block.compact.actions[first as usize..][..k].to_vec(),
        }
    }
}

/// The model's rows as the sweeps read them, summed in the plain sweep's storage order.
trait Rows: Sync {
    /// `sum_s' P_ss'(a) V(s')` of one row.
    fn row_value(&self, row: usize, values: &[f64]) -> f64;
    /// Appends the row, padded to `width` entries, to a compact store.
    fn copy_row(&self, row: usize, width: usize, successors: &mut Vec<u32>, probabilities: &mut Vec<f64>);
}

/// The padded copy: every row at a fixed width `W` (padding adds exactly `0.0`).
struct PaddedRows<'a, const W: usize> {
    successors: &'a [u32],
    probabilities: &'a [f64],
}

impl<const W: usize> Rows for PaddedRows<'_, W> {
    #[inline(always)]
    fn row_value(&self, row: usize, values: &[f64]) -> f64 {
        fixed_row_sum::<W>(&self.successors[row * W..row * W + W], &self.probabilities[row * W..row * W + W], W, values)
    }

    fn copy_row(&self, row: usize, _width: usize, successors: &mut Vec<u32>, probabilities: &mut Vec<f64>) {
        successors.extend_from_slice(&self.successors[row * W..row * W + W]);
        probabilities.extend_from_slice(&self.probabilities[row * W..row * W + W]);
    }
}

/// The CSR arrays.
struct CsrRows<'a> {
    row_ptr: &'a [u32],
    successors: &'a [u32],
    probabilities: &'a [f64],
}

impl Rows for CsrRows<'_> {
    #[inline(always)]
    fn row_value(&self, row: usize, values: &[f64]) -> f64 {
        let (lo, hi) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
        super::row_sum(&self.successors[lo..hi], &self.probabilities[lo..hi], values)
    }

    fn copy_row(&self, row: usize, width: usize, successors: &mut Vec<u32>, probabilities: &mut Vec<f64>) {
        let (lo, hi) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
        successors.extend_from_slice(&self.successors[lo..hi]);
        probabilities.extend_from_slice(&self.probabilities[lo..hi]);
        successors.resize(successors.len() + width - (hi - lo), 0);
        probabilities.resize(probabilities.len() + width - (hi - lo), 0.0);
    }
}

/// A row of `W` entries (`width` when `W == 0`), in storage order.
#[inline(always)]
fn fixed_row_sum<const W: usize>(successors: &[u32], probabilities: &[f64], width: usize, values: &[f64]) -> f64 {
    let w = if W == 0 { width } else { W };
    let (cols, probs) = (&successors[..w], &probabilities[..w]);
    let mut acc = 0.0;
    for k in 0..w {
        acc += probs[k] * values[cols[k] as usize];
    }
    acc
}

impl PackedMdp<f64> {
    /// Value iteration from `V_0 = 0` (thesis eq. (2.19)) that drops the state-action pairs
    /// MacQueen's bounds prove suboptimal (see the module doc), with the stopping rule of
    /// `config`. The returned values, change and bound are those of the last sweep over the
    /// surviving pairs; `eliminated_pairs` counts the pairs it no longer read.
    ///
    /// The iterates are those of [`PackedMdp::value_iteration`] bit for bit unless an eliminated
    /// action would later have been a state's maximiser, which the test makes rare (it needs a
    /// suboptimal action to overtake an optimal one by more than the gap that eliminated it).
    ///
    /// Deviation: not in the thesis; an option for models with many actions, where most sweeps
    /// of plain value iteration read rows that cannot matter.
    pub fn value_iteration_eliminating(&self, config: &SweepConfig) -> Result<SweepSolution> {
        self.value_iteration_eliminating_with_progress(config, &|_, _| {})
    }

    /// [`PackedMdp::value_iteration_eliminating`] calling `progress(sweeps so far, change)` after
    /// every sweep.
    pub fn value_iteration_eliminating_with_progress(&self, config: &SweepConfig, progress: &dyn Fn(usize, &SweepDelta)) -> Result<SweepSolution> {
        Ok(self.eliminating_run(config, progress)?.0)
    }

    /// [`PackedMdp::value_iteration_eliminating`] with the live pairs it ends with.
    fn eliminating_run(&self, config: &SweepConfig, progress: &dyn Fn(usize, &SweepDelta)) -> Result<(SweepSolution, LiveSets)> {
        config.check()?;
        match &self.layout {
            Layout::Padded(fixed) if fixed.lanes == 1 && fixed.width == 4 => {
                self.eliminating_run_on::<_, 4>(&PaddedRows::<4> { successors: &fixed.successors, probabilities: &fixed.probabilities }, 4, config, progress)
            }
            Layout::Padded(fixed) if fixed.lanes == 1 && fixed.width == 8 => {
                self.eliminating_run_on::<_, 8>(&PaddedRows::<8> { successors: &fixed.successors, probabilities: &fixed.probabilities }, 8, config, progress)
            }
            _ => {
                let width = self.row_ptr.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0);
                let rows = CsrRows { row_ptr: &self.row_ptr, successors: &self.successors, probabilities: &self.probabilities };
                self.eliminating_run_on::<_, 0>(&rows, width, config, progress)
            }
        }
    }

    /// The run over `rows`, compacting rows at `width` entries (`W`, or `width` when `W == 0`).
    fn eliminating_run_on<R: Rows, const W: usize>(
        &self,
        rows: &R,
        width: usize,
        config: &SweepConfig,
        progress: &dyn Fn(usize, &SweepDelta),
    ) -> Result<(SweepSolution, LiveSets)> {
        let gamma = self.discount;
        let n = self.n_states;
        let a = self.n_actions;
        let mut values = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut policy = vec![0u32; n];
        let mut live = LiveSets::new(n, a);
        let mut delta = SweepDelta { max: 0.0, min: 0.0 };
        let mut iterations = 0;
        let mut converged = false;
        // No bound on V* before the first sweep.
        let mut threshold = f64::INFINITY;
        while iterations < config.max_iterations {
            delta = if iterations == 0 {
                self.sweep_from_zero(&mut next, &mut policy)
            } else {
                self.eliminating_sweep::<R, W>(rows, width, &values, &mut next, &mut policy, &mut live, threshold)
            };
            std::mem::swap(&mut values, &mut next);
            iterations += 1;
            progress(iterations, &delta);
            converged = config.stopping.is_met(&delta, gamma);
            if converged {
                break;
            }
            threshold = gamma * gamma / (1.0 - gamma) * delta.span();
        }
        let bound = delta.sup_norm() * gamma / (1.0 - gamma);
        let solution = SweepSolution {
            values,
            policy,
            iterations,
            delta,
            converged,
            bound,
            discount: gamma,
            compact_sweeps: 0,
            evaluation_sweeps: 0,
            eliminated_pairs: (n * a) as u64 - live.live_pairs(),
        };
        Ok((solution, live))
    }

    /// One Bellman sweep over the live pairs that also drops every pair whose `Q_n` falls more
    /// than `threshold = γ²/(1-γ)·span(Δ_{n-1})` below its state's best (none while it is
    /// infinite). Parallel over blocks of states; the result does not depend on the thread count.
    #[allow(clippy::too_many_arguments)]
    fn eliminating_sweep<R: Rows, const W: usize>(
        &self,
        rows: &R,
        width: usize,
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
        live: &mut LiveSets,
        threshold: f64,
    ) -> SweepDelta {
        next.par_chunks_mut(STATES_PER_TASK)
            .zip(policy.par_chunks_mut(STATES_PER_TASK))
            .zip(live.blocks.par_iter_mut())
            .enumerate()
            .map(|(b, ((next_block, policy_block), block))| self.eliminating_block::<R, W>(rows, width, b * STATES_PER_TASK, values, next_block, policy_block, block, threshold))
            .reduce(|| SweepDelta::NONE, SweepDelta::merge)
    }

    /// [`PackedMdp::eliminating_sweep`] over the states `first..first + next.len()`.
    #[allow(clippy::too_many_arguments)]
    fn eliminating_block<R: Rows, const W: usize>(
        &self,
        rows: &R,
        width: usize,
        first: usize,
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
        block: &mut Block,
        threshold: f64,
    ) -> SweepDelta {
        let a = self.n_actions;
        let gamma = self.discount;
        let w = if W == 0 { width } else { W };
        let compact_below = (COMPACT_FRACTION * a as f64) as usize;
        let mut q = vec![0.0; a];
        let mut ids = vec![0u32; a];
        let mut delta = SweepDelta::NONE;
        let Block { count, offset, model_live, compact, spare } = block;
        // At most every compacted pair again plus the most a model-read state can compact to:
        // reserving it up front saves the copies of a growing vector.
        let most: usize = compact.actions.len()
            + count.iter().zip(offset.iter()).filter(|(_, o)| **o == IN_MODEL).map(|(c, _)| (*c as usize).min(compact_below)).sum::<usize>();
        spare.reserve(most, w);
        for (local, (out, best_action)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
            let state = first + local;
            let base = state * a;
            let k = count[local] as usize;
            let from = offset[local];
            // Q_n of the live pairs, in ascending action order.
            if from == IN_MODEL {
                let listed = &model_live[local * a..][..k];
                for i in 0..k {
                    let action = if k == a { i } else { listed[i] as usize };
                    ids[i] = action as u32;
                    q[i] = self.rewards[base + action] + gamma * rows.row_value(base + action, values);
                }
            } else {
                let from = from as usize;
                for i in 0..k {
                    let pair = from + i;
                    ids[i] = compact.actions[pair];
                    q[i] = compact.rewards[pair] + gamma * fixed_row_sum::<W>(&compact.successors[pair * w..], &compact.probabilities[pair * w..], w, values);
                }
            }
            let mut best = f64::NEG_INFINITY;
            let mut best_i = 0;
            for (i, qi) in q[..k].iter().enumerate() {
                if *qi > best {
                    best = *qi;
                    best_i = i;
                }
            }
            let change = best - values[state];
            delta.max = delta.max.max(change);
            delta.min = delta.min.min(change);
            *out = best;
            *best_action = ids[best_i];
            // Survivors: the pairs within the threshold of the best.
            let cut = best - threshold * (1.0 + SLACK) - SLACK * (1.0 + best.abs());
            let kept = q[..k].iter().filter(|qi| **qi >= cut).count();
            if from != IN_MODEL || kept <= compact_below {
                offset[local] = spare.actions.len() as u32;
                for i in (0..k).filter(|i| q[*i] >= cut) {
                    let action = ids[i] as usize;
                    spare.actions.push(ids[i]);
                    if from == IN_MODEL {
                        spare.rewards.push(self.rewards[base + action]);
                        rows.copy_row(base + action, w, &mut spare.successors, &mut spare.probabilities);
                    } else {
                        let pair = from as usize + i;
                        spare.rewards.push(compact.rewards[pair]);
                        spare.successors.extend_from_slice(&compact.successors[pair * w..(pair + 1) * w]);
                        spare.probabilities.extend_from_slice(&compact.probabilities[pair * w..(pair + 1) * w]);
                    }
                }
            } else if kept < k {
                let listed = &mut model_live[local * a..][..kept];
                for (slot, i) in listed.iter_mut().zip((0..k).filter(|i| q[*i] >= cut)) {
                    *slot = ids[i];
                }
            }
            count[local] = kept as u32;
        }
        std::mem::swap(compact, spare);
        spare.clear();
        delta
    }
}

#[cfg(test)]
mod tests {
    use crate::sweep::{PackedMdp, RandomMdpConfig, StoppingRule, SweepConfig};

    fn model(n_states: usize, n_actions: usize, max_successors: usize, discount: f64, seed: u64) -> PackedMdp {
        PackedMdp::random(&RandomMdpConfig { n_states, n_actions, min_successors: 1, max_successors, discount, seed }).unwrap()
    }

    /// V* and Q* from a very tight plain value iteration (its own bound below 1e-10).
    fn q_star(m: &PackedMdp) -> (Vec<f64>, Vec<Vec<f64>>) {
        let sol = m.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-13 }, max_iterations: 100_000 }).unwrap();
        assert!(sol.converged && sol.bound < 1e-10);
        let q = (0..m.n_states()).map(|s| (0..m.n_actions()).map(|a| m.q_value(s, a, &sol.values)).collect()).collect();
        (sol.values, q)
    }

    #[test]
    fn eliminated_pairs_are_never_optimal_and_the_bound_holds() {
        for (seed, discount, layout_successors) in [(1, 0.9, 6), (2, 0.95, 8), (3, 0.99, 12), (4, 0.99, 3)] {
            let m = model(150, 12, layout_successors, discount, seed);
            let (v_star, q_star) = q_star(&m);
            for rule in [StoppingRule::SupNorm { epsilon: 1e-6 }, StoppingRule::Span { epsilon: 1e-2 }] {
                let config = SweepConfig { stopping: rule, max_iterations: 100_000 };
                let (sol, live) = m.eliminating_run(&config, &|_, _| {}).unwrap();

                assert!(sol.converged);
                assert!(sol.eliminated_pairs > 0, "seed {seed}: nothing eliminated");
                let err = sol.values.iter().zip(&v_star).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(err <= sol.bound + 1e-9, "seed {seed} {rule:?}: error {err} above bound {}", sol.bound);
                // Every action attaining V* (within rounding) is still live.
                for (s, q) in q_star.iter().enumerate() {
                    for (a, &qa) in q.iter().enumerate() {
                        if qa >= v_star[s] - 1e-9 {
                            assert!(live.live(s).contains(&(a as u32)), "seed {seed}: optimal action {a} of state {s} eliminated");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_policy_and_values_match_plain_value_iteration() {
        for seed in 0..3 {
            let m = model(400, 24, 8, 0.99, 40 + seed);
            let config = SweepConfig { stopping: StoppingRule::Span { epsilon: 1e-2 }, max_iterations: 100_000 };
            let plain = m.value_iteration(&config).unwrap();
            let fast = m.value_iteration_eliminating(&config).unwrap();
            // Most of the 9600 pairs go, and the sweeps see what plain value iteration sees.
            assert!(fast.eliminated_pairs > 9600 / 2, "seed {seed}: only {} eliminated", fast.eliminated_pairs);
            assert_eq!(fast.iterations, plain.iterations, "seed {seed}");
            assert_eq!(fast.policy, plain.policy, "seed {seed}");
            assert_eq!(fast.values, plain.values, "seed {seed}");
        }
    }

    #[test]
    fn every_layout_eliminates_alike_and_threads_do_not_matter() {
        use crate::sweep::RowLayout;
        let m = model(300, 10, 8, 0.95, 77);
        let config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-8 }, max_iterations: 100_000 };
        let expected = m.value_iteration_eliminating(&config).unwrap();
        for layout in [RowLayout::Csr, RowLayout::Masked, RowLayout::Interleaved] {
            let other = m.clone().with_layout(layout).value_iteration_eliminating(&config).unwrap();
            assert_eq!(other, expected, "{layout:?}");
        }
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        assert_eq!(one.install(|| m.value_iteration_eliminating(&config).unwrap()), expected);
    }

    #[test]
    fn a_discount_of_zero_keeps_only_the_best_rewards() {
        let m = model(50, 6, 4, 0.0, 9);
        let sol = m.value_iteration_eliminating(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-9 }, max_iterations: 10 }).unwrap();
        for s in 0..50 {
            let best = (0..6).map(|a| m.reward(s, a)).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(sol.values[s], best);
            assert_eq!(m.reward(s, sol.policy[s] as usize), best);
        }
    }
}
