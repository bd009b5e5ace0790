//! The original's hand-written reaction-bench policies (docs/chemgymrl-reference.md §6, `RL_rollout/Heuristic_Policies`)
//! and a uniform random baseline.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use gomdp_core::Action;

/// A reaction-bench policy that maps an observation to a continuous action.
#[derive(Debug, Clone)]
pub enum ReactionPolicy {
    /// `WurtzReactHeuristic`: pour the target's two chlorohexanes (or all three for NaCl) and Na
    /// at full rate and keep the reservoir hot.
    WurtzHeuristic {
        /// Number of targets at the end of the observation (7 for v2, 6 for v0).
        n_targets: usize,
    },
    /// `FictReact2Heuristic`: pour the target's reactants; for fict_I, a three-stage rule on the
    /// mean of the first 100 observation entries.
    FictHeuristic,
    /// Uniform random actions in [0, 1]^dim from a seeded stream.
    Random {
        /// Action dimension.
        dim: usize,
        /// The stream.
        rng: Box<ChaCha8Rng>,
    },
}

impl ReactionPolicy {
    /// A random policy of dimension `dim` seeded with `seed`.
    #[must_use]
    pub fn random(dim: usize, seed: u64) -> ReactionPolicy {
        ReactionPolicy::Random { dim, rng: Box::new(ChaCha8Rng::seed_from_u64(seed)) }
    }

    /// The action for observation `obs`.
    pub fn act(&mut self, obs: &[f32]) -> Action {
        Action::Continuous(match self {
            ReactionPolicy::WurtzHeuristic { n_targets } => wurtz_heuristic(obs, *n_targets).to_vec(),
            ReactionPolicy::FictHeuristic => fict_heuristic(obs).to_vec(),
            ReactionPolicy::Random { dim, rng } => (0..*dim).map(|_| rng.random::<f32>()).collect(),
        })
    }
}

fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (idx, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = idx;
        }
    }
    best
}

/// `WurtzReactHeuristic`: target = argmax(obs[−n_targets:]), action = the target's mask.
#[must_use]
pub fn wurtz_heuristic(obs: &[f32], n_targets: usize) -> [f32; 5] {
    const MASKS: [[f32; 5]; 7] = [
        [1.0, 1.0, 0.0, 0.0, 1.0], // dodecane: 1-Cl + 1-Cl
        [1.0, 1.0, 1.0, 0.0, 1.0], // 5-methylundecane: 1-Cl + 2-Cl
        [1.0, 1.0, 0.0, 1.0, 1.0], // 4-ethyldecane: 1-Cl + 3-Cl
        [1.0, 0.0, 1.0, 0.0, 1.0], // 5,6-dimethyldecane: 2-Cl + 2-Cl
        [1.0, 0.0, 1.0, 1.0, 1.0], // 4-ethyl-5-methylnonane: 2-Cl + 3-Cl
        [1.0, 0.0, 0.0, 1.0, 1.0], // 4,5-diethyloctane: 3-Cl + 3-Cl
        [1.0, 1.0, 1.0, 1.0, 1.0], // NaCl: everything
    ];
    let n = n_targets.min(obs.len()).min(MASKS.len());
    MASKS[argmax(&obs[obs.len() - n..])]
}

/// `FictReact2Heuristic`: target = argmax(obs[−5:]); fict_I uses marker = mean(obs[..100]).
#[must_use]
pub fn fict_heuristic(obs: &[f32]) -> [f32; 5] {
    let n = 5.min(obs.len());
    match argmax(&obs[obs.len() - n..]) {
        0 => [1.0, 1.0, 1.0, 1.0, 0.0],
        1 => [1.0, 1.0, 0.0, 0.0, 1.0],
        2 => [1.0, 0.0, 1.0, 0.0, 1.0],
        3 => [1.0, 0.0, 0.0, 1.0, 1.0],
        _ => {
            let head = &obs[..100.min(obs.len())];
            let marker = head.iter().map(|x| f64::from(*x)).sum::<f64>() / head.len() as f64;
            if marker < 0.01 {
                [1.0, 0.913_786_66, 0.920_117_28, 0.0, 1.0]
            } else if marker > 0.093 {
                [1.0, 0.0, 0.0, 0.0, 0.0]
            } else {
                [1.0, 0.0, 0.0, 1.0, 0.0]
            }
        }
    }
}
