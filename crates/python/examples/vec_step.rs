//! Steps/s of gomdp's Rust `VecEnv` with no Python, the baseline of `bench/vector_env.py`.
//!
//! `cargo run --release --manifest-path crates/python/Cargo.toml --example vec_step -- ID N SECONDS [MIN_ENVS_PER_TASK]`
//! prints one line `ID N steps_per_second` (environment steps, that is calls times N). Actions
//! are drawn before timing from a pool of 64 seeded batches, as the Python benchmark does.

use std::time::Instant;

use gomdp_core::{AutoresetMode, EnvOptions, VecEnv};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [id, n, seconds, rest @ ..] = args.as_slice() else {
        return Err("usage: vec_step ID N SECONDS [MIN_ENVS_PER_TASK]".into());
    };
    let n: usize = n.parse()?;
    let seconds: f64 = seconds.parse()?;
    let min_envs_per_task: usize = rest.first().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let reg = gomdp_registry::registry();
    let envs = (0..n).map(|_| reg.make(id, &EnvOptions::new())).collect::<Result<Vec<_>, _>>()?;
    let mut venv = VecEnv::new(envs, AutoresetMode::NextStep)?.with_min_envs_per_task(min_envs_per_task);
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    venv.reset_with_seeds(&seeds)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let space = venv.single_action_space().clone();
    let pool: Vec<Vec<_>> = (0..64).map(|_| (0..n).map(|_| space.sample(&mut rng)).collect()).collect();
    let start = Instant::now();
    let mut calls = 0usize;
    while start.elapsed().as_secs_f64() < seconds {
        venv.step(&pool[calls % pool.len()])?;
        calls += 1;
    }
    let rate = (calls * n) as f64 / start.elapsed().as_secs_f64();
    let out = format!("{id} {n} {rate:.1}\n");
    std::io::Write::write_all(&mut std::io::stdout(), out.as_bytes())?;
    Ok(())
}
