//! `gomdp envs`: list the registered environments and check them against the contract.

use clap::Subcommand;
use gomdp_core::EnvOptions;

/// Subcommands of `gomdp envs`.
#[derive(Debug, Subcommand)]
pub enum EnvsCommand {
    /// List every registered environment id with its time limit and description.
    List,
    /// Run the contract checks (seeded determinism, observation bounds, errors on misuse) on ID,
    /// or on every registered environment when no ID is given.
    Check {
        /// Environment id, e.g. gomdp/HeatEngine-v0 (the `gomdp/` namespace may be left out).
        #[arg(value_name = "ID")]
        id: Option<String>,
        /// Seed the checks with SEED.
        #[arg(long, value_name = "SEED", default_value_t = 0)]
        seed: u64,
        /// Check N episodes per environment.
        #[arg(long, value_name = "N", default_value_t = 3)]
        episodes: u64,
    },
}

/// Runs a `gomdp envs` subcommand.
pub fn run(cmd: EnvsCommand) -> anyhow::Result<()> {
    let reg = gomdp_registry::registry();
    match cmd {
        EnvsCommand::List => {
            for spec in reg.specs() {
                let limit = spec.max_episode_steps.map_or("-".to_owned(), |n| n.to_string());
                println!("{:<32} {:>6}  {}", spec.id, limit, spec.description);
            }
            Ok(())
        }
        EnvsCommand::Check { id, seed, episodes } => {
            let ids: Vec<&str> = match &id {
                Some(id) => vec![reg.spec(id)?.id],
                None => reg.specs().iter().map(|s| s.id).collect(),
            };
            let mut failed = 0;
            for id in ids {
                let limit = reg.spec(id)?.max_episode_steps.unwrap_or(500);
                let report = gomdp_core::check_env(&|| reg.make(id, &EnvOptions::new()), seed, episodes, limit)?;
                if report.is_ok() {
                    println!("ok    {id} ({} steps, {} episodes)", report.steps, report.episodes);
                } else {
                    failed += 1;
                    println!("FAIL  {id}");
                    for p in &report.problems {
                        println!("      {p}");
                    }
                }
            }
            if failed > 0 {
                anyhow::bail!("{failed} environment(s) failed the contract checks");
            }
            Ok(())
        }
    }
}
