//! [`RowLayout::Grouped`](super::RowLayout::Grouped): each state's rows stored grouped by their
//! number of successors, so that the sweep runs one fixed-length, fully unrolled loop per group.
//!
//! The padded layout spends a multiply-add and 12 bytes on every padding entry (a quarter of the
//! entries of the benchmark's 4-8-successor models), and plain CSR pays a mispredicted loop exit
//! on most rows; grouping by length needs neither. The rows of a state are reordered, never
//! changed: each row is still summed in its own storage order, and the maximum over actions
//! breaks ties by the lowest action index, so a sweep returns exactly what the CSR sweep returns.

use super::{PackedMdp, Probability, SweepDelta};

/// Longest row the grouped layout stores (longer rows leave the model in CSR).
pub(super) const MAX_GROUPED_LEN: usize = 8;

/// The grouped copy of a model's rows (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct GroupedRows<P: Probability> {
    /// Rows of length `1..=8` of each state: `groups[s * 8 + len - 1]`.
    groups: Vec<u16>,
    /// Action of each stored row (state-major; by length, then action, within a state).
    actions: Vec<u16>,
    /// Reward of each stored row.
    rewards: Vec<f64>,
    successors: Vec<u32>,
    probabilities: Vec<P>,
}

impl<P: Probability> GroupedRows<P> {
    /// The grouped copy, or `None` when some row is longer than 8 or there are more than
    /// 65,536 actions.
    pub(super) fn build(row_ptr: &[u32], successors: &[u32], probabilities: &[P], rewards: &[f64], n_actions: usize) -> Option<Self> {
        if n_actions > usize::from(u16::MAX) + 1 || row_ptr.windows(2).any(|w| (w[1] - w[0]) as usize > MAX_GROUPED_LEN) {
            return None;
        }
        let n_rows = row_ptr.len() - 1;
        let n_states = n_rows.checked_div(n_actions).unwrap_or(0);
        let mut grouped = GroupedRows {
            groups: vec![0; n_states * MAX_GROUPED_LEN],
            actions: Vec::with_capacity(n_rows),
            rewards: Vec::with_capacity(n_rows),
            successors: Vec::with_capacity(successors.len()),
            probabilities: Vec::with_capacity(probabilities.len()),
        };
        let mut order: Vec<usize> = Vec::with_capacity(n_actions);
        for state in 0..n_states {
            let base = state * n_actions;
            let len = |a: usize| (row_ptr[base + a + 1] - row_ptr[base + a]) as usize;
            order.clear();
            // Empty rows (an action with no successors cannot come from a validated model) would
            // need a group of their own; leave such models in CSR.
            if (0..n_actions).any(|a| len(a) == 0) {
                return None;
            }
            order.extend(0..n_actions);
            order.sort_by_key(|&a| (len(a), a));
            for &a in &order {
                let (lo, hi) = (row_ptr[base + a] as usize, row_ptr[base + a + 1] as usize);
                grouped.groups[state * MAX_GROUPED_LEN + hi - lo - 1] += 1;
                grouped.actions.push(a as u16);
                grouped.rewards.push(rewards[base + a]);
                grouped.successors.extend_from_slice(&successors[lo..hi]);
                grouped.probabilities.extend_from_slice(&probabilities[lo..hi]);
            }
        }
        Some(grouped)
    }

    /// Stored entries (non-zeros) plus the bookkeeping bytes one sweep reads: a `u16` action and
    /// an `f64` reward per row, eight `u16` group sizes per state.
    pub(super) fn bytes_per_sweep(&self) -> u64 {
        let entries = self.successors.len() as u64 * (4 + std::mem::size_of::<P>() as u64);
        entries + self.actions.len() as u64 * (2 + 8) + self.groups.len() as u64 * 2
    }
}

impl<P: Probability> PackedMdp<P> {
    /// The plain sweep over the states `first_state..first_state + next.len()`, reading the
    /// grouped rows (`first_entry` = `row_ptr[first_state * A]`, where the block's entries start).
    pub(super) fn sweep_block_grouped<V: Probability>(
        &self,
        grouped: &GroupedRows<P>,
        first_state: usize,
        gather: &[V],
        values: &[f64],
        next: &mut [f64],
        policy: &mut [u32],
    ) -> SweepDelta {
        let n_actions = self.n_actions;
        let gamma = self.discount;
        let mut entry = self.row_ptr[first_state * n_actions] as usize;
        let mut row = first_state * n_actions;
        let mut delta = SweepDelta { max: f64::NEG_INFINITY, min: f64::INFINITY };
        for (local, (out, best_action)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
            let state = first_state + local;
            let mut best = Best { q: f64::NEG_INFINITY, action: u16::MAX };
            let groups = &grouped.groups[state * MAX_GROUPED_LEN..(state + 1) * MAX_GROUPED_LEN];
            for (len_minus_one, &rows) in groups.iter().enumerate() {
                let rows = usize::from(rows);
                if rows == 0 {
                    continue;
                }
                let (e, r) = (entry, row);
                match len_minus_one + 1 {
                    1 => group::<1, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    2 => group::<2, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    3 => group::<3, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    4 => group::<4, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    5 => group::<5, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    6 => group::<6, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    7 => group::<7, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                    _ => group::<8, P, V>(grouped, e, r, rows, gamma, gather, &mut best),
                }
                entry += rows * (len_minus_one + 1);
                row += rows;
            }
            let change = best.q - values[state];
            delta.max = delta.max.max(change);
            delta.min = delta.min.min(change);
            *out = best.q;
            *best_action = u32::from(best.action);
        }
        delta
    }
}

/// The running maximum of a state's Q values and its lowest maximising action.
struct Best {
    q: f64,
    action: u16,
}

/// `rows` consecutive rows of `L` entries from entry `entry` and stored row `row` on.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn group<const L: usize, P: Probability, V: Probability>(grouped: &GroupedRows<P>, entry: usize, row: usize, rows: usize, gamma: f64, gather: &[V], best: &mut Best) {
    let cols = &grouped.successors[entry..entry + rows * L];
    let probs = &grouped.probabilities[entry..entry + rows * L];
    let rewards = &grouped.rewards[row..row + rows];
    let actions = &grouped.actions[row..row + rows];
    for (((c, p), reward), &action) in cols.chunks_exact(L).zip(probs.chunks_exact(L)).zip(rewards).zip(actions) {
        let mut acc = 0.0;
        for k in 0..L {
            acc += p[k].to_f64() * gather[c[k] as usize].to_f64();
        }
        let q = reward + gamma * acc;
        // Rows are not in action order: ties go to the lowest action, as in the CSR sweep.
        if q > best.q || (q == best.q && action < best.action) {
            best.q = q;
            best.action = action;
        }
    }
}
