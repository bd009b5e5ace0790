//! Prints the heuristic return of every reaction-bench target with both data sets, for comparing
//! with the original's reference numbers (docs/chemgymrl-reference.md §9): `cargo run -p gomdp-chem --example rxn_returns`.

use gomdp_chem::{DataSet, ReactionBench, ReactionBenchConfig, ReactionBenchKind, ReactionPolicy};
use gomdp_core::Env;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for data in [DataSet::ChemGymRL, DataSet::Corrected] {
        for (kind, policy) in [
            (ReactionBenchKind::GenWurtzV2, ReactionPolicy::WurtzHeuristic { n_targets: 7 }),
            (ReactionBenchKind::FictV2, ReactionPolicy::FictHeuristic),
        ] {
            let mut env = ReactionBench::new(kind, &ReactionBenchConfig::new(data))?;
            let mut seen = Vec::new();
            for seed in 0..40 {
                let (mut obs, _) = env.reset(Some(seed))?;
                if seen.contains(&env.target().to_owned()) {
                    continue;
                }
                seen.push(env.target().to_owned());
                let mut policy = policy.clone();
                let mut ret = 0.0;
                for _ in 0..20 {
                    let (next, reward, _, _, _) = env.step(&policy.act(&obs))?;
                    ret += reward;
                    obs = next;
                }
                println!("{:<10} {:?} seed {seed:>2} {:<24} {ret:.7}", data.name(), kind, env.target());
            }
        }
    }
    Ok(())
}
