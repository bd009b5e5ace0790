//! Alpha-vectors, piecewise-linear convex value functions, exact pruning and the belief policy.
//!
//! The value functions of thesis eqs. (2.47) and (2.52) are maxima of finitely many linear
//! functions of the belief, `V(ρ) = max_α α·ρ`, each alpha-vector tagged with the action whose
//! conditional plan it is the value of.

use crate::error::Result;
use crate::pomdp::belief::dot;
use crate::pomdp::lp::find_witness;

/// One linear piece `α·ρ` of a value function and the first action of its plan.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaVector {
    /// The action taken at a belief where this vector is maximal.
    pub action: usize,
    /// `α(s)` for every state.
    pub values: Vec<f64>,
}

impl AlphaVector {
    /// `α·ρ`.
    #[must_use]
    pub fn value(&self, belief: &[f64]) -> f64 {
        dot(&self.values, belief)
    }
}

/// A piecewise-linear convex value function `V(ρ) = max_α α·ρ` over a non-empty set of
/// alpha-vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaSet {
    vectors: Vec<AlphaVector>,
}

impl AlphaSet {
    /// Wraps `vectors`; an empty set is [`crate::Error::PomdpSolver`].
    pub fn new(vectors: Vec<AlphaVector>) -> Result<Self> {
        if vectors.is_empty() {
            return Err(crate::Error::PomdpSolver("a value function needs at least one alpha-vector".into()));
        }
        Ok(AlphaSet { vectors })
    }

    /// The alpha-vectors.
    #[must_use]
    pub fn vectors(&self) -> &[AlphaVector] {
        &self.vectors
    }

    /// Number of alpha-vectors.
    #[must_use]
    pub fn len(&self) -> usize {
        self.vectors.len()
    }

    /// Always false: a value function has at least one vector.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// `V(ρ) = max_α α·ρ`.
    #[must_use]
    pub fn value(&self, belief: &[f64]) -> f64 {
        self.best(belief).value(belief)
    }

    /// The maximising alpha-vector at `belief` (the first on ties).
    #[must_use]
    pub fn best(&self, belief: &[f64]) -> &AlphaVector {
        let mut best = &self.vectors[0];
        let mut best_value = best.value(belief);
        for v in &self.vectors[1..] {
            let x = v.value(belief);
            if x > best_value {
                best = v;
                best_value = x;
            }
        }
        best
    }

    /// `sup_{ρ ∈ Δ(S)} |V(ρ) − W(ρ)|` for two piecewise-linear convex functions, computed exactly
    /// with one witness program per vector (the left side of thesis eq. (2.53)).
    pub fn sup_distance(&self, other: &AlphaSet) -> Result<f64> {
        Ok(one_sided_sup(self, other)?.max(one_sided_sup(other, self)?))
    }
}

/// `max(0, sup_ρ V(ρ) − W(ρ))`.
fn one_sided_sup(v: &AlphaSet, w: &AlphaSet) -> Result<f64> {
    let others: Vec<&[f64]> = w.vectors.iter().map(|a| a.values.as_slice()).collect();
    let mut sup: f64 = 0.0;
    for a in &v.vectors {
        sup = sup.max(find_witness(&a.values, &others)?.delta);
    }
    Ok(sup)
}

/// Pruning tolerance for a set whose entries are at most `scale` in magnitude.
pub(crate) fn tolerance(scale: f64) -> f64 {
    1e-10 * scale.max(1.0)
}

/// Removes every vector that is not strictly maximal at some belief: the parsimonious
/// representation of the upper envelope.
///
/// First pointwise-dominated vectors and duplicates go, then Lark's filtering algorithm
/// (White 1991; Cassandra, Littman and Zhang 1997) solves one witness program per remaining
/// candidate. A candidate survives only if it beats the kept set by more than `1e-10 · max(1, max|α|)`
/// at some belief, so the pruned set equals the envelope up to that tolerance, no more.
pub fn prune(vectors: Vec<AlphaVector>) -> Result<Vec<AlphaVector>> {
    if vectors.len() <= 1 {
        return Ok(vectors);
    }
    let scale = vectors.iter().flat_map(|v| v.values.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = tolerance(scale);
    let mut candidates = pointwise_filter(vectors, tol);
    if candidates.len() <= 1 {
        return Ok(candidates);
    }
    let n_states = candidates[0].values.len();
    let mut kept: Vec<AlphaVector> = Vec::new();
    // Seed with the best vector at every corner of the simplex.
    for s in 0..n_states {
        if candidates.is_empty() {
            break;
        }
        let mut corner = vec![0.0; n_states];
        corner[s] = 1.0;
        let idx = best_lexicographic(&candidates, &corner, tol);
        let best = candidates.swap_remove(idx);
        if !kept.iter().any(|k| k.values == best.values) {
            kept.push(best);
        }
    }
    while let Some(candidate) = candidates.last() {
        let others: Vec<&[f64]> = kept.iter().map(|k| k.values.as_slice()).collect();
        let witness = find_witness(&candidate.values, &others)?;
        if witness.delta > tol {
            let idx = best_lexicographic(&candidates, &witness.belief, tol);
            kept.push(candidates.swap_remove(idx));
        } else {
            candidates.pop();
        }
    }
    Ok(kept)
}

/// Drops duplicates and vectors dominated componentwise (within `tol`) by another one.
fn pointwise_filter(vectors: Vec<AlphaVector>, tol: f64) -> Vec<AlphaVector> {
    let mut kept: Vec<AlphaVector> = Vec::with_capacity(vectors.len());
    'outer: for v in vectors {
        let mut i = 0;
        while i < kept.len() {
            let k = &kept[i];
            if k.values.iter().zip(&v.values).all(|(a, b)| *a >= b - tol) {
                continue 'outer;
            }
            if v.values.iter().zip(&k.values).all(|(a, b)| *a >= b - tol) {
                kept.swap_remove(i);
            } else {
                i += 1;
            }
        }
        kept.push(v);
    }
    kept
}

/// Index of the vector maximal at `belief`, ties (within `tol`) broken lexicographically, so that
/// the winner is a vertex of the envelope rather than a vector that merely touches it.
fn best_lexicographic(vectors: &[AlphaVector], belief: &[f64], tol: f64) -> usize {
    let mut best = 0;
    let mut best_value = vectors[0].value(belief);
    for (i, v) in vectors.iter().enumerate().skip(1) {
        let x = v.value(belief);
        let wins = if x > best_value + tol {
            true
        } else if x >= best_value - tol {
            lexicographically_greater(&v.values, &vectors[best].values)
        } else {
            false
        };
        if wins {
            best = i;
            best_value = x;
        }
    }
    best
}

fn lexicographically_greater(a: &[f64], b: &[f64]) -> bool {
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return true;
        }
        if x < y {
            return false;
        }
    }
    false
}

/// A policy that acts from the belief: at epoch `t` take the action of the best alpha-vector of
/// `V_t` (thesis eq. (2.47) for finite horizons, eq. (2.52) for the stationary discounted case).
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaPolicy {
    value_functions: Vec<AlphaSet>,
}

impl AlphaPolicy {
    /// A time-dependent policy, `value_functions[t]` used at epoch `t`; a single set is stationary.
    pub fn new(value_functions: Vec<AlphaSet>) -> Result<Self> {
        if value_functions.is_empty() {
            return Err(crate::Error::PomdpSolver("a policy needs at least one value function".into()));
        }
        Ok(AlphaPolicy { value_functions })
    }

    /// The action at epoch `t` and belief `ρ` (epochs past the last set use the last set).
    #[must_use]
    pub fn action(&self, t: usize, belief: &[f64]) -> usize {
        self.value_function(t).best(belief).action
    }

    /// The value function used at epoch `t`.
    #[must_use]
    pub fn value_function(&self, t: usize) -> &AlphaSet {
        &self.value_functions[t.min(self.value_functions.len() - 1)]
    }

    /// Whether the policy ignores time.
    #[must_use]
    pub fn is_stationary(&self) -> bool {
        self.value_functions.len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn av(values: &[f64]) -> AlphaVector {
        AlphaVector { action: 0, values: values.to_vec() }
    }

    #[test]
    fn prune_keeps_exactly_the_envelope() {
        // (0.5, 0.5) touches the envelope of the two corners only at b = (0.5, 0.5): dominated.
        // (0.6, 0.6) is strictly better there: kept. (0.2, 0.1) is pointwise dominated.
        let pruned = prune(vec![av(&[1.0, 0.0]), av(&[0.0, 1.0]), av(&[0.5, 0.5]), av(&[0.2, 0.1])]).unwrap();
        assert_eq!(pruned.len(), 2);
        let pruned = prune(vec![av(&[1.0, 0.0]), av(&[0.0, 1.0]), av(&[0.6, 0.6]), av(&[1.0, 0.0])]).unwrap();
        assert_eq!(pruned.len(), 3);
    }

    #[test]
    fn sup_distance_of_shifted_functions() {
        let v = AlphaSet::new(vec![av(&[1.0, 0.0]), av(&[0.0, 1.0])]).unwrap();
        let w = AlphaSet::new(vec![av(&[1.5, 0.5]), av(&[0.5, 1.5])]).unwrap();
        assert!((v.sup_distance(&w).unwrap() - 0.5).abs() < 1e-12);
    }
}
