//! Brief overview
//!
//! Every gomdp environment by id, from one call: [`registry`] returns a
//! [`gomdp_core::Registry`] holding the heat engines (thesis chapter 4), the nautical navigation
//! environments (chapter 5), the ChemGymRL benches and the lab manager (chapter 6) and the Tiger
//! POMDP (§2.4).
//! The CLI, the experiments and the Python package all resolve ids here, so one id means the same
//! environment everywhere; ids are accepted with or without the `gomdp/` namespace.
//!
//! This crate depends on the environment crates and `gomdp-mdp` only, so a Rust user gets every
//! environment without the report's plotting.
//!
//! ```
//! use gomdp_core::{Action, EnvOptions};
//!
//! let reg = gomdp_registry::registry();
//! let mut env = reg.make("Tiger-v0", &EnvOptions::new()).unwrap();
//! let (obs, _) = env.reset(Some(3)).unwrap();
//! assert_eq!(obs.len(), env.observation_space().flat_dim());
//! let (_, reward, _, _, _) = env.step(&Action::Discrete(0)).unwrap();
//! assert!(reward.is_finite());
//! ```
#![deny(missing_docs)]

use gomdp_core::{Env, EnvOptions, EnvSpec, Registry};
use gomdp_mdp::pomdp::{ObservationMode, Pomdp, PomdpEnv};

/// The Tiger POMDP shipped in `examples/tiger.json`.
const TIGER: &str = include_str!("../../../examples/tiger.json");

/// `gomdp/Tiger-v0`: the Tiger POMDP run as an environment; option `observation` is `"one_hot"`
/// (the default: the agent sees only the last observation) or `"belief"` (the HMM filter's belief,
/// thesis eq. 2.41).
fn make_tiger(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    const ID: &str = "gomdp/Tiger-v0";
    options.reject_unknown(ID, &["observation"])?;
    let mode = match options.str_or(ID, "observation", "one_hot")?.as_str() {
        "one_hot" => ObservationMode::OneHot,
        "belief" => ObservationMode::Belief,
        other => {
            return Err(gomdp_core::Error::InvalidOption {
                env: ID.into(),
                message: format!("`observation` must be \"one_hot\" or \"belief\", got \"{other}\""),
            });
        }
    };
    let model = Pomdp::from_json_str(TIGER).map_err(|e| gomdp_core::Error::Env(e.to_string()))?;
    let env = PomdpEnv::new(model, mode).map_err(|e| gomdp_core::Error::Env(e.to_string()))?;
    Ok(Box::new(env))
}

/// Registers the tabular POMDPs shipped with gomdp (today `gomdp/Tiger-v0`).
pub fn register_pomdps(reg: &mut Registry) {
    reg.register(EnvSpec {
        id: "gomdp/Tiger-v0",
        description: "the Tiger POMDP (Kaelbling et al. 1998), thesis §2.4",
        max_episode_steps: Some(100),
        constructor: make_tiger,
    });
}

/// Every registered environment of the workspace, in a fixed order (the order `gomdp envs list`
/// prints and Python registers).
#[must_use]
pub fn registry() -> Registry {
    let mut reg = Registry::new();
    // One line per environment crate; a new environment crate registers its ids here.
    gomdp_heat::register(&mut reg);
    gomdp_nav::register(&mut reg);
    gomdp_chem::register(&mut reg);
    gomdp_classic::register(&mut reg);
    register_pomdps(&mut reg);
    reg
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Style rule 9: every registered id passes the contract checks.
    #[test]
    fn every_registered_environment_passes_check_env() {
        let reg = registry();
        assert!(reg.specs().len() >= 4, "only {} environments registered", reg.specs().len());
        for spec in reg.specs() {
            let limit = spec.max_episode_steps.unwrap_or(200).min(200);
            let report = gomdp_core::check_env(&|| reg.make(spec.id, &EnvOptions::new()), 7, 2, limit)
                .unwrap_or_else(|e| panic!("{}: check_env failed to run: {e}", spec.id));
            assert!(report.is_ok(), "{}: {:?}", spec.id, report.problems);
        }
    }

    #[test]
    fn every_chemgymrl_id_resolves_with_and_without_the_namespace() {
        let reg = registry();
        for id in ["GenWurtzReact-v2", "GenWurtzReact-v0", "FictReact-v2", "FictReactBandit-v0", "FictReactBandit-v1", "GenWurtzExtract-v2", "WaterOilExtract-v0", "GenWurtzDistill-v2"] {
            let bare = reg.spec(id).unwrap_or_else(|e| panic!("{id}: {e}")).id;
            let full = format!("gomdp/{id}");
            assert_eq!(bare, full);
            assert_eq!(reg.spec(&full).map(|s| s.id).ok(), Some(bare));
        }
    }

    #[test]
    fn ids_are_unique_and_namespaced() {
        let reg = registry();
        let mut ids: Vec<&str> = reg.specs().iter().map(|s| s.id).collect();
        assert!(ids.iter().all(|id| id.starts_with("gomdp/")), "{ids:?}");
        let n = ids.len();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), n);
    }

    #[test]
    fn unknown_options_are_rejected() {
        let reg = registry();
        let err = reg.make("gomdp/Tiger-v0", &EnvOptions::new().with("observaton", "belief")).err().map(|e| e.to_string());
        assert!(err.is_some_and(|m| m.contains("unknown option `observaton`")));
    }
}
