//! Registration of the chemistry benches under `gomdp/<OriginalName>` ids (gomdp's `gym.make`).

use gomdp_core::{Env, EnvOptions, EnvSpec, Registry};

use crate::catalog::DataSet;
use crate::integrator::Tolerances;
use crate::episode::ReactionEnv;
use crate::reaction_bench::{ReactionBandit, ReactionBench, ReactionBenchConfig, ReactionBenchKind};

const OPTIONS: &[&str] = &["data", "rtol", "atol", "target"];

fn config(id: &str, options: &EnvOptions) -> gomdp_core::Result<ReactionBenchConfig> {
    options.reject_unknown(id, OPTIONS)?;
    let data = options.str_or(id, "data", "chemgymrl")?;
    let data_set = DataSet::from_name(&data).map_err(|e| gomdp_core::Error::InvalidOption { env: id.into(), message: e.to_string() })?;
    let defaults = Tolerances::default();
    let tolerances = Tolerances { rtol: options.f64_or(id, "rtol", defaults.rtol)?, atol: options.f64_or(id, "atol", defaults.atol)? };
    let target = match options.get("target") {
        None => None,
        Some(_) => Some(options.str_or(id, "target", "")?),
    };
    Ok(ReactionBenchConfig { tolerances, target, ..ReactionBenchConfig::new(data_set) })
}

fn bench(id: &str, kind: ReactionBenchKind, options: &EnvOptions) -> gomdp_core::Result<ReactionBench> {
    let cfg = config(id, options)?;
    ReactionBench::new(kind, &cfg).map_err(|e| gomdp_core::Error::InvalidOption { env: id.into(), message: e.to_string() })
}

/// Builds the reaction bench registered as `id` (full `gomdp/` id).
pub(crate) fn reaction_env(id: &str, options: &EnvOptions) -> gomdp_core::Result<ReactionEnv> {
    let bandit = |b: ReactionBench| ReactionBandit::new(b).map(ReactionEnv::Bandit).map_err(gomdp_core::Error::from);
    match id {
        "gomdp/GenWurtzReact-v2" => Ok(ReactionEnv::Bench(bench(id, ReactionBenchKind::GenWurtzV2, options)?)),
        "gomdp/GenWurtzReact-v0" => Ok(ReactionEnv::Bench(bench(id, ReactionBenchKind::GenWurtzV0, options)?)),
        "gomdp/FictReact-v2" => Ok(ReactionEnv::Bench(bench(id, ReactionBenchKind::FictV2, options)?)),
        "gomdp/FictReactBandit-v0" => bandit(bench(id, ReactionBenchKind::FictV2, options)?),
        "gomdp/FictReactBandit-v1" => {
            if options.get("target").is_some() {
                return Err(gomdp_core::Error::InvalidOption { env: id.into(), message: "the target of v1 is fixed to fict_I".into() });
            }
            let options = options.clone().with("target", "fict_I");
            bandit(bench(id, ReactionBenchKind::FictV2, &options)?)
        }
        other => Err(gomdp_core::Error::UnknownEnv { id: other.to_owned(), known: REACTION_BENCH_IDS.join(", ") }),
    }
}

fn make_wurtz_v2(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(reaction_env("gomdp/GenWurtzReact-v2", options)?))
}

fn make_wurtz_v0(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(reaction_env("gomdp/GenWurtzReact-v0", options)?))
}

fn make_fict_v2(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(reaction_env("gomdp/FictReact-v2", options)?))
}

fn make_bandit_v0(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(reaction_env("gomdp/FictReactBandit-v0", options)?))
}

fn make_bandit_v1(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(reaction_env("gomdp/FictReactBandit-v1", options)?))
}

/// Ids of the reaction benches this crate registers.
pub const REACTION_BENCH_IDS: [&str; 5] =
    ["gomdp/GenWurtzReact-v2", "gomdp/GenWurtzReact-v0", "gomdp/FictReact-v2", "gomdp/FictReactBandit-v0", "gomdp/FictReactBandit-v1"];

/// Registers the chemistry benches (ChemGymRL's names under the `gomdp/` namespace).
///
/// The 20-step episode is part of each bench (it terminates), so no registry time limit is set,
/// as in the original's registration.
pub fn register(reg: &mut Registry) {
    reg.register(EnvSpec {
        id: "gomdp/GenWurtzReact-v2",
        description: "ChemGymRL reaction bench: Wurtz coupling of chlorohexanes, 7 targets",
        max_episode_steps: None,
        constructor: make_wurtz_v2,
    });
    reg.register(EnvSpec {
        id: "gomdp/GenWurtzReact-v0",
        description: "ChemGymRL reaction bench: Wurtz coupling, the 6 alkane targets",
        max_episode_steps: None,
        constructor: make_wurtz_v0,
    });
    reg.register(EnvSpec {
        id: "gomdp/FictReact-v2",
        description: "ChemGymRL reaction bench: fictitious reactions A..I, 5 targets",
        max_episode_steps: None,
        constructor: make_fict_v2,
    });
    reg.register(EnvSpec {
        id: "gomdp/FictReactBandit-v0",
        description: "FictReact-v2 as a one-step bandit with pour gates",
        max_episode_steps: None,
        constructor: make_bandit_v0,
    });
    reg.register(EnvSpec {
        id: "gomdp/FictReactBandit-v1",
        description: "FictReactBandit-v0 with the target fixed to fict_I",
        max_episode_steps: None,
        constructor: make_bandit_v1,
    });
    crate::manager::register_lab(reg);
}
