//! A memory-bandwidth-bound value-iteration kernel over a state-major packed model.
//!
//! [`PackedMdp`] stores a discounted MDP (thesis eq. (2.6)) as one CSR matrix whose rows are the
//! state-action pairs `(s, a)` in state-major order (row `s * n_actions + a`), with `u32`
//! successor indices, probabilities in `f64` or `f32` ([`Probability`]) and the expected rewards
//! `r(s, a) = sum_s' P_ss'(a) r(s, a, s')` beside them. One Bellman sweep (thesis eq. (2.19)) then
//! reads every array exactly once, front to back, and fuses the maximum over actions into the same
//! pass: the value vector is the only thing read at random, and it stays in cache. The sweep runs
//! in parallel over blocks of states (rayon); each state is computed by one thread with a fixed
//! summation order, so results do not depend on the number of threads.
//!
//! [`PackedMdp::random`] builds the random sparse models of the speed benchmark (docs/benchmarks.md),
//! and [`PackedMdp::value_iteration`] runs value iteration with either the thesis's sup-norm
//! stopping rule (eq. (2.20)) or pymdptoolbox's span rule, so that the benchmark can compare both
//! toolboxes at the same tolerance.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use gomdp_core::derive_seed;

use crate::error::{Error, Result};
use crate::model::{DiscountedMdp, RewardModel};
use crate::sparse::SparseMatrix;

mod elimination;
mod solvers;

pub use solvers::{CompactModel, GatherPrecision};

/// Storage type of transition probabilities in a [`PackedMdp`]: `f64`, or `f32` to cut the bytes
/// a sweep reads from 12 to 8 per stored transition.
///
/// Sums are always accumulated in `f64`.
pub trait Probability: Copy + Send + Sync + PartialOrd + 'static {
    /// Short name used in bench ids and reports (`"f64"`, `"f32"`).
    const NAME: &'static str;
    /// Widens to `f64`.
    fn to_f64(self) -> f64;
    /// Rounds an `f64` probability to this type.
    fn from_f64(value: f64) -> Self;
}

impl Probability for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value
    }
}

impl Probability for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
}

/// A discounted MDP packed state-major for fast value iteration (thesis eq. (2.6), (2.19)).
///
/// Row `s * n_actions + a` holds the successors of `(s, a)`: columns
/// `successors[row_ptr[row]..row_ptr[row + 1]]` with probabilities `probabilities[..]` (same
/// range). γ = `discount`; `rewards[s * n_actions + a]` is the expected one-step reward.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedMdp<P: Probability = f64> {
    n_states: usize,
    n_actions: usize,
    discount: f64,
    row_ptr: Vec<u32>,
    successors: Vec<u32>,
    probabilities: Vec<P>,
    rewards: Vec<f64>,
    /// How the sweep walks the rows (see [`RowLayout`]).
    layout: Layout<P>,
}

/// How [`PackedMdp::sweep`] walks the rows of the model; all give bit-for-bit the same sums
/// (each row summed in storage order, in `f64`). Constructors pick [`RowLayout::Padded`] when no
/// row has more than 8 successors and [`RowLayout::Csr`] otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowLayout {
    /// Plain CSR: one `u32` row pointer per state-action pair, a loop of the row's length.
    Csr,
    /// ELLPACK: a padded copy of every row at a fixed width of 4 or 8 (rows of at most 8
    /// successors only); no data-dependent loop exit, but the padding is read every sweep.
    Padded,
    /// [`RowLayout::Padded`] with each state's actions taken four at a time and their rows
    /// interleaved entry by entry (the k-th entries of actions a..a+4 side by side), so that
    /// four row sums advance together in SIMD lanes; each row is still summed in its own order.
    Interleaved,
    /// CSR without padding, walked at a fixed width of 4 or 8 with the entries past the row's end
    /// masked to probability 0 (rows of at most 8 successors only): the padded layout's
    /// branch-free loop at the CSR layout's bytes, with a `u8` length per row and a `u32` offset
    /// per state instead of a `u32` pointer per row.
    Masked,
}

/// The row walk a [`PackedMdp`] uses (see [`RowLayout`]).
#[derive(Debug, Clone, PartialEq)]
enum Layout<P: Probability> {
    Csr,
    Padded(FixedWidthRows<P>),
    Masked(MaskedRows),
}

/// Bookkeeping of [`RowLayout::Masked`]: the first entry of each state's rows and the length of
/// every row.
#[derive(Debug, Clone, PartialEq)]
struct MaskedRows {
    width: usize,
    state_ptr: Vec<u32>,
    row_len: Vec<u8>,
}

impl MaskedRows {
    /// The masked bookkeeping, or `None` when some row has more than 8 entries.
    fn build(row_ptr: &[u32], n_actions: usize) -> Option<Self> {
        let width = row_width(row_ptr)?;
        let row_len = row_ptr.windows(2).map(|w| (w[1] - w[0]) as u8).collect();
        let state_ptr = row_ptr.iter().step_by(n_actions).copied().collect();
        Some(MaskedRows { width, state_ptr, row_len })
    }
}

/// 4 or 8, the smallest fixed width that holds every row; `None` above 8.
fn row_width(row_ptr: &[u32]) -> Option<usize> {
    match row_ptr.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0) {
        0..=4 => Some(4),
        5..=8 => Some(8),
        _ => None,
    }
}

/// The rows of a [`PackedMdp`] padded to `width` entries each (the ELLPACK layout), kept beside
/// the CSR arrays when no row has more than 8 successors.
///
/// Padding entries have probability 0 and successor 0, so they add exactly `0.0` to a row's sum
/// and gather a value that stays in cache: the row sums, and so the sweep, are bit-for-bit those
/// of the CSR layout. A fixed-width inner loop has no data-dependent exit branch; on the
/// benchmark's models (4-8 successors, chosen at random) that saves 20-35% of the sweep time
/// against CSR, for 33% more stored entries.
#[derive(Debug, Clone, PartialEq)]
struct FixedWidthRows<P: Probability> {
    width: usize,
    /// 1, or [`LANES`] for [`RowLayout::Interleaved`].
    lanes: usize,
    successors: Vec<u32>,
    probabilities: Vec<P>,
}

/// Parameters of a random sparse MDP (the models of the speed benchmark, docs/benchmarks.md).
///
/// Each pair `(s, a)` gets `k` distinct successors, `k` uniform in
/// `min_successors..=max_successors`, chosen uniformly; their probabilities are independent
/// uniform weights in (0, 1] normalised to sum to 1; the expected reward is uniform in [0, 1).
/// State `s` draws from the stream `derive_seed(seed, s)`, so the model depends only on these
/// fields, never on the thread count.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomMdpConfig {
    /// Number of states S.
    pub n_states: usize,
    /// Number of actions A.
    pub n_actions: usize,
    /// Fewest successors of a state-action pair (at least 1).
    pub min_successors: usize,
    /// Most successors of a state-action pair (at most `n_states`).
    pub max_successors: usize,
    /// Discount factor γ in [0, 1).
    pub discount: f64,
    /// Run seed; state `s` uses the stream `derive_seed(seed, s)`.
    pub seed: u64,
}

/// When value iteration stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StoppingRule {
    /// Stop when `max_s |V_n(s) - V_{n-1}(s)| <= epsilon`, thesis eq. (2.20); then
    /// `max_s |V_n(s) - V(s)| <= epsilon γ / (1 - γ)`, eq. (2.21).
    SupNorm {
        /// Tolerance ε on the sup-norm of the last change.
        epsilon: f64,
    },
    /// pymdptoolbox's and mdptoolbox-hiive's rule: stop when
    /// `span(V_n - V_{n-1}) < epsilon (1 - γ) / γ`, which makes the greedy policy ε-optimal
    /// (Puterman 1994, Theorem 6.6.6) but can leave `V_n` far from V* by a near-constant offset.
    /// [`SweepSolution::midpoint_values`] removes most of that offset.
    Span {
        /// Tolerance ε, as pymdptoolbox's `epsilon` argument.
        epsilon: f64,
    },
}

impl StoppingRule {
    /// The tolerance ε.
    #[must_use]
    pub fn epsilon(&self) -> f64 {
        match *self {
            StoppingRule::SupNorm { epsilon } | StoppingRule::Span { epsilon } => epsilon,
        }
    }

    /// The number the rule compares with its threshold: the sup-norm or the span of the change.
    #[must_use]
    pub fn measure(&self, delta: &SweepDelta) -> f64 {
        match self {
            StoppingRule::SupNorm { .. } => delta.sup_norm(),
            StoppingRule::Span { .. } => delta.span(),
        }
    }

    /// Whether a sweep with change `delta` meets the rule under discount `gamma`
    /// (`gamma = 0`: one sweep is exact).
    #[must_use]
    pub fn is_met(&self, delta: &SweepDelta, gamma: f64) -> bool {
        match *self {
            StoppingRule::SupNorm { epsilon } => delta.sup_norm() <= epsilon,
            StoppingRule::Span { epsilon } => gamma == 0.0 || delta.span() < epsilon * (1.0 - gamma) / gamma,
        }
    }
}

/// Options of [`PackedMdp::value_iteration`] and the other sweep solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// Stopping rule and its tolerance.
    pub stopping: StoppingRule,
    /// Upper limit on the number of sweeps; reaching it is reported, not an error.
    pub max_iterations: usize,
}

impl SweepConfig {
    /// Checks that ε is positive and finite and at least one sweep is allowed.
    pub fn check(&self) -> Result<()> {
        let epsilon = self.stopping.epsilon();
        if !(epsilon > 0.0 && epsilon.is_finite()) {
            return Err(Error::InvalidConfig(format!("epsilon {epsilon} must be positive and finite")));
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidConfig("max_iterations 0 must be at least 1".into()));
        }
        Ok(())
    }
}

/// Largest and smallest change of one sweep, `max_s` and `min_s` of `V_n(s) - V_{n-1}(s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepDelta {
    /// `max_s (V_n(s) - V_{n-1}(s))`.
    pub max: f64,
    /// `min_s (V_n(s) - V_{n-1}(s))`.
    pub min: f64,
}

impl SweepDelta {
    /// The change of no state: the identity of [`SweepDelta::merge`].
    pub(crate) const NONE: SweepDelta = SweepDelta { max: f64::NEG_INFINITY, min: f64::INFINITY };

    /// The change over two disjoint sets of states.
    pub(crate) fn merge(self, other: SweepDelta) -> SweepDelta {
        SweepDelta { max: self.max.max(other.max), min: self.min.min(other.min) }
    }

    /// Sup-norm of the change, `max_s |V_n(s) - V_{n-1}(s)|`.
    #[must_use]
    pub fn sup_norm(&self) -> f64 {
        self.max.abs().max(self.min.abs())
    }

    /// Span of the change, `max - min`.
    #[must_use]
    pub fn span(&self) -> f64 {
        self.max - self.min
    }
}

/// Result of [`PackedMdp::value_iteration`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSolution {
    /// `V_n`, the values after the last sweep (from `V_0 = 0`).
    pub values: Vec<f64>,
    /// The greedy policy of the last sweep (eq. (2.19)); ties go to the lowest action index, as
    /// numpy's `argmax`.
    pub policy: Vec<u32>,
    /// Number of sweeps n.
    pub iterations: usize,
    /// The last change.
    pub delta: SweepDelta,
    /// Whether the stopping rule was met (false: `max_iterations` was reached first).
    pub converged: bool,
    /// A-posteriori bound on `max_s |V_n(s) - V*(s)|`: `γ/(1-γ) · max_s |V_n(s) - V_{n-1}(s)|`,
    /// thesis eq. (2.21) with the measured residual in place of ε.
    pub bound: f64,
    /// Discount γ of the model (kept for [`SweepSolution::midpoint_values`]).
    pub discount: f64,
    /// How many of the `iterations` sweeps ran on the `f32` copy of the model
    /// ([`PackedMdp::value_iteration_compact`]); the last sweep is always exact.
    pub compact_sweeps: usize,
    /// Policy-evaluation sweeps of modified policy iteration (not counted in `iterations`; each
    /// reads one row per state instead of all A).
    pub evaluation_sweeps: usize,
    /// State-action pairs [`PackedMdp::value_iteration_eliminating`] proved suboptimal and
    /// stopped reading (0 for the other solvers).
    pub eliminated_pairs: u64,
}

impl SweepSolution {
    /// The crate's [`Solution`](crate::Solution): values `V_n`, greedy policy, `iterations`,
    /// residual `max_s |V_n(s) - V_{n-1}(s)|` of the last (exact) sweep, its bound and
    /// `converged`.
    #[must_use]
    pub fn into_solution(self) -> crate::Solution {
        crate::Solution {
            residual: self.delta.sup_norm(),
            values: crate::ValueFunction::new(self.values),
            policy: crate::Policy::new(self.policy.into_iter().map(|a| a as usize).collect()),
            iterations: self.iterations,
            bound: self.bound,
            converged: self.converged,
        }
    }

    /// Values shifted into the middle of MacQueen's bounds
    /// `V_n + γ/(1-γ)·min Δ <= V* <= V_n + γ/(1-γ)·max Δ` (Puterman 1994, Theorem 6.6.3), with the
    /// error bound `γ/(1-γ)·span(Δ)/2`.
    ///
    /// Deviation: not in the thesis; it turns the span rule's values into values within a
    /// stated distance of V*.
    #[must_use]
    pub fn midpoint_values(&self) -> (Vec<f64>, f64) {
        let factor = self.discount / (1.0 - self.discount);
        let shift = factor * 0.5 * (self.delta.max + self.delta.min);
        (self.values.iter().map(|v| v + shift).collect(), factor * 0.5 * self.delta.span())
    }
}

/// States per parallel task of a sweep: large enough to amortise scheduling, small enough to
/// balance two to a few dozen threads.
const STATES_PER_TASK: usize = 1024;

/// Rows summed side by side in [`RowLayout::Interleaved`].
const LANES: usize = 4;

/// The layout the constructors pick (see [`RowLayout`]): on the benchmark's S = 1e5, A = 96
/// model the padded walk took the least CPU time per sweep (docs/benchmarks.md); masked reads 22%
/// fewer bytes but costs more instructions, and the sweep is not limited by bytes alone.
const DEFAULT_LAYOUT: RowLayout = RowLayout::Padded;

impl PackedMdp<f64> {
    /// Builds a packed model from state-major CSR parts, checking every invariant.
    ///
    /// `row_ptr` has `n_states * n_actions + 1` entries; row `s * n_actions + a` lists the
    /// successors of `(s, a)`. Probabilities must lie in [0, 1] and each row must sum to 1 within
    /// 1e-9; rewards must be finite; the discount must lie in [0, 1).
    pub fn from_state_major(
        n_states: usize,
        n_actions: usize,
        discount: f64,
        row_ptr: Vec<u64>,
        successors: Vec<u32>,
        probabilities: Vec<f64>,
        rewards: Vec<f64>,
    ) -> Result<Self> {
        let n_rows = checked_rows(n_states, n_actions)?;
        if row_ptr.len() != n_rows + 1 {
            return Err(Error::InvalidSparse(format!("row_ptr has length {}, expected {}", row_ptr.len(), n_rows + 1)));
        }
        if successors.len() != probabilities.len() {
            return Err(Error::InvalidSparse(format!(
                "{} successor indices for {} probabilities",
                successors.len(),
                probabilities.len()
            )));
        }
        if rewards.len() != n_rows {
            return Err(Error::InvalidSparse(format!("{} rewards, expected {n_rows}", rewards.len())));
        }
        if successors.len() > u32::MAX as usize {
            return Err(Error::InvalidSparse(format!("{} transitions exceed the u32 index range", successors.len())));
        }
        if row_ptr[0] != 0 || row_ptr[n_rows] != successors.len() as u64 {
            return Err(Error::InvalidSparse("row_ptr must start at 0 and end at the number of transitions".into()));
        }
        check_discount(discount)?;
        for row in 0..n_rows {
            let (lo, hi) = (row_ptr[row], row_ptr[row + 1]);
            let (state, action) = (row / n_actions, row % n_actions);
            if lo > hi {
                return Err(Error::InvalidSparse(format!("state {state} action {action}: row_ptr decreases")));
            }
            let (lo, hi) = (lo as usize, hi as usize);
            let mut sum = 0.0;
            for (col, p) in successors[lo..hi].iter().zip(&probabilities[lo..hi]) {
                if *col as usize >= n_states {
                    return Err(Error::InvalidSparse(format!(
                        "state {state} action {action}: successor {col} out of range 0..{n_states}"
                    )));
                }
                if !(0.0..=1.0).contains(p) {
                    return Err(Error::InvalidSparse(format!(
                        "state {state} action {action}: probability {p} of successor {col} outside [0, 1]"
                    )));
                }
                sum += p;
            }
            if (sum - 1.0).abs() > 1e-9 {
                return Err(Error::InvalidSparse(format!(
                    "state {state} action {action}: probabilities sum to {sum}, not 1 (tolerance 1e-9)"
                )));
            }
            if !rewards[row].is_finite() {
                return Err(Error::InvalidSparse(format!("state {state} action {action}: reward {} is not finite", rewards[row])));
            }
        }
        let row_ptr: Vec<u32> = row_ptr.into_iter().map(|x| x as u32).collect();
        Ok(PackedMdp { n_states, n_actions, discount, row_ptr, successors, probabilities, rewards, layout: Layout::Csr }.with_layout(DEFAULT_LAYOUT))
    }

    /// Builds a packed model from one CSR matrix per action (the layout of
    /// [`crate::SparseMatrix`] models and of pymdptoolbox's `P[a]`), stacked action-major: row
    /// `a * n_states + s` is `P(a)[s, :]`. `rewards` is state-major (`rewards[s * n_actions + a]`).
    pub fn from_action_major(
        n_states: usize,
        n_actions: usize,
        discount: f64,
        row_ptr: &[u64],
        successors: &[u32],
        probabilities: &[f64],
        rewards: Vec<f64>,
    ) -> Result<Self> {
        let n_rows = checked_rows(n_states, n_actions)?;
        if row_ptr.len() != n_rows + 1 {
            return Err(Error::InvalidSparse(format!("row_ptr has length {}, expected {}", row_ptr.len(), n_rows + 1)));
        }
        let nnz = successors.len().min(probabilities.len());
        let mut packed_ptr = Vec::with_capacity(n_rows + 1);
        packed_ptr.push(0u64);
        let mut packed_cols = Vec::with_capacity(nnz);
        let mut packed_probs = Vec::with_capacity(nnz);
        for state in 0..n_states {
            for action in 0..n_actions {
                let row = action * n_states + state;
                let (lo, hi) = (row_ptr[row] as usize, row_ptr[row + 1] as usize);
                if lo > hi || hi > nnz {
                    return Err(Error::InvalidSparse(format!(
                        "state {state} action {action}: row range {lo}..{hi} outside 0..{nnz}"
                    )));
                }
                packed_cols.extend_from_slice(&successors[lo..hi]);
                packed_probs.extend_from_slice(&probabilities[lo..hi]);
                packed_ptr.push(packed_cols.len() as u64);
            }
        }
        PackedMdp::from_state_major(n_states, n_actions, discount, packed_ptr, packed_cols, packed_probs, rewards)
    }

    /// Packs a validated [`DiscountedMdp`] (one CSR matrix per action) state-major, keeping its
    /// expected rewards R(s, a).
    pub fn from_discounted(mdp: &DiscountedMdp) -> Result<Self> {
        let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
        let mut row_ptr = Vec::with_capacity(n_states * n_actions + 1);
        row_ptr.push(0u64);
        let nnz: usize = mdp.transitions().iter().map(SparseMatrix::nnz).sum();
        let mut successors = Vec::with_capacity(nnz);
        let mut probabilities = Vec::with_capacity(nnz);
        for state in 0..n_states {
            for action in 0..n_actions {
                let (cols, probs) = mdp.transition(action).row(state);
                successors.extend_from_slice(cols);
                probabilities.extend_from_slice(probs);
                row_ptr.push(successors.len() as u64);
            }
        }
        PackedMdp::from_state_major(n_states, n_actions, mdp.discount(), row_ptr, successors, probabilities, mdp.expected_rewards().to_vec())
    }

    /// The same model as a [`DiscountedMdp`] with state-action rewards r(s, a), for the reference
    /// solvers.
    pub fn to_discounted(&self) -> Result<DiscountedMdp> {
        let (n_states, n_actions) = (self.n_states, self.n_actions);
        let mut transitions = Vec::with_capacity(n_actions);
        let mut rewards = Vec::with_capacity(n_actions);
        for action in 0..n_actions {
            let mut row_ptr = Vec::with_capacity(n_states + 1);
            row_ptr.push(0usize);
            let mut cols = Vec::new();
            let mut probs = Vec::new();
            for state in 0..n_states {
                let (c, p) = self.successors(state, action);
                cols.extend_from_slice(c);
                probs.extend_from_slice(p);
                row_ptr.push(cols.len());
            }
            transitions.push(SparseMatrix::from_csr(n_states, n_states, row_ptr, cols, probs)?);
            rewards.push((0..n_states).map(|state| self.reward(state, action)).collect());
        }
        DiscountedMdp::new(transitions, RewardModel::StateAction(rewards), self.discount)
    }

    /// A random sparse MDP (see [`RandomMdpConfig`]), generated in parallel.
    pub fn random(config: &RandomMdpConfig) -> Result<Self> {
        let RandomMdpConfig { n_states, n_actions, min_successors, max_successors, discount, seed: _ } = *config;
        let n_rows = checked_rows(n_states, n_actions)?;
        if min_successors == 0 || min_successors > max_successors || max_successors > n_states {
            return Err(Error::InvalidConfig(format!(
                "successors per pair {min_successors}..={max_successors} must satisfy 1 <= min <= max <= n_states = {n_states}"
            )));
        }
        if (n_rows as u128) * (max_successors as u128) > u32::MAX as u128 {
            return Err(Error::InvalidConfig(format!(
                "up to {} transitions exceed the u32 index range",
                n_rows as u128 * max_successors as u128
            )));
        }
        check_discount(discount)?;
        let n_blocks = n_states.div_ceil(STATES_PER_TASK);
        let blocks: Vec<RandomBlock> =
            (0..n_blocks).into_par_iter().map(|block| random_block(config, block * STATES_PER_TASK)).collect();
        let nnz: usize = blocks.iter().map(|b| b.successors.len()).sum();
        let mut row_ptr = Vec::with_capacity(n_rows + 1);
        row_ptr.push(0u32);
        let mut successors = Vec::with_capacity(nnz);
        let mut probabilities = Vec::with_capacity(nnz);
        let mut rewards = Vec::with_capacity(n_rows);
        for block in blocks {
            let base = successors.len() as u32;
            row_ptr.extend(block.row_len.iter().scan(base, |acc, len| {
                *acc += *len;
                Some(*acc)
            }));
            successors.extend_from_slice(&block.successors);
            probabilities.extend_from_slice(&block.probabilities);
            rewards.extend_from_slice(&block.rewards);
        }
        Ok(PackedMdp { n_states, n_actions, discount, row_ptr, successors, probabilities, rewards, layout: Layout::Csr }.with_layout(DEFAULT_LAYOUT))
    }

    /// The same model with probabilities rounded to `f32` (8 instead of 12 bytes per transition).
    ///
    /// Deviation: rows are not renormalised after rounding, so they sum to 1 within about 1e-7;
    /// values move by up to about `1e-7 · max|r| / (1 - γ)²`, and states whose best two actions are
    /// closer than that may pick the other one.
    #[must_use]
    pub fn to_f32(&self) -> PackedMdp<f32> {
        let probabilities: Vec<f32> = self.probabilities.iter().map(|p| *p as f32).collect();
        PackedMdp {
            n_states: self.n_states,
            n_actions: self.n_actions,
            discount: self.discount,
            row_ptr: self.row_ptr.clone(),
            successors: self.successors.clone(),
            probabilities,
            rewards: self.rewards.clone(),
            layout: Layout::Csr,
        }
        .with_layout(self.row_layout())
    }
}

impl<P: Probability> PackedMdp<P> {
    /// The same model walked with `layout` ([`RowLayout::Padded`] and [`RowLayout::Masked`] fall
    /// back to [`RowLayout::Csr`] when some row has more than 8 successors).
    #[must_use]
    pub fn with_layout(mut self, layout: RowLayout) -> Self {
        self.layout = match layout {
            RowLayout::Csr => Layout::Csr,
            RowLayout::Padded => FixedWidthRows::build(&self.row_ptr, &self.successors, &self.probabilities, self.n_actions, 1).map_or(Layout::Csr, Layout::Padded),
            RowLayout::Interleaved => {
                FixedWidthRows::build(&self.row_ptr, &self.successors, &self.probabilities, self.n_actions, LANES).map_or(Layout::Csr, Layout::Padded)
            }
            RowLayout::Masked => MaskedRows::build(&self.row_ptr, self.n_actions).map_or(Layout::Csr, Layout::Masked),
        };
        self
    }

    /// The row walk [`PackedMdp::sweep`] uses.
    #[must_use]
    pub fn row_layout(&self) -> RowLayout {
        match &self.layout {
            Layout::Csr => RowLayout::Csr,
            Layout::Padded(fixed) if fixed.lanes == 1 => RowLayout::Padded,
            Layout::Padded(_) => RowLayout::Interleaved,
            Layout::Masked(_) => RowLayout::Masked,
        }
    }

    /// Number of states S.
    #[must_use]
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions A.
    #[must_use]
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Discount factor γ.
    #[must_use]
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// Number of stored transitions (non-zeros).
    #[must_use]
    pub fn nnz(&self) -> usize {
        self.successors.len()
    }

    /// Expected reward r(s, a).
    #[must_use]
    pub fn reward(&self, state: usize, action: usize) -> f64 {
        self.rewards[state * self.n_actions + action]
    }

    /// Successors of `(state, action)` and their probabilities.
    #[must_use]
    pub fn successors(&self, state: usize, action: usize) -> (&[u32], &[P]) {
        let row = state * self.n_actions + action;
        let (lo, hi) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
        (&self.successors[lo..hi], &self.probabilities[lo..hi])
    }

    /// Row pointers of the state-major layout (length `S·A + 1`).
    #[must_use]
    pub fn row_ptr(&self) -> &[u32] {
        &self.row_ptr
    }

    /// Successor indices of all transitions.
    #[must_use]
    pub fn successor_indices(&self) -> &[u32] {
        &self.successors
    }

    /// Probabilities of all transitions.
    #[must_use]
    pub fn probabilities(&self) -> &[P] {
        &self.probabilities
    }

    /// Expected rewards, state-major (`rewards[s * n_actions + a]`).
    #[must_use]
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Bytes one [`PackedMdp::sweep`] reads and writes from memory: every stored transition's
    /// successor index and probability (padding included in the padded layout), the row
    /// bookkeeping (CSR: a `u32` per row; masked: a `u8` per row and a `u32` per state), the
    /// rewards, the value vector read once and the new values and policy written once.
    #[must_use]
    pub fn bytes_per_sweep(&self) -> u64 {
        let rows = (self.n_states * self.n_actions) as u64;
        let states = self.n_states as u64;
        let entry = 4 + std::mem::size_of::<P>() as u64;
        let transitions = match &self.layout {
            Layout::Padded(fixed) => rows * fixed.width as u64 * entry,
            Layout::Masked(_) => self.nnz() as u64 * entry + rows + (states + 1) * 4,
            Layout::Csr => self.nnz() as u64 * entry + (rows + 1) * 4,
        };
        transitions + rows * 8 + states * (8 + 8 + 4)
    }

    /// One Bellman optimality sweep, thesis eq. (2.19):
    /// `next[s] = max_a r(s, a) + γ sum_s' P_ss'(a) values[s']`, with the maximising action (the
    /// lowest index among ties) in `policy[s]`. Returns the largest and smallest change.
    ///
    /// Parallel over blocks of states; the result does not depend on the thread count.
    pub fn sweep(&self, values: &[f64], next: &mut [f64], policy: &mut [u32]) -> Result<SweepDelta> {
        self.sweep_gathering(values, values, next, policy)
    }

    /// [`PackedMdp::sweep`] with the successor values read from `gather` (a rounded copy of
    /// `values`, to halve the bytes of the random reads); the changes are taken against `values`.
    pub fn sweep_gathering<V: Probability>(&self, gather: &[V], values: &[f64], next: &mut [f64], policy: &mut [u32]) -> Result<SweepDelta> {
        let n = self.n_states;
        if values.len() != n || gather.len() != n || next.len() != n || policy.len() != n {
            return Err(Error::InvalidConfig(format!(
                "sweep buffers have lengths {}, {}, {}; the model has {n} states",
                values.len(),
                next.len(),
                policy.len()
            )));
        }
        let delta = next
            .par_chunks_mut(STATES_PER_TASK)
            .zip(policy.par_chunks_mut(STATES_PER_TASK))
            .enumerate()
            .map(|(block, (next_block, policy_block))| self.sweep_block(block * STATES_PER_TASK, gather, values, next_block, policy_block))
            .reduce(|| SweepDelta::NONE, SweepDelta::merge);
        Ok(delta)
    }

    /// Value iteration from `V_0 = 0` (thesis eq. (2.19)) with the given stopping rule.
    pub fn value_iteration(&self, config: &SweepConfig) -> Result<SweepSolution> {
        self.value_iteration_with_progress(config, &|_, _| {})
    }

    /// [`PackedMdp::value_iteration`] calling `progress(sweeps so far, change)` after every sweep.
    pub fn value_iteration_with_progress(&self, config: &SweepConfig, progress: &dyn Fn(usize, &SweepDelta)) -> Result<SweepSolution> {
        config.check()?;
        let gamma = self.discount;
        let mut values = vec![0.0; self.n_states];
        let mut next = vec![0.0; self.n_states];
        let mut policy = vec![0u32; self.n_states];
        let mut delta = SweepDelta { max: 0.0, min: 0.0 };
        let mut iterations = 0;
        let mut converged = false;
        while iterations < config.max_iterations {
            delta = if iterations == 0 { self.sweep_from_zero(&mut next, &mut policy) } else { self.sweep(&values, &mut next, &mut policy)? };
            std::mem::swap(&mut values, &mut next);
            iterations += 1;
            progress(iterations, &delta);
            converged = config.stopping.is_met(&delta, gamma);
            if converged {
                break;
            }
        }
        let bound = delta.sup_norm() * gamma / (1.0 - gamma);
        Ok(SweepSolution { values, policy, iterations, delta, converged, bound, discount: gamma, compact_sweeps: 0, evaluation_sweeps: 0, eliminated_pairs: 0 })
    }

    /// The first sweep from `V_0 = 0`, `V_1(s) = max_a r(s, a)`: what [`PackedMdp::sweep`] returns
    /// for zero values bit for bit (every row sum of `p · 0.0` is `0.0`, and `r + γ · 0.0 = r`),
    /// reading only the rewards.
    fn sweep_from_zero(&self, next: &mut [f64], policy: &mut [u32]) -> SweepDelta {
        let a = self.n_actions;
        next.par_chunks_mut(STATES_PER_TASK)
            .zip(policy.par_chunks_mut(STATES_PER_TASK))
            .zip(self.rewards.par_chunks(STATES_PER_TASK * a))
            .map(|((next_block, policy_block), rewards)| {
                let mut delta = SweepDelta::NONE;
                for ((out, best_action), state_rewards) in next_block.iter_mut().zip(policy_block.iter_mut()).zip(rewards.chunks_exact(a)) {
                    let mut best = f64::NEG_INFINITY;
                    let mut best_idx = 0u32;
                    for (action, r) in state_rewards.iter().enumerate() {
                        // As the sweep's `r + γ · 0.0`, which turns -0.0 into +0.0.
                        let q = r + 0.0;
                        if q > best {
                            best = q;
                            best_idx = action as u32;
                        }
                    }
                    delta.max = delta.max.max(best);
                    delta.min = delta.min.min(best);
                    *out = best;
                    *best_action = best_idx;
                }
                delta
            })
            .reduce(|| SweepDelta::NONE, SweepDelta::merge)
    }

    fn sweep_block<V: Probability>(&self, first_state: usize, gather: &[V], values: &[f64], next: &mut [f64], policy: &mut [u32]) -> SweepDelta {
        match &self.layout {
            Layout::Padded(fixed) if fixed.lanes == LANES && fixed.width == 4 => self.sweep_block_interleaved::<4, V>(fixed, first_state, gather, values, next, policy),
            Layout::Padded(fixed) if fixed.lanes == LANES => self.sweep_block_interleaved::<8, V>(fixed, first_state, gather, values, next, policy),
            Layout::Padded(fixed) if fixed.width == 4 => self.sweep_block_fixed::<4, V>(fixed, first_state, gather, values, next, policy),
            Layout::Padded(fixed) => self.sweep_block_fixed::<8, V>(fixed, first_state, gather, values, next, policy),
            Layout::Masked(masked) if masked.width == 4 => self.sweep_block_masked::<4, V>(masked, first_state, gather, values, next, policy),
            Layout::Masked(masked) => self.sweep_block_masked::<8, V>(masked, first_state, gather, values, next, policy),
            Layout::Csr => self.sweep_block_csr(first_state, gather, values, next, policy),
        }
    }

    /// [`PackedMdp::sweep_block_fixed`] over rows interleaved [`LANES`] at a time: lane `j` of
    /// `acc` sums row `a + j` in its own entry order, so every sum equals the CSR layout's.
    fn sweep_block_interleaved<const W: usize, V: Probability>(
        &self,
        fixed: &FixedWidthRows<P>,
        first_state: usize,
        gather: &[V],
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
    ) -> SweepDelta {
        let n_actions = self.n_actions;
        let gamma = self.discount;
        let full = n_actions / LANES * LANES;
        let mut max_delta = f64::NEG_INFINITY;
        let mut min_delta = f64::INFINITY;
        let first_row = first_state * n_actions;
        let last_row = first_row + next.len() * n_actions;
        let successors = &fixed.successors[first_row * W..last_row * W];
        let probabilities = &fixed.probabilities[first_row * W..last_row * W];
        let rewards = &self.rewards[first_row..last_row];
        let state_len = n_actions * W;
        let blocks = successors.chunks_exact(state_len).zip(probabilities.chunks_exact(state_len)).zip(rewards.chunks_exact(n_actions));
        for (local, (((cols, probs), state_rewards), (next_value, best_action))) in blocks.zip(next.iter_mut().zip(policy.iter_mut())).enumerate() {
            let mut best = f64::NEG_INFINITY;
            let mut best_idx = 0u32;
            let (group_cols, rest_cols) = cols.split_at(full * W);
            let (group_probs, rest_probs) = probs.split_at(full * W);
            for (group, ((gc, gp), gr)) in
                group_cols.chunks_exact(LANES * W).zip(group_probs.chunks_exact(LANES * W)).zip(state_rewards[..full].chunks_exact(LANES)).enumerate()
            {
                let mut acc = [0.0f64; LANES];
                for (kc, kp) in gc.chunks_exact(LANES).zip(gp.chunks_exact(LANES)) {
                    for j in 0..LANES {
                        acc[j] += kp[j].to_f64() * gather[kc[j] as usize].to_f64();
                    }
                }
                for j in 0..LANES {
                    let q = gr[j] + gamma * acc[j];
                    if q > best {
                        best = q;
                        best_idx = (group * LANES + j) as u32;
                    }
                }
            }
            for (offset, ((row_cols, row_probs), reward)) in rest_cols.chunks_exact(W).zip(rest_probs.chunks_exact(W)).zip(&state_rewards[full..]).enumerate() {
                let mut acc = 0.0;
                for k in 0..W {
                    acc += row_probs[k].to_f64() * gather[row_cols[k] as usize].to_f64();
                }
                let q = reward + gamma * acc;
                if q > best {
                    best = q;
                    best_idx = (full + offset) as u32;
                }
            }
            let change = best - values[first_state + local];
            max_delta = max_delta.max(change);
            min_delta = min_delta.min(change);
            *next_value = best;
            *best_action = best_idx;
        }
        SweepDelta { max: max_delta, min: min_delta }
    }

    /// [`PackedMdp::sweep_block_csr`] reading `W` entries from each row's start, the ones past
    /// the row's end (the next rows' entries, already on their way into cache) with probability
    /// 0: they add exactly `0.0`, so every sum equals the CSR layout's. States whose last row
    /// ends within `W` entries of the array's end take the plain loop.
    fn sweep_block_masked<const W: usize, V: Probability>(
        &self,
        masked: &MaskedRows,
        first_state: usize,
        gather: &[V],
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
    ) -> SweepDelta {
        let n_actions = self.n_actions;
        let gamma = self.discount;
        let nnz = self.successors.len();
        let mut max_delta = f64::NEG_INFINITY;
        let mut min_delta = f64::INFINITY;
        let first_row = first_state * n_actions;
        let last_row = first_row + next.len() * n_actions;
        let lens = masked.row_len[first_row..last_row].chunks_exact(n_actions);
        let rewards = self.rewards[first_row..last_row].chunks_exact(n_actions);
        for (local, ((state_lens, state_rewards), (next_value, best_action))) in lens.zip(rewards).zip(next.iter_mut().zip(policy.iter_mut())).enumerate() {
            let state = first_state + local;
            let mut offset = masked.state_ptr[state] as usize;
            let mut best = f64::NEG_INFINITY;
            let mut best_idx = 0u32;
            if masked.state_ptr[state + 1] as usize + W <= nnz {
                for (action, (len, reward)) in state_lens.iter().zip(state_rewards).enumerate() {
                    let len = *len as usize;
                    let row_cols = &self.successors[offset..offset + W];
                    let row_probs = &self.probabilities[offset..offset + W];
                    let mut acc = 0.0;
                    for k in 0..W {
                        // All ones for k < len, else zero: a bit mask, not a branch the
                        // predictor would miss once per row.
                        let keep = u64::from(k < len).wrapping_neg();
                        let p = f64::from_bits(row_probs[k].to_f64().to_bits() & keep);
                        acc += p * gather[row_cols[k] as usize].to_f64();
                    }
                    offset += len;
                    let q = reward + gamma * acc;
                    if q > best {
                        best = q;
                        best_idx = action as u32;
                    }
                }
            } else {
                for (action, (len, reward)) in state_lens.iter().zip(state_rewards).enumerate() {
                    let end = offset + *len as usize;
                    let acc = row_sum(&self.successors[offset..end], &self.probabilities[offset..end], gather);
                    offset = end;
                    let q = reward + gamma * acc;
                    if q > best {
                        best = q;
                        best_idx = action as u32;
                    }
                }
            }
            let change = best - values[state];
            max_delta = max_delta.max(change);
            min_delta = min_delta.min(change);
            *next_value = best;
            *best_action = best_idx;
        }
        SweepDelta { max: max_delta, min: min_delta }
    }

    /// [`PackedMdp::sweep_block_csr`] over rows padded to `W` entries.
    fn sweep_block_fixed<const W: usize, V: Probability>(
        &self,
        fixed: &FixedWidthRows<P>,
        first_state: usize,
        gather: &[V],
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
    ) -> SweepDelta {
        let n_actions = self.n_actions;
        let gamma = self.discount;
        let mut max_delta = f64::NEG_INFINITY;
        let mut min_delta = f64::INFINITY;
        let first_row = first_state * n_actions;
        let last_row = first_row + next.len() * n_actions;
        let successors = &fixed.successors[first_row * W..last_row * W];
        let probabilities = &fixed.probabilities[first_row * W..last_row * W];
        let rewards = &self.rewards[first_row..last_row];
        let state_len = n_actions * W;
        let blocks = successors.chunks_exact(state_len).zip(probabilities.chunks_exact(state_len)).zip(rewards.chunks_exact(n_actions));
        for (local, (((cols, probs), state_rewards), (next_value, best_action))) in blocks.zip(next.iter_mut().zip(policy.iter_mut())).enumerate() {
            let mut best = f64::NEG_INFINITY;
            let mut best_idx = 0u32;
            for (action, ((row_cols, row_probs), reward)) in cols.chunks_exact(W).zip(probs.chunks_exact(W)).zip(state_rewards).enumerate() {
                let mut acc = 0.0;
                for k in 0..W {
                    acc += row_probs[k].to_f64() * gather[row_cols[k] as usize].to_f64();
                }
                let q = reward + gamma * acc;
                if q > best {
                    best = q;
                    best_idx = action as u32;
                }
            }
            let change = best - values[first_state + local];
            max_delta = max_delta.max(change);
            min_delta = min_delta.min(change);
            *next_value = best;
            *best_action = best_idx;
        }
        SweepDelta { max: max_delta, min: min_delta }
    }

    /// Sweeps the states `first_state..first_state + next.len()` over the CSR rows.
    fn sweep_block_csr<V: Probability>(&self, first_state: usize, gather: &[V], values: &[f64], next: &mut [f64], policy: &mut [u32]) -> SweepDelta {
        let n_actions = self.n_actions;
        let gamma = self.discount;
        let mut max_delta = f64::NEG_INFINITY;
        let mut min_delta = f64::INFINITY;
        let first_row = first_state * n_actions;
        let last_row = first_row + next.len() * n_actions;
        let ptr = &self.row_ptr[first_row..=last_row];
        let rewards = &self.rewards[first_row..last_row];
        for (local, (next_value, best_action)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
            let mut best = f64::NEG_INFINITY;
            let mut best_idx = 0u32;
            let rows = local * n_actions..(local + 1) * n_actions;
            for (action, row) in rows.enumerate() {
                let (lo, hi) = (ptr[row] as usize, ptr[row + 1] as usize);
                let acc = row_sum(&self.successors[lo..hi], &self.probabilities[lo..hi], gather);
                let q = rewards[row] + gamma * acc;
                if q > best {
                    best = q;
                    best_idx = action as u32;
                }
            }
            let change = best - values[first_state + local];
            max_delta = max_delta.max(change);
            min_delta = min_delta.min(change);
            *next_value = best;
            *best_action = best_idx;
        }
        SweepDelta { max: max_delta, min: min_delta }
    }
}

impl<P: Probability> FixedWidthRows<P> {
    /// The padded copy of the rows, or `None` when some row has more than 8 entries. With
    /// `lanes > 1` each state's first `n_actions / lanes * lanes` rows are stored in groups of
    /// `lanes`, entry `k` of row `j` of a group at `k * lanes + j`; the rest as with `lanes = 1`.
    fn build(row_ptr: &[u32], successors: &[u32], probabilities: &[P], n_actions: usize, lanes: usize) -> Option<Self> {
        let width = row_width(row_ptr)?;
        let n_rows = row_ptr.len() - 1;
        let full = n_actions / lanes * lanes;
        let mut padded_successors = vec![0u32; n_rows * width];
        let mut padded_probabilities = vec![P::from_f64(0.0); n_rows * width];
        for row in 0..n_rows {
            let (state, action) = (row / n_actions, row % n_actions);
            let base = state * n_actions * width;
            let (start, stride) = if action < full {
                (base + (action / lanes) * lanes * width + action % lanes, lanes)
            } else {
                (base + action * width, 1)
            };
            let (lo, hi) = (row_ptr[row] as usize, row_ptr[row + 1] as usize);
            for (k, entry) in (lo..hi).enumerate() {
                padded_successors[start + k * stride] = successors[entry];
                padded_probabilities[start + k * stride] = probabilities[entry];
            }
        }
        Some(FixedWidthRows { width, lanes, successors: padded_successors, probabilities: padded_probabilities })
    }
}

/// `sum_k probabilities[k] · values[successors[k]]` over one row, in storage order.
#[inline(always)]
fn row_sum<P: Probability, V: Probability>(successors: &[u32], probabilities: &[P], values: &[V]) -> f64 {
    let mut acc = 0.0;
    for (col, p) in successors.iter().zip(probabilities) {
        acc += p.to_f64() * values[*col as usize].to_f64();
    }
    acc
}

/// The transitions of one block of consecutive states of a random model.
struct RandomBlock {
    row_len: Vec<u32>,
    successors: Vec<u32>,
    probabilities: Vec<f64>,
    rewards: Vec<f64>,
}

fn random_block(config: &RandomMdpConfig, first_state: usize) -> RandomBlock {
    let last_state = (first_state + STATES_PER_TASK).min(config.n_states);
    let n_rows = (last_state - first_state) * config.n_actions;
    let mut block = RandomBlock {
        row_len: Vec::with_capacity(n_rows),
        successors: Vec::with_capacity(n_rows * (config.min_successors + config.max_successors) / 2),
        probabilities: Vec::with_capacity(n_rows * (config.min_successors + config.max_successors) / 2),
        rewards: Vec::with_capacity(n_rows),
    };
    let mut chosen: Vec<u32> = Vec::with_capacity(config.max_successors);
    let mut weights: Vec<f64> = Vec::with_capacity(config.max_successors);
    for state in first_state..last_state {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(config.seed, state as u64));
        for _ in 0..config.n_actions {
            let k = rng.random_range(config.min_successors..=config.max_successors);
            chosen.clear();
            while chosen.len() < k {
                let candidate = rng.random_range(0..config.n_states) as u32;
                if !chosen.contains(&candidate) {
                    chosen.push(candidate);
                }
            }
            chosen.sort_unstable();
            weights.clear();
            weights.extend((0..k).map(|_| 1.0 - rng.random::<f64>()));
            let total: f64 = weights.iter().sum();
            block.row_len.push(k as u32);
            block.successors.extend_from_slice(&chosen);
            block.probabilities.extend(weights.iter().map(|w| w / total));
            block.rewards.push(rng.random::<f64>());
        }
    }
    block
}

fn checked_rows(n_states: usize, n_actions: usize) -> Result<usize> {
    if n_states == 0 || n_actions == 0 {
        return Err(Error::InvalidConfig(format!("a model needs states and actions, got {n_states} states and {n_actions} actions")));
    }
    if n_states > u32::MAX as usize {
        return Err(Error::InvalidConfig(format!("{n_states} states exceed the u32 index range")));
    }
    n_states
        .checked_mul(n_actions)
        .ok_or_else(|| Error::InvalidConfig(format!("{n_states} states times {n_actions} actions overflow")))
}

fn check_discount(discount: f64) -> Result<()> {
    if !(0.0..1.0).contains(&discount) {
        return Err(Error::InvalidConfig(format!("discount {discount} outside [0, 1)")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(seed: u64) -> PackedMdp {
        PackedMdp::random(&RandomMdpConfig {
            n_states: 50,
            n_actions: 3,
            min_successors: 1,
            max_successors: 4,
            discount: 0.9,
            seed,
        })
        .unwrap()
    }

    /// Plain dense value iteration on the same model, one action at a time, as a reference.
    fn dense_sweep(model: &PackedMdp, values: &[f64]) -> (Vec<f64>, Vec<u32>) {
        let mut next = vec![f64::NEG_INFINITY; model.n_states()];
        let mut policy = vec![0; model.n_states()];
        for a in 0..model.n_actions() {
            for s in 0..model.n_states() {
                let (cols, ps) = model.successors(s, a);
                let q = model.reward(s, a) + model.discount() * cols.iter().zip(ps).map(|(c, p)| p * values[*c as usize]).sum::<f64>();
                if q > next[s] {
                    next[s] = q;
                    policy[s] = a as u32;
                }
            }
        }
        (next, policy)
    }

    #[test]
    fn random_models_are_stochastic_and_reproducible() {
        let model = small(3);
        assert_eq!(model, small(3));
        assert_ne!(model, small(4));
        for s in 0..model.n_states() {
            for a in 0..model.n_actions() {
                let (cols, ps) = model.successors(s, a);
                assert!((1..=4).contains(&cols.len()));
                assert!(cols.windows(2).all(|w| w[0] < w[1]));
                assert!((ps.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                assert!((0.0..1.0).contains(&model.reward(s, a)));
            }
        }
        // Validation accepts what the generator wrote.
        let rebuilt = PackedMdp::from_state_major(
            50,
            3,
            0.9,
            model.row_ptr().iter().map(|x| u64::from(*x)).collect(),
            model.successor_indices().to_vec(),
            model.probabilities().to_vec(),
            model.rewards().to_vec(),
        )
        .unwrap();
        assert_eq!(rebuilt, model);
    }

    #[test]
    fn sweep_matches_a_dense_reference() {
        let model = small(1);
        let values: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let (expected, expected_policy) = dense_sweep(&model, &values);
        let mut next = vec![0.0; 50];
        let mut policy = vec![0; 50];
        let delta = model.sweep(&values, &mut next, &mut policy).unwrap();
        assert_eq!(next, expected);
        assert_eq!(policy, expected_policy);
        let changes: Vec<f64> = next.iter().zip(&values).map(|(n, v)| n - v).collect();
        assert_eq!(delta.max, changes.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
        assert_eq!(delta.min, changes.iter().cloned().fold(f64::INFINITY, f64::min));
    }

    #[test]
    fn fixed_width_and_csr_layouts_sweep_alike() {
        // 1-4 successors: width 4; 5-8: width 8; 6-12: CSR. Each equals the dense reference.
        for (lo, hi, width) in [(1, 4, Some(4)), (5, 8, Some(8)), (6, 12, None)] {
            let model = PackedMdp::random(&RandomMdpConfig {
                n_states: 40,
                // 6 actions: one interleaved group of 4 and 2 plain rows per state.
                n_actions: 6,
                min_successors: lo,
                max_successors: hi,
                discount: 0.9,
                seed: 8,
            })
            .unwrap();
            let padded = model.clone().with_layout(RowLayout::Padded);
            match &padded.layout {
                Layout::Padded(fixed) => assert_eq!(Some(fixed.width), width),
                _ => assert_eq!(width, None),
            }
            let values: Vec<f64> = (0..40).map(|i| (i as f64 * 0.91).cos()).collect();
            let (expected, expected_policy) = dense_sweep(&model, &values);
            let (mut next, mut policy) = (vec![0.0; 40], vec![0; 40]);
            model.sweep(&values, &mut next, &mut policy).unwrap();
            assert_eq!(next, expected, "successors {lo}-{hi}");
            assert_eq!(policy, expected_policy, "successors {lo}-{hi}");
            for layout in [RowLayout::Csr, RowLayout::Padded, RowLayout::Masked, RowLayout::Interleaved] {
                let other = model.clone().with_layout(layout);
                let (mut other_next, mut other_policy) = (vec![0.0; 40], vec![0; 40]);
                other.sweep(&values, &mut other_next, &mut other_policy).unwrap();
                assert_eq!((&other_next, &other_policy), (&next, &policy), "{layout:?}");
            }
        }
    }

    #[test]
    fn sup_norm_rule_meets_its_bound() {
        let model = small(2);
        let eps = 1e-6;
        let sol = model.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: eps }, max_iterations: 10_000 }).unwrap();
        assert!(sol.converged);
        // A much tighter run stands in for V*; its own bound is below 1e-12.
        let exact = model.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-13 }, max_iterations: 10_000 }).unwrap();
        let err = sol.values.iter().zip(&exact.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err <= eps * 0.9 / 0.1, "error {err} above the eq. (2.21) bound");
        assert!(err <= sol.bound + 1e-12, "error {err} above the a-posteriori bound {}", sol.bound);
        // The span rule stops earlier, its midpoint values are within their bound of V*.
        let span = model.value_iteration(&SweepConfig { stopping: StoppingRule::Span { epsilon: 1e-3 }, max_iterations: 10_000 }).unwrap();
        assert!(span.iterations < sol.iterations);
        let (mid, mid_bound) = span.midpoint_values();
        let mid_err = mid.iter().zip(&exact.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(mid_err <= mid_bound + 1e-12, "midpoint error {mid_err} above {mid_bound}");
    }

    #[test]
    fn action_major_round_trip_and_f32() {
        let model = small(5);
        let (n, m) = (model.n_states(), model.n_actions());
        let mut ptr = vec![0u64];
        let mut cols = Vec::new();
        let mut ps = Vec::new();
        for a in 0..m {
            for s in 0..n {
                let (c, p) = model.successors(s, a);
                cols.extend_from_slice(c);
                ps.extend_from_slice(p);
                ptr.push(cols.len() as u64);
            }
        }
        let rebuilt = PackedMdp::from_action_major(n, m, 0.9, &ptr, &cols, &ps, model.rewards().to_vec()).unwrap();
        assert_eq!(rebuilt, model);
        let config = SweepConfig { stopping: StoppingRule::SupNorm { epsilon: 1e-10 }, max_iterations: 10_000 };
        let (v64, v32) = (model.value_iteration(&config).unwrap(), model.to_f32().value_iteration(&config).unwrap());
        let diff = v64.values.iter().zip(&v32.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(diff < 1e-4 && diff > 0.0, "f32 rounding moved values by {diff}");
    }

    #[test]
    fn agrees_with_the_reference_value_iteration() {
        let model = PackedMdp::random(&RandomMdpConfig {
            n_states: 300,
            n_actions: 5,
            min_successors: 4,
            max_successors: 8,
            discount: 0.95,
            seed: 11,
        })
        .unwrap();
        let mdp = model.to_discounted().unwrap();
        assert_eq!(PackedMdp::from_discounted(&mdp).unwrap(), model);
        let eps = 1e-8;
        let reference = crate::reference_value_iteration(&mdp, &crate::ValueIterationConfig { epsilon: eps, max_iterations: 100_000 }, &|_, _| {}).unwrap();
        let fast = model.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon: eps }, max_iterations: 100_000 }).unwrap();
        assert_eq!(fast.iterations, reference.iterations);
        let diff = fast.values.iter().zip(reference.values.values()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert_eq!(diff, 0.0, "values differ by {diff}");
        let policy: Vec<usize> = fast.policy.iter().map(|a| *a as usize).collect();
        assert_eq!(policy, reference.policy.actions());
        assert!((fast.bound - reference.bound).abs() <= 1e-12);
    }

    #[test]
    fn bad_models_are_rejected_with_the_offending_row() {
        let err = PackedMdp::from_state_major(2, 1, 0.9, vec![0, 1, 2], vec![0, 1], vec![0.5, 1.0], vec![0.0, 0.0]).unwrap_err();
        assert_eq!(err.to_string(), "invalid sparse matrix: state 0 action 0: probabilities sum to 0.5, not 1 (tolerance 1e-9)");
        let err = PackedMdp::from_state_major(2, 1, 0.9, vec![0, 1, 2], vec![0, 2], vec![1.0, 1.0], vec![0.0, 0.0]).unwrap_err();
        assert_eq!(err.to_string(), "invalid sparse matrix: state 1 action 0: successor 2 out of range 0..2");
        let err = PackedMdp::from_state_major(1, 1, 1.0, vec![0, 1], vec![0], vec![1.0], vec![0.0]).unwrap_err();
        assert_eq!(err.to_string(), "invalid solver option: discount 1 outside [0, 1)");
        let err = PackedMdp::from_state_major(1, 1, 0.5, vec![0, 1], vec![0], vec![1.0], vec![f64::NAN]).unwrap_err();
        assert_eq!(err.to_string(), "invalid sparse matrix: state 0 action 0: reward NaN is not finite");
    }
}
