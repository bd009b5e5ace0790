//! Discretisation of continuous-state MDPs (thesis §2.1.2, eq. (2.16)) onto a grid over a box.
//!
//! The integral over the successor density in eq. (2.16) is replaced by a Monte-Carlo average
//! over samples of a transition sampler, and each sampled successor x' is spread over the 2^d grid
//! nodes of its cell with multilinear interpolation weights. The result is a tabular model whose
//! states are the grid nodes: V(x) off the grid is the multilinear interpolation of the node
//! values ([`StateGrid::interpolate`]). For dynamics whose value function is linear in the state,
//! the discretised values at the nodes are exact.
//!
//! Deviation: successors outside the box are clamped onto its boundary (the thesis's S is the
//! whole measurable set; a grid needs a bounded one).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use gomdp_core::derive_seed;

use crate::error::{Error, Result};
use crate::model::{ContinuousOrigin, DiscountedMdp, FiniteHorizonMdp, RewardModel};
use crate::sparse::SparseMatrix;
use crate::validate::Finding;

/// A regular grid over the box [lower, upper] in R^d; node `i` has coordinates in row-major
/// order (the last dimension varies fastest).
#[derive(Debug, Clone, PartialEq)]
pub struct StateGrid {
    lower: Vec<f64>,
    upper: Vec<f64>,
    points_per_dim: Vec<usize>,
    strides: Vec<usize>,
}

/// Options of the discretisation.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretizationConfig {
    /// Successor samples drawn per (node, action) pair (1 suffices for deterministic dynamics).
    pub samples_per_pair: usize,
    /// Run seed; the samples of node `i`, action `a` use stream `i * n_actions + a`.
    pub seed: u64,
}

impl StateGrid {
    /// A grid with `points_per_dim[k] >= 2` nodes from `lower[k]` to `upper[k] > lower[k]`.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>, points_per_dim: Vec<usize>) -> Result<Self> {
        let mut findings = Vec::new();
        if lower.is_empty() || lower.len() != upper.len() || lower.len() != points_per_dim.len() {
            findings.push(Finding::new(
                "grid",
                format!("{} lower bounds, {} upper bounds, {} point counts: expected equal and non-zero", lower.len(), upper.len(), points_per_dim.len()),
            ));
        }
        for (d, ((lo, hi), n)) in lower.iter().zip(&upper).zip(&points_per_dim).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                findings.push(Finding::new(format!("grid[dimension {d}]"), format!("bounds [{lo}, {hi}] are not a finite interval with lower < upper")));
            }
            if *n < 2 {
                findings.push(Finding::new(format!("grid[dimension {d}]"), format!("{n} points, expected at least 2")));
            }
        }
        let n_total = points_per_dim.iter().try_fold(1usize, |acc, n| acc.checked_mul(*n));
        if n_total.is_none_or(|n| n > u32::MAX as usize) {
            findings.push(Finding::new("grid", "too many nodes for u32 state indices"));
        }
        if !findings.is_empty() {
            return Err(Error::InvalidModel(findings));
        }
        let mut strides = vec![1; points_per_dim.len()];
        for d in (0..points_per_dim.len().saturating_sub(1)).rev() {
            strides[d] = strides[d + 1] * points_per_dim[d + 1];
        }
        Ok(StateGrid { lower, upper, points_per_dim, strides })
    }

    /// Dimension d.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Number of nodes (the number of states of the tabular model).
    #[must_use]
    pub fn n_points(&self) -> usize {
        self.points_per_dim.iter().product()
    }

    /// Coordinates of node `index`.
    #[must_use]
    pub fn point(&self, index: usize) -> Vec<f64> {
        (0..self.dim())
            .map(|d| {
                let k = (index / self.strides[d]) % self.points_per_dim[d];
                self.lower[d] + (self.upper[d] - self.lower[d]) * k as f64 / (self.points_per_dim[d] - 1) as f64
            })
            .collect()
    }

    /// Multilinear interpolation weights of `x` (clamped into the box): up to 2^d pairs
    /// `(node, weight)`, weights non-negative and summing to 1. Writes into `out` (cleared first).
    pub fn interpolation_weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        out.clear();
        out.push((0, 1.0));
        for d in 0..self.dim() {
            let cells = (self.points_per_dim[d] - 1) as f64;
            let xd = x.get(d).copied().unwrap_or(self.lower[d]);
            let u = ((xd - self.lower[d]) / (self.upper[d] - self.lower[d])).clamp(0.0, 1.0) * cells;
            let k = (u.floor() as usize).min(self.points_per_dim[d] - 2);
            let frac = u - k as f64;
            let n = out.len();
            for i in 0..n {
                let (node, w) = out[i];
                out[i] = (node + k * self.strides[d], w * (1.0 - frac));
                out.push((node + (k + 1) * self.strides[d], w * frac));
            }
        }
        out.retain(|(_, w)| *w > 0.0);
    }

    /// V(x) by multilinear interpolation of node values `values`.
    #[must_use]
    pub fn interpolate(&self, values: &[f64], x: &[f64]) -> f64 {
        let mut weights = Vec::with_capacity(1 << self.dim());
        self.interpolation_weights(x, &mut weights);
        weights.iter().map(|(node, w)| w * values[*node]).sum()
    }

    /// The provenance record of models built on this grid.
    #[must_use]
    pub fn origin(&self) -> ContinuousOrigin {
        ContinuousOrigin { lower: self.lower.clone(), upper: self.upper.clone(), points_per_dim: self.points_per_dim.clone() }
    }
}

/// The rows of one grid node: per action, its `(successor, probability)` pairs and mean reward.
type NodeRows = std::result::Result<Vec<(Vec<(usize, f64)>, f64)>, Finding>;

/// Tabular transitions P(a) and expected rewards R(s, a) of the sampler on the grid.
fn tabulate<F>(grid: &StateGrid, n_actions: usize, sampler: &F, config: &DiscretizationConfig) -> Result<(Vec<SparseMatrix>, RewardModel)>
where
    F: Fn(&[f64], usize, &mut ChaCha8Rng) -> (Vec<f64>, f64) + Sync,
{
    if config.samples_per_pair == 0 {
        return Err(Error::InvalidConfig("samples_per_pair 0 must be at least 1".into()));
    }
    if n_actions == 0 {
        return Err(Error::InvalidConfig("n_actions 0 must be at least 1".into()));
    }
    let n_states = grid.n_points();
    let dim = grid.dim();
    let mass = 1.0 / config.samples_per_pair as f64;
    // Per node: for each action, its (successor, probability) row and mean reward, or a finding.
    let rows: Vec<NodeRows> = (0..n_states)
        .into_par_iter()
        .map(|node| {
            let x = grid.point(node);
            let mut weights = Vec::with_capacity(1 << dim);
            (0..n_actions)
                .map(|action| {
                    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(config.seed, (node * n_actions + action) as u64));
                    let mut row: Vec<(usize, f64)> = Vec::new();
                    let mut reward_sum = 0.0;
                    for _ in 0..config.samples_per_pair {
                        let (next, reward) = sampler(&x, action, &mut rng);
                        if next.len() != dim || next.iter().any(|v| !v.is_finite()) || !reward.is_finite() {
                            return Err(Finding::new(
                                format!("sampler[state {node} at {x:?}][action {action}]"),
                                format!("returned successor {next:?} and reward {reward}: expected {dim} finite coordinates and a finite reward"),
                            ));
                        }
                        reward_sum += reward;
                        grid.interpolation_weights(&next, &mut weights);
                        row.extend(weights.iter().map(|(n, w)| (*n, w * mass)));
                    }
                    row.sort_by_key(|(n, _)| *n);
                    row.dedup_by(|later, earlier| {
                        if later.0 == earlier.0 {
                            earlier.1 += later.1;
                            true
                        } else {
                            false
                        }
                    });
                    Ok((row, reward_sum * mass))
                })
                .collect()
        })
        .collect();
    let mut findings = Vec::new();
    let mut triplets: Vec<Vec<(usize, usize, f64)>> = vec![Vec::new(); n_actions];
    let mut rewards = vec![vec![0.0; n_states]; n_actions];
    for (node, per_node) in rows.into_iter().enumerate() {
        match per_node {
            Ok(per_action) => {
                for (action, (row, reward)) in per_action.into_iter().enumerate() {
                    triplets[action].extend(row.into_iter().map(|(next, p)| (node, next, p)));
                    rewards[action][node] = reward;
                }
            }
            Err(finding) => findings.push(finding),
        }
    }
    if !findings.is_empty() {
        return Err(Error::InvalidModel(findings));
    }
    let transitions = triplets.iter().map(|t| SparseMatrix::from_triplets(n_states, n_states, t)).collect::<Result<Vec<_>>>()?;
    Ok((transitions, RewardModel::StateAction(rewards)))
}

/// A discounted tabular MDP on `grid` from a continuous transition sampler
/// `sampler(x, action, rng) -> (x', r)` (thesis §2.1.3 adapted to continuous states as in §2.1.2).
///
/// Rewards are state-action rewards, the sample mean of r. Goal nodes are those where
/// `is_goal(x)` holds (for the generalized-GOMDP report). Deterministic given `config.seed`,
/// whatever the thread count.
pub fn discretize_discounted<F, G>(grid: &StateGrid, n_actions: usize, sampler: F, is_goal: G, discount: f64, config: &DiscretizationConfig) -> Result<DiscountedMdp>
where
    F: Fn(&[f64], usize, &mut ChaCha8Rng) -> (Vec<f64>, f64) + Sync,
    G: Fn(&[f64]) -> bool,
{
    let (transitions, rewards) = tabulate(grid, n_actions, &sampler, config)?;
    let goals: Vec<usize> = (0..grid.n_points()).filter(|i| is_goal(&grid.point(*i))).collect();
    Ok(DiscountedMdp::new(transitions, rewards, discount)?.with_goal_states(goals)?.with_continuous_origin(grid.origin()))
}

/// A time-homogeneous finite-horizon tabular MDP on `grid` (thesis eq. (2.16)) with terminal
/// reward r_T(x) = `terminal_reward(x)` at the nodes.
pub fn discretize_finite_horizon<F, H>(
    grid: &StateGrid,
    n_actions: usize,
    horizon: usize,
    sampler: F,
    terminal_reward: H,
    config: &DiscretizationConfig,
) -> Result<FiniteHorizonMdp>
where
    F: Fn(&[f64], usize, &mut ChaCha8Rng) -> (Vec<f64>, f64) + Sync,
    H: Fn(&[f64]) -> f64,
{
    let (transitions, rewards) = tabulate(grid, n_actions, &sampler, config)?;
    let terminal: Vec<f64> = (0..grid.n_points()).map(|i| terminal_reward(&grid.point(i))).collect();
    Ok(FiniteHorizonMdp::time_homogeneous(horizon, transitions, rewards, terminal)?.with_continuous_origin(grid.origin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_and_weights_follow_row_major_order() {
        let grid = StateGrid::new(vec![0.0, 0.0], vec![1.0, 2.0], vec![3, 5]).unwrap();
        assert_eq!(grid.n_points(), 15);
        assert_eq!(grid.point(7), vec![0.5, 1.0]);
        let mut w = Vec::new();
        grid.interpolation_weights(&[0.25, 1.125], &mut w);
        w.sort_by_key(|p| p.0);
        // x: halfway between nodes 0 and 1 of dimension 0; y: a quarter of the way from 1.0 to 1.5.
        assert_eq!(w, vec![(2, 0.375), (3, 0.125), (7, 0.375), (8, 0.125)]);
        let values: Vec<f64> = (0..15).map(|i| {
            let p = grid.point(i);
            2.0 * p[0] - p[1]
        }).collect();
        assert!((grid.interpolate(&values, &[0.3, 1.7]) - (0.6 - 1.7)).abs() < 1e-12);
        // Clamped outside the box.
        assert_eq!(grid.interpolate(&values, &[-5.0, 9.0]), -2.0);
    }

    #[test]
    fn bad_grids_and_samplers_are_rejected() {
        let err = StateGrid::new(vec![0.0], vec![0.0], vec![1]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid model: grid[dimension 0]: bounds [0, 0] are not a finite interval with lower < upper; grid[dimension 0]: 1 points, expected at least 2"
        );
        let grid = StateGrid::new(vec![0.0], vec![1.0], vec![3]).unwrap();
        let cfg = DiscretizationConfig { samples_per_pair: 1, seed: 0 };
        let err = discretize_discounted(&grid, 1, |x, _, _| (vec![x[0]], f64::NAN), |_| false, 0.9, &cfg).unwrap_err();
        assert!(err.to_string().contains("sampler[state 0 at [0.0]][action 0]: returned successor [0.0] and reward NaN"), "{err}");
    }
}
