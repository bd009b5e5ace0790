//! The witness linear program of alpha-vector pruning, solved by a small dense simplex.
//!
//! Given a vector `w` and a set `D`, the program
//!
//! ```text
//! maximize δ  subject to  b·(u − w) + δ ≤ 0  for every u ∈ D,   Σ_s b(s) ≤ 1,   b ≥ 0,  δ ≥ 0
//! ```
//!
//! has the origin as a feasible basis (every right-hand side is 0 or 1), so no phase one is needed.
//! Its optimum is `δ* = max(0, max_{b ∈ Δ(S)} min_{u ∈ D} b·(w − u))`: when `δ* > 0` the optimal `b`
//! sums to 1 (scaling `b` up would increase δ), so it is a belief at which `w` beats every vector
//! of `D` by `δ*` (a witness).
//!
//! Deviation: the thesis does not prescribe a solver. We use our own dense tableau simplex with
//! Bland's rule (which cannot cycle on these degenerate programs) rather than a crate: the programs
//! have `S + 1` variables and `|D| + 1` constraints, and the maintained pure-Rust LP crates
//! (microlp 0.x, a fork of minilp) warn that they may cycle or panic on hard problems.

use crate::error::{Error, Result};

/// Pivot elements below this magnitude are treated as zero.
const PIVOT_EPS: f64 = 1e-12;

/// The optimum of the witness program.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Witness {
    /// `δ*`, at least 0.
    pub delta: f64,
    /// The optimal `b`, normalised to a belief when it is not zero (else uniform).
    pub belief: Vec<f64>,
}

/// Solves the witness program for `w` against `others` (which must not be empty).
pub(crate) fn find_witness(w: &[f64], others: &[&[f64]]) -> Result<Witness> {
    let n_states = w.len();
    let n_vars = n_states + 1;
    let n_rows = others.len() + 1;
    let width = n_vars + n_rows + 1;
    let rhs_col = width - 1;
    let mut tab = vec![0.0; (n_rows + 1) * width];
    for (i, u) in others.iter().enumerate() {
        let row = &mut tab[i * width..(i + 1) * width];
        for s in 0..n_states {
            row[s] = u[s] - w[s];
        }
        row[n_states] = 1.0;
        row[n_vars + i] = 1.0;
    }
    {
        let i = n_rows - 1;
        let row = &mut tab[i * width..(i + 1) * width];
        row[..n_states].iter_mut().for_each(|x| *x = 1.0);
        row[n_vars + i] = 1.0;
        row[rhs_col] = 1.0;
    }
    // Objective row: z − δ = 0.
    tab[n_rows * width + n_states] = -1.0;
    let mut basis: Vec<usize> = (0..n_rows).map(|i| n_vars + i).collect();
    let max_pivots = 50 * (n_rows + n_vars) + 1000;
    let mut pivots = 0;
    loop {
        // Bland's rule: the lowest-index improving column that has a ratio test. The program is
        // bounded (δ ≤ max |u − w|), so an improving column without a positive entry is rounding
        // noise and is skipped rather than reported as unboundedness.
        let mut step = None;
        for enter in 0..n_vars + n_rows {
            if tab[n_rows * width + enter] >= -PIVOT_EPS {
                continue;
            }
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..n_rows {
                let a = tab[i * width + enter];
                if a > PIVOT_EPS {
                    let ratio = tab[i * width + rhs_col] / a;
                    let better = match leave {
                        None => true,
                        Some((l, best)) => {
                            ratio < best - PIVOT_EPS || (ratio <= best + PIVOT_EPS && basis[i] < basis[l])
                        }
                    };
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            if let Some((leave, _)) = leave {
                step = Some((enter, leave));
                break;
            }
        }
        let Some((enter, leave)) = step else {
            break;
        };
        pivot(&mut tab, width, n_rows + 1, leave, enter);
        basis[leave] = enter;
        pivots += 1;
        if pivots > max_pivots {
            return Err(Error::PomdpSolver(format!("witness linear program did not finish in {max_pivots} pivots")));
        }
    }
    let mut x = vec![0.0; n_vars];
    for (i, &var) in basis.iter().enumerate() {
        if var < n_vars {
            x[var] = tab[i * width + rhs_col].max(0.0);
        }
    }
    let delta = x[n_states];
    let mut belief = x[..n_states].to_vec();
    let sum: f64 = belief.iter().sum();
    if sum > PIVOT_EPS {
        belief.iter_mut().for_each(|p| *p /= sum);
    } else {
        belief = vec![1.0 / n_states as f64; n_states];
    }
    Ok(Witness { delta, belief })
}

fn pivot(tab: &mut [f64], width: usize, n_rows_total: usize, row: usize, col: usize) {
    let p = tab[row * width + col];
    for j in 0..width {
        tab[row * width + j] /= p;
    }
    let pivot_row: Vec<f64> = tab[row * width..(row + 1) * width].to_vec();
    for i in 0..n_rows_total {
        if i == row {
            continue;
        }
        let factor = tab[i * width + col];
        if factor != 0.0 {
            for j in 0..width {
                tab[i * width + j] -= factor * pivot_row[j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn witness_of_a_vector_that_beats_the_set_in_the_middle() {
        // Two states; D = {(1, 0), (0, 1)}; w = (0.6, 0.6) beats both at b = (0.5, 0.5) by 0.1.
        let d: [&[f64]; 2] = [&[1.0, 0.0], &[0.0, 1.0]];
        let res = find_witness(&[0.6, 0.6], &d).unwrap();
        assert!((res.delta - 0.1).abs() < 1e-12, "{res:?}");
        assert!((res.belief[0] - 0.5).abs() < 1e-12);
        // w = (0.4, 0.4) is dominated by the upper envelope everywhere: no witness.
        let res = find_witness(&[0.4, 0.4], &d).unwrap();
        assert!(res.delta.abs() < 1e-12, "{res:?}");
    }

    #[test]
    fn witness_at_a_corner() {
        let d: [&[f64]; 1] = [&[0.0, 0.0, 0.0]];
        let res = find_witness(&[-1.0, 2.0, -3.0], &d).unwrap();
        assert!((res.delta - 2.0).abs() < 1e-12);
        assert!((res.belief[1] - 1.0).abs() < 1e-12);
    }
}
