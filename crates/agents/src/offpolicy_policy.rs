//! A trained DQN, SAC or TD3 policy loaded from its checkpoint, acting deterministically (for
//! evaluation): DQN's greedy action, SAC's squashed mean, TD3's actor.

use std::path::Path;

use gomdp_core::Action;
use gomdp_nn::{Activation, Checkpoint, Mlp};

use crate::deep_error::{TrainError, TrainResult};
use crate::dqn::{DqnConfig, argmax};
use crate::offpolicy::layer_sizes;
use crate::sac::SacConfig;
use crate::td3::Td3Config;

/// How the network's output becomes an action.
#[derive(Debug, Clone, PartialEq)]
enum Head {
    /// The index of the largest Q value.
    Greedy,
    /// `scale tanh(u) + bias` of the first `dim` outputs (SAC's mean, TD3's actor).
    Squashed { scale: Vec<f32>, bias: Vec<f32> },
}

/// The acting part of an off-policy checkpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct OffPolicyPolicy {
    /// Which algorithm wrote the checkpoint (`dqn`, `sac`, `td3`).
    pub algo: String,
    /// The environment id recorded in the checkpoint, if any.
    pub env_id: Option<String>,
    net: Mlp,
    head: Head,
    out: Vec<f32>,
    scratch: Vec<f32>,
}

impl OffPolicyPolicy {
    /// Loads the policy network of a DQN, SAC or TD3 checkpoint.
    pub fn load(path: &Path) -> TrainResult<Self> {
        let ckpt = Checkpoint::load(path)?;
        let algo = ckpt.metadata("algo")?.to_owned();
        let obs_dim: usize = ckpt.metadata_parse("obs_dim")?;
        let (net, head) = match algo.as_str() {
            "dqn" => {
                let config: DqnConfig = ckpt.metadata_json("config")?;
                let n_actions: usize = ckpt.metadata_parse("n_actions")?;
                let mut net = Mlp::new(&layer_sizes(obs_dim, &config.hidden, n_actions), config.activation)?;
                net.load_from("q_network", &ckpt)?;
                (net, Head::Greedy)
            }
            "sac" | "td3" => {
                let (hidden, per_dim) = if algo == "sac" {
                    (ckpt.metadata_json::<SacConfig>("config")?.hidden, 2)
                } else {
                    (ckpt.metadata_json::<Td3Config>("config")?.actor_hidden, 1)
                };
                let dim: usize = ckpt.metadata_parse("action_dim")?;
                let low = ckpt.tensor("action_low", &[dim])?.to_vec();
                let high = ckpt.tensor("action_high", &[dim])?.to_vec();
                let mut net = Mlp::new(&layer_sizes(obs_dim, &hidden, per_dim * dim), Activation::Relu)?;
                net.load_from("actor", &ckpt)?;
                let scale = low.iter().zip(&high).map(|(l, h)| (h - l) / 2.0).collect();
                let bias = low.iter().zip(&high).map(|(l, h)| (h + l) / 2.0).collect();
                (net, Head::Squashed { scale, bias })
            }
            other => return Err(TrainError::Checkpoint(format!("it was written by {other}, not dqn, sac or td3"))),
        };
        let env_id = ckpt.metadata("env_id").ok().map(str::to_owned);
        let (out, scratch) = (vec![0.0; net.n_outputs()], vec![0.0; net.scratch_len()]);
        Ok(OffPolicyPolicy { algo, env_id, net, head, out, scratch })
    }

    /// The deterministic action for observation `obs`.
    pub fn act(&mut self, obs: &[f32]) -> TrainResult<Action> {
        self.net.forward_one(obs, &mut self.out, &mut self.scratch)?;
        Ok(match &self.head {
            Head::Greedy => Action::Discrete(argmax(&self.out)),
            Head::Squashed { scale, bias } => {
                Action::Continuous(scale.iter().zip(bias).zip(&self.out).map(|((s, b), u)| s * u.tanh() + b).collect())
            }
        })
    }
}
