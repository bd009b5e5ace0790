//! Registration of the chemistry benches under `gomdp/<OriginalName>` ids (gomdp's `gym.make`).

use gomdp_core::{Env, EnvOptions, EnvSpec, Registry};

use crate::catalog::DataSet;
use crate::integrator::Tolerances;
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
    Ok(ReactionBenchConfig { data_set, tolerances, target })
}

fn bench(id: &str, kind: ReactionBenchKind, options: &EnvOptions) -> gomdp_core::Result<ReactionBench> {
    let cfg = config(id, options)?;
    ReactionBench::new(kind, &cfg).map_err(|e| gomdp_core::Error::InvalidOption { env: id.into(), message: e.to_string() })
}

fn make_wurtz_v2(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(bench("gomdp/GenWurtzReact-v2", ReactionBenchKind::GenWurtzV2, options)?))
}

fn make_wurtz_v0(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(bench("gomdp/GenWurtzReact-v0", ReactionBenchKind::GenWurtzV0, options)?))
}

fn make_fict_v2(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(bench("gomdp/FictReact-v2", ReactionBenchKind::FictV2, options)?))
}

fn make_bandit_v0(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    Ok(Box::new(ReactionBandit::new(bench("gomdp/FictReactBandit-v0", ReactionBenchKind::FictV2, options)?)?))
}

fn make_bandit_v1(options: &EnvOptions) -> gomdp_core::Result<Box<dyn Env>> {
    let id = "gomdp/FictReactBandit-v1";
    if options.get("target").is_some() {
        return Err(gomdp_core::Error::InvalidOption { env: id.into(), message: "the target of v1 is fixed to fict_I".into() });
    }
    let options = options.clone().with("target", "fict_I");
    Ok(Box::new(ReactionBandit::new(bench(id, ReactionBenchKind::FictV2, &options)?)?))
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
}
