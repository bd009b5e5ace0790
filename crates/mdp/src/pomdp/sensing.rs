//! Controlled sensing (thesis §2.4.4, eqs. (2.39), (2.55)-(2.56)) as a model transformation.
//!
//! A sensor is a measurement action with an observation matrix `B_k`, an instantaneous cost
//! `c(s, k)` and a performance loss `d(s, k)`; using it costs `C(ρ, k) = Σ_s (c(s, k) + d(s, k)) ρ(s)`
//! (eq. (2.55)), i.e. reward `r(s, k) = −(c(s, k) + d(s, k))`, and the result is an ordinary POMDP that
//! every solver of this module accepts (eq. (2.56) is then its finite-horizon value).
//!
//! Deviation: the thesis lets the loss depend on the belief, `d(s, ρ, a)`. Here it depends on the
//! state only, so the expected cost stays linear in ρ and the value function stays piecewise-linear
//! convex, which exact and point-based alpha-vector DP need.

use crate::error::{Error, Result};
use crate::pomdp::format::Pomdp;
use crate::pomdp::model::{DiscountedPomdp, FiniteHorizonPomdp, Labels, PomdpStage};
use crate::sparse::SparseMatrix;

/// One sensor (a measurement action).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Name of the measurement action.
    pub name: String,
    /// Names of the sensor's readings (the columns of `observation`).
    pub readings: Vec<String>,
    /// `B_k`: rows the state, columns the reading; rows sum to 1.
    pub observation: SparseMatrix,
    /// `c(s, k)`: instantaneous (monetary, wear) cost of one use, per state.
    pub cost: Vec<f64>,
    /// `d(s, k)`: performance loss of one use, per state.
    pub loss: Vec<f64>,
}

/// Adds one measurement action per sensor to `model`.
///
/// A measurement leaves the state unchanged (identity transition), returns a reading of its
/// sensor and earns `−(c(s, k) + d(s, k))`. The observation space becomes the model's observations
/// followed by every sensor's readings (named `sensor:reading`); the original actions never emit a
/// reading and the sensors never emit an original observation.
pub fn with_measurement_actions(model: &Pomdp, sensors: &[Sensor]) -> Result<Pomdp> {
    match model {
        Pomdp::Discounted(m) => {
            let (stage, labels) = extend_stage(m.stage(), m.labels(), sensors)?;
            Ok(Pomdp::Discounted(DiscountedPomdp::new(stage, m.discount(), m.initial_belief().to_vec(), labels)?))
        }
        Pomdp::FiniteHorizon(m) => {
            let n_stages = if m.is_stationary() { 1 } else { m.horizon() };
            let mut stages = Vec::with_capacity(n_stages);
            let mut labels = m.labels().clone();
            for t in 0..n_stages {
                let (stage, l) = extend_stage(m.stage(t), m.labels(), sensors)?;
                stages.push(stage);
                labels = l;
            }
            Ok(Pomdp::FiniteHorizon(FiniteHorizonPomdp::new(
                m.horizon(),
                stages,
                m.terminal_reward().to_vec(),
                m.initial_belief().to_vec(),
                labels,
            )?))
        }
    }
}

/// The controlled-sensing POMDP of thesis §2.4.4: the actions are the sensors, and they do not
/// affect the Markov chain `P`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlledSensing {
    /// Names of the states.
    pub states: Vec<String>,
    /// `P`: the action-independent transition matrix.
    pub transition: SparseMatrix,
    /// The sensors, one action each.
    pub sensors: Vec<Sensor>,
    /// `c_T(s)`: terminal cost (finite horizon).
    pub terminal_cost: Vec<f64>,
    /// `ρ_0`.
    pub initial_belief: Vec<f64>,
}

impl ControlledSensing {
    /// The finite-horizon POMDP whose value is minus the cost of eq. (2.56).
    pub fn finite_horizon(&self, horizon: usize) -> Result<FiniteHorizonPomdp> {
        let (stage, labels) = self.stage()?;
        let terminal: Vec<f64> = self.terminal_cost.iter().map(|c| -c).collect();
        FiniteHorizonPomdp::new(horizon, vec![stage], terminal, self.initial_belief.clone(), labels)
    }

    /// The discounted POMDP with discount γ = `discount`.
    pub fn discounted(&self, discount: f64) -> Result<DiscountedPomdp> {
        let (stage, labels) = self.stage()?;
        DiscountedPomdp::new(stage, discount, self.initial_belief.clone(), labels)
    }

    fn stage(&self) -> Result<(PomdpStage, Labels)> {
        if self.sensors.is_empty() {
            return Err(Error::InvalidPomdp(vec!["a controlled-sensing model needs at least one sensor".into()]));
        }
        let n_states = self.states.len();
        let (offsets, observation_names) = reading_layout(&self.sensors, &[]);
        let n_obs = observation_names.len();
        let mut transitions = Vec::new();
        let mut observations = Vec::new();
        let mut rewards = Vec::new();
        for (k, sensor) in self.sensors.iter().enumerate() {
            transitions.push(self.transition.clone());
            observations.push(shift_columns(&sensor.observation, n_states, n_obs, offsets[k])?);
            rewards.push(sensor_reward(sensor, n_states)?);
        }
        let labels = Labels {
            states: self.states.clone(),
            actions: self.sensors.iter().map(|s| s.name.clone()).collect(),
            observations: observation_names,
        };
        let stage = PomdpStage::new(transitions, observations, rewards, &labels)?;
        Ok((stage, labels))
    }
}

fn extend_stage(stage: &PomdpStage, labels: &Labels, sensors: &[Sensor]) -> Result<(PomdpStage, Labels)> {
    let n_states = stage.n_states();
    let (offsets, observation_names) = reading_layout(sensors, &labels.observations);
    let n_obs = observation_names.len();
    let mut transitions = Vec::new();
    let mut observations = Vec::new();
    let mut rewards = Vec::new();
    for a in 0..stage.n_actions() {
        transitions.push(stage.transition(a).clone());
        observations.push(shift_columns(stage.observation(a), n_states, n_obs, 0)?);
        rewards.push(stage.reward(a).to_vec());
    }
    let identity: Vec<(usize, usize, f64)> = (0..n_states).map(|s| (s, s, 1.0)).collect();
    let identity = SparseMatrix::from_triplets(n_states, n_states, &identity)?;
    for (k, sensor) in sensors.iter().enumerate() {
        transitions.push(identity.clone());
        observations.push(shift_columns(&sensor.observation, n_states, n_obs, offsets[k])?);
        rewards.push(sensor_reward(sensor, n_states)?);
    }
    let mut actions = labels.actions.clone();
    actions.extend(sensors.iter().map(|s| s.name.clone()));
    let labels = Labels { states: labels.states.clone(), actions, observations: observation_names };
    let stage = PomdpStage::new(transitions, observations, rewards, &labels)?;
    Ok((stage, labels))
}

/// Column offsets of each sensor's readings after `base` observations, and all observation names.
fn reading_layout(sensors: &[Sensor], base: &[String]) -> (Vec<usize>, Vec<String>) {
    let mut names = base.to_vec();
    let mut offsets = Vec::with_capacity(sensors.len());
    for s in sensors {
        offsets.push(names.len());
        names.extend(s.readings.iter().map(|r| format!("{}:{r}", s.name)));
    }
    (offsets, names)
}

fn shift_columns(m: &SparseMatrix, n_rows: usize, n_cols: usize, offset: usize) -> Result<SparseMatrix> {
    if m.n_rows() != n_rows {
        return Err(Error::InvalidPomdp(vec![format!(
            "sensor observation matrix has {} rows, expected one per state ({n_rows})",
            m.n_rows()
        )]));
    }
    let mut triplets = Vec::with_capacity(m.nnz());
    for r in 0..m.n_rows() {
        let (cols, vals) = m.row(r);
        for (c, v) in cols.iter().zip(vals) {
            triplets.push((r, *c as usize + offset, *v));
        }
    }
    SparseMatrix::from_triplets(n_rows, n_cols, &triplets)
}

fn sensor_reward(sensor: &Sensor, n_states: usize) -> Result<Vec<f64>> {
    if sensor.cost.len() != n_states || sensor.loss.len() != n_states {
        return Err(Error::InvalidPomdp(vec![format!(
            "sensor `{}` has {} costs and {} losses, expected one of each per state ({n_states})",
            sensor.name,
            sensor.cost.len(),
            sensor.loss.len()
        )]));
    }
    Ok(sensor.cost.iter().zip(&sensor.loss).map(|(c, d)| -(c + d)).collect())
}
