//! The HMM belief filter τ and its normaliser σ, thesis eq. (2.41).

use crate::error::{Error, Result};
use crate::pomdp::model::{PomdpStage, check_distribution};
use crate::sparse::SparseMatrix;

/// A belief state `ρ ∈ Δ(S)` (thesis eqs. (2.40), (2.42)): a probability vector over states.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    probabilities: Vec<f64>,
}

impl Belief {
    /// Checks that `probabilities` lies on the simplex (entries in `[0, 1]`, sum 1 within 1e-9).
    pub fn new(probabilities: Vec<f64>) -> Result<Self> {
        let mut findings = Vec::new();
        check_distribution(&probabilities, probabilities.len(), "belief", &mut findings);
        if probabilities.is_empty() {
            findings.push("belief is empty".into());
        }
        if !findings.is_empty() {
            return Err(Error::InvalidBelief(findings.join("; ")));
        }
        Ok(Belief { probabilities })
    }

    /// The uniform belief over `n_states` states.
    #[must_use]
    pub fn uniform(n_states: usize) -> Self {
        Belief { probabilities: vec![1.0 / n_states.max(1) as f64; n_states.max(1)] }
    }

    /// The belief concentrated on `state`.
    #[must_use]
    pub fn point(n_states: usize, state: usize) -> Self {
        let mut probabilities = vec![0.0; n_states];
        probabilities[state.min(n_states.saturating_sub(1))] = 1.0;
        Belief { probabilities }
    }

    /// The probabilities `ρ(s)`.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.probabilities
    }

    /// Consumes the belief into its probabilities.
    #[must_use]
    pub fn into_vec(self) -> Vec<f64> {
        self.probabilities
    }

    /// `τ(ρ, o, a)` and `σ(ρ, o, a)` of thesis eq. (2.41) under `stage`.
    ///
    /// An observation with `σ = 0` cannot follow this belief and action and is
    /// [`Error::ImpossibleObservation`], never a NaN belief.
    pub fn update(&self, stage: &PomdpStage, action: usize, observation: usize) -> Result<(Belief, f64)> {
        check_indices(stage, self, action)?;
        if observation >= stage.n_observations() {
            return Err(Error::InvalidBelief(format!(
                "observation {observation} out of range 0..{}",
                stage.n_observations()
            )));
        }
        let mut next = predict(stage, &self.probabilities, action);
        let obs = stage.observation(action);
        for (sp, p) in next.iter_mut().enumerate() {
            *p *= obs.get(sp, observation);
        }
        let sigma: f64 = next.iter().sum();
        if sigma.is_nan() || sigma <= 0.0 {
            return Err(Error::ImpossibleObservation { observation, action });
        }
        next.iter_mut().for_each(|p| *p /= sigma);
        Ok((Belief { probabilities: next }, sigma))
    }

    /// `σ(ρ, o, a)` for every observation `o`: the predictive distribution of the next observation.
    pub fn observation_distribution(&self, stage: &PomdpStage, action: usize) -> Result<Vec<f64>> {
        check_indices(stage, self, action)?;
        let pred = predict(stage, &self.probabilities, action);
        Ok(left_multiply(&pred, stage.observation(action)))
    }

    /// Expected one-step reward `r(a)^T ρ`.
    #[must_use]
    pub fn expected_reward(&self, stage: &PomdpStage, action: usize) -> f64 {
        dot(stage.reward(action), &self.probabilities)
    }

    /// Whether the belief is on the simplex within `tolerance`.
    #[must_use]
    pub fn is_on_simplex(&self, tolerance: f64) -> bool {
        let sum: f64 = self.probabilities.iter().sum();
        (sum - 1.0).abs() <= tolerance && self.probabilities.iter().all(|p| *p >= -tolerance && *p <= 1.0 + tolerance)
    }

    /// L1 distance to another belief.
    #[must_use]
    pub fn l1_distance(&self, other: &Belief) -> f64 {
        self.probabilities.iter().zip(&other.probabilities).map(|(a, b)| (a - b).abs()).sum()
    }
}

/// `P^T(a) ρ`: the distribution of the next state before observing.
#[must_use]
pub fn predict(stage: &PomdpStage, belief: &[f64], action: usize) -> Vec<f64> {
    left_multiply(belief, stage.transition(action))
}

/// `x^T M` for a distribution `x` over the rows of `m`: the distribution over its columns.
/// Rows where `x` is 0 are skipped (beliefs are often sparse).
fn left_multiply(x: &[f64], m: &SparseMatrix) -> Vec<f64> {
    let mut out = vec![0.0; m.n_cols()];
    for (row, p) in x.iter().enumerate() {
        if *p == 0.0 {
            continue;
        }
        let (cols, vals) = m.row(row);
        for (c, q) in cols.iter().zip(vals) {
            out[*c as usize] += p * q;
        }
    }
    out
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn check_indices(stage: &PomdpStage, belief: &Belief, action: usize) -> Result<()> {
    if action >= stage.n_actions() {
        return Err(Error::InvalidBelief(format!("action {action} out of range 0..{}", stage.n_actions())));
    }
    if belief.probabilities.len() != stage.n_states() {
        return Err(Error::InvalidBelief(format!(
            "belief has {} entries, the model has {} states",
            belief.probabilities.len(),
            stage.n_states()
        )));
    }
    Ok(())
}
