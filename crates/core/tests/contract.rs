//! The Env/VecEnv contract on a small test environment: errors, autoreset, seeding.

use gomdp_core::{
    Action, AutoresetMode, Checked, Env, EnvOptions, EnvRng, EnvSpec, Error, Info, InfoValue, Registry, Result,
    Space, StepResult, VecEnv,
};
use rand::RngExt;

/// A noisy random walk on 0..=10 that terminates at 10 (success) or 0 (failure).
struct Walk {
    pos: i64,
    rng: EnvRng,
    obs_space: Space,
    act_space: Space,
}

impl Walk {
    fn new() -> Self {
        Walk {
            pos: 5,
            rng: EnvRng::default(),
            obs_space: Space::boxed(vec![0.0, 0.0], vec![10.0, 1.0]).unwrap(),
            act_space: Space::Discrete { n: 2 },
        }
    }
    fn write(&self, obs: &mut [f32]) {
        obs[0] = self.pos as f32;
        obs[1] = 0.5;
    }
}

impl Env for Walk {
    fn observation_space(&self) -> &Space {
        &self.obs_space
    }
    fn action_space(&self) -> &Space {
        &self.act_space
    }
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<Info> {
        self.rng.reseed(seed);
        self.pos = self.rng.rng().random_range(3..8);
        self.write(obs);
        Ok(Info::new())
    }
    fn step_into(&mut self, action: &Action, obs: &mut [f32]) -> Result<StepResult> {
        let a = self.act_space.check_discrete(action)?;
        let slip = self.rng.rng().random_bool(0.3);
        let dir = if (a == 1) != slip { 1 } else { -1 };
        self.pos = (self.pos + dir).clamp(0, 10);
        self.write(obs);
        let terminated = self.pos == 0 || self.pos == 10;
        let mut info = Info::new();
        if terminated {
            info.insert("outcome", InfoValue::Text(if self.pos == 10 { "success" } else { "failure" }.into()));
        }
        Ok(StepResult { reward: if self.pos == 10 { 1.0 } else { 0.0 }, terminated, truncated: false, info })
    }
}

fn make_walk(_: &EnvOptions) -> Result<Box<dyn Env>> {
    Ok(Box::new(Walk::new()))
}

fn registry() -> Registry {
    let mut reg = Registry::new();
    reg.register(EnvSpec { id: "test/Walk-v0", description: "walk", max_episode_steps: Some(20), constructor: make_walk });
    reg
}

#[test]
fn misuse_is_an_error_not_a_panic() {
    let mut env = Checked::new(Walk::new(), Some(3));
    assert!(matches!(env.step(&Action::Discrete(1)), Err(Error::StepBeforeReset)));
    env.reset(Some(1)).unwrap();
    assert!(matches!(env.step(&Action::Discrete(2)), Err(Error::ActionOutOfSpace { .. })));
    assert!(matches!(env.step(&Action::Continuous(vec![f32::NAN])), Err(Error::ActionOutOfSpace { .. })));
    let mut ended = false;
    for _ in 0..3 {
        let (_, _, term, trunc, _) = env.step(&Action::Discrete(1)).unwrap();
        ended = term || trunc;
        if ended {
            break;
        }
    }
    assert!(ended, "a 3-step limit must end the episode");
    assert!(matches!(env.step(&Action::Discrete(1)), Err(Error::StepAfterEnd)));
    let mut short = vec![0.0; 1];
    assert!(matches!(env.reset_into(None, &mut short), Err(Error::BufferLength { expected: 2, got: 1 })));
}

#[test]
fn same_seed_same_run() {
    let reg = registry();
    let run = |seed| {
        let mut env = reg.make("test/Walk-v0", &EnvOptions::new()).unwrap();
        let (mut trace, _) = env.reset(Some(seed)).unwrap();
        loop {
            let (obs, r, term, trunc, _) = env.step(&Action::Discrete(1)).unwrap();
            trace.extend(obs);
            trace.push(r as f32);
            if term || trunc {
                return trace;
            }
        }
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9), run(10));
}

#[test]
fn unknown_id_names_the_known_ones() {
    let err = registry().make("test/Nope-v0", &EnvOptions::new()).err().unwrap().to_string();
    assert_eq!(err, "unknown environment id `test/Nope-v0`; registered: test/Walk-v0");
}

#[test]
fn ids_resolve_with_or_without_the_gomdp_namespace() {
    let mut reg = registry();
    reg.register(EnvSpec { id: "gomdp/Walk-v1", description: "walk", max_episode_steps: Some(5), constructor: make_walk });
    reg.register(EnvSpec { id: "Walk-v2", description: "bare walk", max_episode_steps: Some(7), constructor: make_walk });
    reg.register(EnvSpec { id: "gomdp/Walk-v2", description: "namespaced walk", max_episode_steps: Some(9), constructor: make_walk });
    assert_eq!(reg.spec("gomdp/Walk-v1").unwrap().id, "gomdp/Walk-v1");
    assert_eq!(reg.spec("Walk-v1").unwrap().id, "gomdp/Walk-v1");
    // An exact id wins over the namespaced one.
    assert_eq!(reg.spec("Walk-v2").unwrap().max_episode_steps, Some(7));
    assert_eq!(reg.spec("gomdp/Walk-v2").unwrap().max_episode_steps, Some(9));
    // Only the gomdp namespace may be left out, and only whole.
    assert!(matches!(reg.spec("Walk-v0"), Err(Error::UnknownEnv { .. })));
    assert!(matches!(reg.spec("mdp/Walk-v1"), Err(Error::UnknownEnv { .. })));
    assert!(matches!(reg.spec("gomdp/test/Walk-v0"), Err(Error::UnknownEnv { .. })));
    // `make` resolves the same way and keeps the registered time limit: every episode ends within
    // 5 steps, and some by truncation.
    let mut n_truncated = 0;
    for seed in 0..20 {
        let mut env = reg.make("Walk-v1", &EnvOptions::new()).unwrap();
        env.reset(Some(seed)).unwrap();
        for step in 1..=5 {
            let (_, _, term, trunc, _) = env.step(&Action::Discrete(0)).unwrap();
            assert_eq!(term || trunc, term || step == 5, "seed {seed}: step {step} of a 5-step limit");
            if term || trunc {
                n_truncated += usize::from(trunc);
                break;
            }
        }
    }
    assert!(n_truncated > 0, "no episode of 20 reached the 5-step limit");
}

fn vec_env(n: usize, mode: AutoresetMode) -> VecEnv {
    let reg = registry();
    VecEnv::new((0..n).map(|_| reg.make("test/Walk-v0", &EnvOptions::new()).unwrap()).collect(), mode).unwrap()
}

fn trace(n: usize, mode: AutoresetMode, threads: usize) -> Vec<f32> {
    trace_tasks(n, mode, threads, 1)
}

fn trace_tasks(n: usize, mode: AutoresetMode, threads: usize, min_envs_per_task: usize) -> Vec<f32> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut venv = vec_env(n, mode).with_min_envs_per_task(min_envs_per_task);
        let mut out = venv.reset(Some(123)).unwrap().to_vec();
        let actions: Vec<Action> = (0..n).map(|i| Action::Discrete(i % 2)).collect();
        for _ in 0..200 {
            venv.step(&actions).unwrap();
            out.extend_from_slice(venv.observations());
            out.extend(venv.rewards().iter().map(|r| *r as f32));
            out.extend(venv.terminated().iter().map(|t| f32::from(u8::from(*t))));
        }
        out
    })
}

#[test]
fn vec_env_is_bitwise_reproducible_across_thread_counts() {
    for mode in [AutoresetMode::NextStep, AutoresetMode::SameStep] {
        assert_eq!(trace(16, mode, 1), trace(16, mode, 2));
        assert_eq!(trace(16, mode, 1), trace(16, mode, 4));
        // Batching environments into tasks (8 per task: two tasks; 16: the calling thread alone)
        // changes who steps a row, never what it holds.
        assert_eq!(trace(16, mode, 1), trace_tasks(16, mode, 2, 8));
        assert_eq!(trace(16, mode, 1), trace_tasks(16, mode, 4, 16));
    }
}

#[test]
fn vec_env_rows_match_single_envs() {
    // Row i of a VecEnv is exactly the single env seeded with derive_seed(seed, i).
    let n = 4;
    let mut venv = vec_env(n, AutoresetMode::NextStep);
    venv.reset(Some(5)).unwrap();
    let reg = registry();
    let mut singles: Vec<_> = (0..n)
        .map(|i| {
            let mut e = reg.make("test/Walk-v0", &EnvOptions::new()).unwrap();
            let (obs, _) = e.reset(Some(gomdp_core::derive_seed(5, i as u64))).unwrap();
            assert_eq!(obs, venv.observations()[2 * i..2 * i + 2]);
            e
        })
        .collect();
    for _ in 0..5 {
        venv.step(&vec![Action::Discrete(1); n]).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            if let Ok((obs, r, ..)) = e.step(&Action::Discrete(1))
                && venv.rewards()[i] == r
            {
                assert_eq!(obs, venv.observations()[2 * i..2 * i + 2]);
            }
        }
    }
}

#[test]
fn reset_with_seeds_seeds_each_row_as_given() {
    // Gymnasium's SyncVectorEnv seeds environment i with seed + i; `reset_with_seeds` lets a
    // caller reproduce that, row by row, for 30 steps of next-step autoreset.
    let n = 3;
    let mut venv = vec_env(n, AutoresetMode::NextStep);
    let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
    venv.reset_with_seeds(&seeds).unwrap();
    let reg = registry();
    let mut singles: Vec<_> = (0..n).map(|_| reg.make("test/Walk-v0", &EnvOptions::new()).unwrap()).collect();
    let mut needs_reset = vec![true; n];
    let mut episodes_ended = 0;
    for step in 0..30 {
        if step > 0 {
            venv.step(&vec![Action::Discrete(1); n]).unwrap();
        }
        for (i, e) in singles.iter_mut().enumerate() {
            let (obs, reward, ended) = if needs_reset[i] {
                let seed = if step == 0 { Some(40 + i as u64) } else { None };
                (e.reset(seed).unwrap().0, 0.0, false)
            } else {
                let (obs, r, term, trunc, _) = e.step(&Action::Discrete(1)).unwrap();
                (obs, r, term || trunc)
            };
            needs_reset[i] = ended;
            episodes_ended += usize::from(ended);
            assert_eq!(obs, venv.observations()[2 * i..2 * i + 2], "step {step}, row {i}");
            assert_eq!(reward, venv.rewards()[i], "step {step}, row {i}");
            assert_eq!(ended, venv.terminated()[i] || venv.truncated()[i], "step {step}, row {i}");
        }
    }
    assert!(episodes_ended > 0, "no episode ended in 30 steps: the autoreset path was not compared");
    assert!(matches!(venv.reset_with_seeds(&[Some(1)]), Err(Error::BatchLength { expected: 3, got: 1 })));
}

#[test]
fn next_step_autoreset_ignores_the_action_and_returns_zero_reward() {
    let mut venv = vec_env(1, AutoresetMode::NextStep);
    venv.reset(Some(0)).unwrap();
    let mut steps = 0;
    while !(venv.terminated()[0] || venv.truncated()[0]) {
        venv.step(&[Action::Discrete(1)]).unwrap();
        steps += 1;
        assert!(steps <= 20);
    }
    // The following step is the reset: action ignored (even an invalid one), reward 0, not done.
    venv.step(&[Action::Discrete(99)]).unwrap();
    assert_eq!(venv.rewards()[0], 0.0);
    assert!(!venv.terminated()[0] && !venv.truncated()[0]);
    // And a real step then validates the action again.
    assert!(venv.step(&[Action::Discrete(99)]).is_err());
}

#[test]
fn same_step_autoreset_keeps_the_final_observation() {
    let mut venv = vec_env(1, AutoresetMode::SameStep);
    venv.reset(Some(0)).unwrap();
    loop {
        venv.step(&[Action::Discrete(1)]).unwrap();
        if venv.terminated()[0] {
            // Terminated at 0 or 10: the final observation is the boundary, the new obs is a start.
            let last = venv.final_observations()[0];
            assert!(last == 0.0 || last == 10.0, "final obs {last}");
            let start = venv.observations()[0];
            assert!((3.0..8.0).contains(&start), "reset obs {start}");
            break;
        }
        if venv.truncated()[0] {
            break;
        }
    }
}

#[test]
fn wrong_batch_length_is_an_error() {
    let mut venv = vec_env(3, AutoresetMode::NextStep);
    venv.reset(Some(0)).unwrap();
    assert!(matches!(venv.step(&[Action::Discrete(0)]), Err(Error::BatchLength { expected: 3, got: 1 })));
}

#[test]
fn check_env_passes_a_good_env_and_catches_a_nondeterministic_one() {
    let reg = registry();
    let report = gomdp_core::check_env(&|| reg.make("test/Walk-v0", &EnvOptions::new()), 3, 5, 50).unwrap();
    assert!(report.is_ok(), "{:?}", report.problems);
    assert!(report.episodes > 0);

    // An env that ignores its seed (draws from a global counter) must be caught.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    fn make_bad(_: &EnvOptions) -> Result<Box<dyn Env>> {
        let mut w = Walk::new();
        w.rng = EnvRng::from_seed(COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
        struct IgnoresSeed(Walk);
        impl Env for IgnoresSeed {
            fn observation_space(&self) -> &Space { self.0.observation_space() }
            fn action_space(&self) -> &Space { self.0.action_space() }
            fn reset_into(&mut self, _seed: Option<u64>, obs: &mut [f32]) -> Result<Info> { self.0.reset_into(None, obs) }
            fn step_into(&mut self, a: &Action, obs: &mut [f32]) -> Result<StepResult> { self.0.step_into(a, obs) }
        }
        Ok(Box::new(IgnoresSeed(w)))
    }
    let mut bad = Registry::new();
    bad.register(EnvSpec { id: "test/Bad-v0", description: "bad", max_episode_steps: Some(20), constructor: make_bad });
    let report = gomdp_core::check_env(&|| bad.make("test/Bad-v0", &EnvOptions::new()), 3, 5, 50).unwrap();
    assert!(report.problems.iter().any(|p| p.contains("differ")), "{:?}", report.problems);
}
