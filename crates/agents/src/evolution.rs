//! Evolutionary search over small MLP policies, thesis §4.2 (and §4.4 on the MDP engine).
//!
//! Implementation details:
//! 1. A population of `population` networks `observation -> hidden tanh -> one output per action`
//!    (action = argmax), every weight and bias drawn from N(0, `init_std`^2).
//! 2. Every generation each network is scored by a caller-supplied fitness function on its own
//!    copy of the environment; networks are evaluated in parallel with rayon. All networks of one
//!    generation get the same episode seed (common random numbers), derived from the run seed.
//! 3. The `survivors` best are kept unchanged; the other `population - survivors` are mutants
//!    of survivors drawn uniformly, with every weight and bias += `mutation_std` N(0, 1). No
//!    crossover. Ties in fitness rank the later member of the population first, so a mutant that
//!    equals its parent replaces it: the population drifts across fitness plateaus (neutral
//!    drift) instead of freezing on them. Deviation: the thesis does not say how ties are broken;
//!    with parents first, heat-engine runs froze on plateaus more often (docs/heat.md).
//! 4. Survivors are re-evaluated with the rest each generation, as in the thesis ("we simulate
//!    those 100 networks for K steps as before").
//! 5. Every random stream (initial networks, parent choice, mutation noise, episode seeds) is
//!    derived from `seed` with `derive_seed` per generation and per child, so results do not
//!    depend on the number of threads.
//!
//! The search knows nothing about heat engines: any [`Env`] with a box observation and a
//! discrete action space works.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use gomdp_core::{Action, Env, Space, derive_seed};

use crate::mlp::{Mlp, MlpScratch};

/// Hyper-parameters of [`evolve`].
///
/// | Name | Default ([`EvolutionConfig::thesis`]) | Purpose | Range |
/// |---|---|---|---|
/// | `population` | 100 | networks per generation | >= 2 |
/// | `survivors` | 25 | networks kept per generation | 1..population |
/// | `mutation_std` | 0.05 | ε, mutation scale | > 0 |
/// | `hidden` | 256 | tanh hidden units | >= 1 |
/// | `init_std` | 0.1 | std of the initial weights and biases | > 0 |
/// | `generations` | 300 | generations to run | >= 1 |
/// | `seed` | - | run seed | any |
#[derive(Debug, Clone, PartialEq)]
pub struct EvolutionConfig {
    /// Networks per generation (thesis §4.2: 100).
    pub population: usize,
    /// Best networks kept unchanged each generation (thesis: 25).
    pub survivors: usize,
    /// Evolutionary learning rate ε: every weight and bias += ε N(0, 1) (thesis: 0.05).
    pub mutation_std: f32,
    /// Hidden tanh units (thesis: 256).
    pub hidden: usize,
    /// Standard deviation of the initial weights and biases (thesis: unstated; 0.1 measured best
    /// on the heat engine, the authors' 2018 code used 1).
    pub init_std: f32,
    /// Number of generations, the first one included.
    pub generations: usize,
    /// Run seed: every random stream derives from it.
    pub seed: u64,
}

/// Statistics of one generation's fitness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenerationRecord {
    /// Generation number, from 1 (thesis: "generation 1" is the random population).
    pub generation: usize,
    /// Best fitness of the generation.
    pub best: f64,
    /// Mean fitness of the generation.
    pub mean: f64,
    /// Median fitness of the generation.
    pub median: f64,
    /// Best fitness seen in any generation so far.
    pub best_ever: f64,
}

/// What [`evolve`] returns.
#[derive(Debug, Clone)]
pub struct EvolutionResult {
    /// One record per generation.
    pub history: Vec<GenerationRecord>,
    /// The best network seen in any generation.
    pub best: Mlp,
    /// Its fitness.
    pub best_fitness: f64,
    /// The generation (from 1) it was first scored in.
    pub best_generation: usize,
}

/// What can go wrong in an evolutionary search.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvolutionError {
    /// A hyper-parameter is out of range.
    #[error("invalid evolution parameter `{name}` = {value}")]
    InvalidConfig {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The environment's action space is not discrete.
    #[error("evolutionary search needs a discrete action space, got {0}")]
    NotDiscrete(String),
    /// The environment contract failed (building, resetting or stepping an env).
    #[error(transparent)]
    Core(#[from] gomdp_core::Error),
}

impl EvolutionConfig {
    /// The thesis's hyper-parameters (§4.2): 100 networks, keep 25, ε = 0.05, 256 tanh units,
    /// N(0, 0.1^2) initialisation, 300 generations.
    #[must_use]
    pub fn thesis(seed: u64) -> Self {
        EvolutionConfig {
            population: 100,
            survivors: 25,
            mutation_std: 0.05,
            hidden: 256,
            init_std: 0.1,
            generations: 300,
            seed,
        }
    }

    fn check(&self) -> Result<(), EvolutionError> {
        let bad = |name, value: f64| Err(EvolutionError::InvalidConfig { name, value });
        if self.population < 2 {
            return bad("population", self.population as f64);
        }
        if self.survivors == 0 || self.survivors >= self.population {
            return bad("survivors", self.survivors as f64);
        }
        if !(self.mutation_std.is_finite() && self.mutation_std > 0.0) {
            return bad("mutation_std", f64::from(self.mutation_std));
        }
        if !(self.init_std.is_finite() && self.init_std > 0.0) {
            return bad("init_std", f64::from(self.init_std));
        }
        if self.hidden == 0 {
            return bad("hidden", 0.0);
        }
        if self.generations == 0 {
            return bad("generations", 0.0);
        }
        Ok(())
    }
}

/// Seed streams of one run.
const INIT_STREAM: u64 = 0x1;
const EPISODE_STREAM: u64 = 0x2;
const MUTATION_STREAM: u64 = 0x3;

/// Runs the evolutionary search of thesis §4.2.
///
/// `make_env` builds one environment per rayon worker; `fitness(env, net, episode_seed)` scores
/// a network (higher is better; NaN counts as -inf), for example [`episodic_return`].
/// `on_generation` is called after each generation with its record and its best network.
pub fn evolve<E, M, F>(
    config: &EvolutionConfig,
    make_env: M,
    fitness: F,
    on_generation: &mut dyn FnMut(&GenerationRecord, &Mlp),
) -> Result<EvolutionResult, EvolutionError>
where
    E: Env,
    M: Fn() -> gomdp_core::Result<E> + Sync,
    F: Fn(&mut E, &Mlp, u64) -> gomdp_core::Result<f64> + Sync,
{
    config.check()?;
    // Seed: the shapes come from one probe environment.
    let probe = make_env()?;
    let n_inputs = probe.observation_space().flat_dim();
    let n_actions = match probe.action_space() {
        Space::Discrete { n } => *n as usize,
        other => return Err(EvolutionError::NotDiscrete(other.to_string())),
    };
    drop(probe);

    // Generation 1: random networks, one stream per network.
    let init_seed = derive_seed(config.seed, INIT_STREAM);
    let mut population: Vec<Mlp> = (0..config.population)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(init_seed, i as u64));
            Mlp::random_normal(
                n_inputs,
                config.hidden,
                n_actions,
                config.init_std,
                &mut rng,
            )
        })
        .collect();

    let mut history = Vec::with_capacity(config.generations);
    let mut best: Option<(f64, Mlp, usize)> = None;
    for generation in 1..=config.generations {
        // Evaluate: one env per rayon worker, the same episode seed for every network.
        let episode_seed = derive_seed(derive_seed(config.seed, EPISODE_STREAM), generation as u64);
        let scores: Vec<f64> = population
            .par_iter()
            .map_init(
                || None::<E>,
                |env, net| {
                    if env.is_none() {
                        *env = Some(make_env()?);
                    }
                    let env = env
                        .as_mut()
                        .ok_or(gomdp_core::Error::Env("no environment".into()))?;
                    let score = fitness(env, net, episode_seed)?;
                    Ok(if score.is_nan() {
                        f64::NEG_INFINITY
                    } else {
                        score
                    })
                },
            )
            .collect::<gomdp_core::Result<Vec<f64>>>()?;

        // Rank: higher fitness first; on ties the later (younger) member first.
        let mut order: Vec<usize> = (0..population.len()).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(b.cmp(&a)));
        let top = order[0];
        if best
            .as_ref()
            .is_none_or(|(score, _, _)| scores[top] > *score)
        {
            best = Some((scores[top], population[top].clone(), generation));
        }
        let mut sorted: Vec<f64> = order.iter().map(|&i| scores[i]).collect();
        sorted.reverse();
        let record = GenerationRecord {
            generation,
            best: scores[top],
            mean: scores.iter().sum::<f64>() / scores.len() as f64,
            median: median(&sorted),
            best_ever: best.as_ref().map_or(scores[top], |(s, _, _)| *s),
        };
        on_generation(&record, &population[top]);
        history.push(record);
        if generation == config.generations {
            break;
        }

        // Select and mutate.
        let survivors: Vec<Mlp> = order[..config.survivors]
            .iter()
            .map(|&i| population[i].clone())
            .collect();
        let mutation_seed =
            derive_seed(derive_seed(config.seed, MUTATION_STREAM), generation as u64);
        let n_children = config.population - config.survivors;
        let children: Vec<Mlp> = (0..n_children)
            .into_par_iter()
            .map(|c| {
                let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(mutation_seed, c as u64));
                let parent = rng.random_range(0..survivors.len());
                let mut child = survivors[parent].clone();
                child.mutate(config.mutation_std, &mut rng);
                child
            })
            .collect();
        population = survivors;
        population.extend(children);
    }
    let (best_fitness, best, best_generation) = best.ok_or(EvolutionError::InvalidConfig {
        name: "generations",
        value: 0.0,
    })?;
    Ok(EvolutionResult {
        history,
        best,
        best_fitness,
        best_generation,
    })
}

/// The undiscounted return of one episode of the greedy (argmax) policy of `net`, from
/// `reset(Some(seed))` until the episode ends or `max_steps` steps have passed.
///
/// The greedy policy is a deterministic function of the observation, so its action is memoized
/// per distinct observation (bit for bit) within the episode: a trajectory that revisits states,
/// as a repeated thermodynamic cycle does, pays for each forward pass once. The result is
/// identical to evaluating the network on every step.
pub fn episodic_return<E: Env + ?Sized>(
    env: &mut E,
    net: &Mlp,
    seed: u64,
    max_steps: u64,
) -> gomdp_core::Result<f64> {
    let mut scratch = net.scratch();
    let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
    let mut memo = ActionMemo::new(obs.len());
    env.reset_into(Some(seed), &mut obs)?;
    let mut total = 0.0;
    for _ in 0..max_steps {
        let action = match memo.get(&obs) {
            Some(a) => a,
            None => {
                let a = net.argmax(&obs, &mut scratch);
                memo.insert(&obs, a);
                a
            }
        };
        let res = env.step_into(&Action::Discrete(action), &mut obs)?;
        total += res.reward;
        if res.terminated || res.truncated {
            break;
        }
    }
    Ok(total)
}

/// Rolls out the greedy policy of `net` like [`episodic_return`], calling `visit` after each step
/// with the env (for reading raw state and ledgers) and the step's reward.
pub fn rollout_greedy<E: Env + ?Sized>(
    env: &mut E,
    net: &Mlp,
    seed: u64,
    max_steps: u64,
    visit: &mut dyn FnMut(&E, f64),
) -> gomdp_core::Result<f64> {
    let mut scratch: MlpScratch = net.scratch();
    let mut obs = vec![0.0f32; env.observation_space().flat_dim()];
    env.reset_into(Some(seed), &mut obs)?;
    let mut total = 0.0;
    for _ in 0..max_steps {
        let action = Action::Discrete(net.argmax(&obs, &mut scratch));
        let res = env.step_into(&action, &mut obs)?;
        total += res.reward;
        visit(env, res.reward);
        if res.terminated || res.truncated {
            break;
        }
    }
    Ok(total)
}

/// An open-addressing table from observation bits to greedy actions (at most 1024 entries;
/// once half full, new observations are evaluated without being stored).
struct ActionMemo {
    dim: usize,
    keys: Vec<u32>,
    actions: Vec<u32>,
    used: Vec<bool>,
    len: usize,
}

impl ActionMemo {
    const CAPACITY: usize = 1024;

    fn new(dim: usize) -> Self {
        ActionMemo {
            dim,
            keys: vec![0; dim * Self::CAPACITY],
            actions: vec![0; Self::CAPACITY],
            used: vec![false; Self::CAPACITY],
            len: 0,
        }
    }

    fn slot(obs: &[f32]) -> usize {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for x in obs {
            h = (h ^ u64::from(x.to_bits())).wrapping_mul(0x0100_0000_01b3);
        }
        ((h ^ (h >> 29)) as usize) & (Self::CAPACITY - 1)
    }

    fn matches(&self, slot: usize, obs: &[f32]) -> bool {
        self.keys[slot * self.dim..(slot + 1) * self.dim]
            .iter()
            .zip(obs)
            .all(|(k, x)| *k == x.to_bits())
    }

    fn get(&self, obs: &[f32]) -> Option<usize> {
        let mut slot = Self::slot(obs);
        while self.used[slot] {
            if self.matches(slot, obs) {
                return Some(self.actions[slot] as usize);
            }
            slot = (slot + 1) & (Self::CAPACITY - 1);
        }
        None
    }

    fn insert(&mut self, obs: &[f32], action: usize) {
        if self.len >= Self::CAPACITY / 2 || obs.len() != self.dim {
            return;
        }
        let mut slot = Self::slot(obs);
        while self.used[slot] {
            slot = (slot + 1) & (Self::CAPACITY - 1);
        }
        for (k, x) in self.keys[slot * self.dim..(slot + 1) * self.dim]
            .iter_mut()
            .zip(obs)
        {
            *k = x.to_bits();
        }
        self.actions[slot] = action as u32;
        self.used[slot] = true;
        self.len += 1;
    }
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gomdp_core::{Info, StepResult};

    /// Guess a hidden target cell on a line: fitness is -(distance) of the final position; the
    /// optimum 0 needs the right action sequence, which the search must discover.
    struct Line {
        pos: i64,
        steps: u64,
        obs_space: Space,
        act_space: Space,
    }

    impl Line {
        fn new() -> gomdp_core::Result<Self> {
            Ok(Line {
                pos: 0,
                steps: 0,
                obs_space: Space::uniform_box(2, -1.0, 1.0)?,
                act_space: Space::Discrete { n: 3 },
            })
        }
    }

    impl Env for Line {
        fn observation_space(&self) -> &Space {
            &self.obs_space
        }
        fn action_space(&self) -> &Space {
            &self.act_space
        }
        fn reset_into(&mut self, _seed: Option<u64>, obs: &mut [f32]) -> gomdp_core::Result<Info> {
            self.pos = 0;
            self.steps = 0;
            obs.copy_from_slice(&[0.0, 0.0]);
            Ok(Info::new())
        }
        fn step_into(
            &mut self,
            action: &Action,
            obs: &mut [f32],
        ) -> gomdp_core::Result<StepResult> {
            let a = self.act_space.check_discrete(action)?;
            self.pos += a as i64 - 1;
            self.steps += 1;
            obs[0] = (self.pos as f32 / 20.0).clamp(-1.0, 1.0);
            obs[1] = self.steps as f32 / 20.0;
            let done = self.steps == 20;
            let reward = if done {
                -((self.pos - 7).abs() as f64)
            } else {
                0.0
            };
            Ok(StepResult {
                reward,
                terminated: done,
                truncated: false,
                info: Info::new(),
            })
        }
    }

    fn run(seed: u64, threads: usize) -> EvolutionResult {
        let config = EvolutionConfig {
            population: 30,
            survivors: 8,
            hidden: 16,
            generations: 40,
            ..EvolutionConfig::thesis(seed)
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            evolve(
                &config,
                Line::new,
                |env, net, s| episodic_return(env, net, s, 100),
                &mut |_, _| {},
            )
        })
        .unwrap()
    }

    #[test]
    fn search_improves_and_is_deterministic_across_thread_counts() {
        let a = run(3, 1);
        let b = run(3, 2);
        assert_eq!(a.history, b.history);
        assert_eq!(a.best, b.best);
        // Elitism: the best score never decreases on a deterministic env.
        for w in a.history.windows(2) {
            assert!(w[1].best >= w[0].best);
        }
        assert_eq!(a.best_fitness, 0.0, "history: {:?}", a.history.last());
        assert!(a.history[0].best < 0.0 || a.history[0].mean < 0.0);
        assert_ne!(run(4, 1).history, a.history);
    }

    /// Memoized and plain greedy rollouts agree.
    #[test]
    fn memoized_return_equals_plain_rollout() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..20 {
            let net = Mlp::random_normal(2, 16, 3, 1.0, &mut rng);
            let mut env = Line::new().unwrap();
            let memo = episodic_return(&mut env, &net, 0, 100).unwrap();
            let plain = rollout_greedy(&mut env, &net, 0, 100, &mut |_, _| {}).unwrap();
            assert_eq!(memo, plain);
        }
    }

    #[test]
    fn bad_configs_are_errors() {
        let base = EvolutionConfig::thesis(0);
        for config in [
            EvolutionConfig {
                survivors: 100,
                ..base.clone()
            },
            EvolutionConfig {
                survivors: 0,
                ..base.clone()
            },
            EvolutionConfig {
                mutation_std: f32::NAN,
                ..base.clone()
            },
            EvolutionConfig {
                generations: 0,
                ..base.clone()
            },
        ] {
            let res = evolve(
                &config,
                Line::new,
                |env, net, s| episodic_return(env, net, s, 100),
                &mut |_, _| {},
            );
            assert!(
                matches!(res, Err(EvolutionError::InvalidConfig { .. })),
                "{config:?}"
            );
        }
    }
}
