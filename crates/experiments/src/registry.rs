//! The registry of every gomdp environment: one id means the same environment in the CLI, in
//! Rust and in Python.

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

/// Every registered environment of the workspace.
#[must_use]
pub fn registry() -> Registry {
    let mut reg = Registry::new();
    gomdp_heat::register(&mut reg);
    gomdp_nav::register(&mut reg);
    gomdp_chem::register(&mut reg);
    gomdp_classic::register(&mut reg);
    reg.register(EnvSpec {
        id: "gomdp/Tiger-v0",
        description: "the Tiger POMDP (Kaelbling et al. 1998), thesis §2.4",
        max_episode_steps: Some(100),
        constructor: make_tiger,
    });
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
    fn unknown_options_are_rejected() {
        let reg = registry();
        let err = reg.make("gomdp/Tiger-v0", &EnvOptions::new().with("observaton", "belief")).err().map(|e| e.to_string());
        assert!(err.is_some_and(|m| m.contains("unknown option `observaton`")));
    }
}
