//! A fixed workload of random-action episodes on one lab bench, for instruction counts and
//! profiles that do not depend on the machine's load:
//! `valgrind --tool=callgrind target/release/examples/lab_workload ext|oil|dit [EPISODES]
//! [fast|reference] [resets]` (`resets`: only the seeded resets, no steps).

use std::time::Instant;

use gomdp_chem::{DataSet, DistillBench, DistillConfig, ExtractBench, ExtractConfig, ExtractKind, Kernels};
use gomdp_core::{Env, EnvRng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "ext".to_owned());
    let episodes: u64 = args.next().map_or(Ok(2000), |s| s.parse())?;
    let kernels = if args.next().as_deref() == Some("reference") { Kernels::Reference } else { Kernels::Fast };
    let resets_only = args.next().as_deref() == Some("resets");
    let data = ExtractConfig::new(DataSet::ChemGymRL);
    let mut env: Box<dyn Env> = match which.as_str() {
        "ext" => Box::new({
            let mut e = ExtractBench::new(ExtractKind::WurtzV2, &data)?;
            e.set_kernels(kernels);
            e
        }),
        "oil" => Box::new({
            let mut e = ExtractBench::new(ExtractKind::WaterOilV0, &data)?;
            e.set_kernels(kernels);
            e
        }),
        "dit" => Box::new({
            let mut e = DistillBench::new(&DistillConfig::new(DataSet::ChemGymRL))?;
            e.set_kernels(kernels);
            e
        }),
        other => return Err(format!("unknown bench `{other}` (expected ext, oil or dit)").into()),
    };
    let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
    let mut rng = EnvRng::from_seed(7);
    let (mut steps, mut checksum) = (0u64, 0.0f64);
    let start = Instant::now();
    for episode in 0..episodes {
        env.reset_into(Some(episode), &mut obs)?;
        checksum += f64::from(obs.iter().sum::<f32>());
        if resets_only {
            continue;
        }
        loop {
            let action = env.action_space().sample(rng.rng());
            let result = env.step_into(&action, &mut obs)?;
            steps += 1;
            checksum += result.reward + f64::from(obs.iter().sum::<f32>());
            if result.terminated || result.truncated {
                break;
            }
        }
    }
    let spent = start.elapsed().as_secs_f64();
    let per = if resets_only { episodes } else { steps };
    println!("{which}: {episodes} episodes, {steps} steps, {:.2} µs per {} (resets included), checksum {checksum:.6}", spent * 1e6 / per.max(1) as f64, if resets_only { "reset" } else { "step" });
    Ok(())
}
