//! Alignment with Gymnasium: seeded trajectories recorded from Gymnasium 1.4.0 (with numpy 2.4.6)
//! by `tests/data/make_reference.py` are replayed through the registered gomdp environments and
//! compared bit for bit (tolerance zero): every initial state, state, observation, reward,
//! termination and truncation, across seeded resets and unseeded resets that continue the stream.

use gomdp_core::{Action, Env, EnvOptions, Registry};
use gomdp_classic::{CartPole, CartPoleConfig, Pendulum, PendulumConfig};

const REFERENCE: &str = include_str!("data/reference.txt");

/// One recorded trajectory of one environment.
struct Trajectory {
    env_id: String,
    records: Vec<Record>,
}

enum Record {
    Reset { seed: Option<u64>, state: Vec<f64>, obs: Vec<f64> },
    Step { action: String, reward: f64, terminated: bool, truncated: bool, state: Vec<f64>, obs: Vec<f64> },
}

fn floats(group: &str) -> Vec<f64> {
    group.split_whitespace().map(|v| v.parse().unwrap_or_else(|e| panic!("bad float {v:?}: {e}"))).collect()
}

fn parse() -> Vec<Trajectory> {
    let mut out: Vec<Trajectory> = Vec::new();
    for (line_idx, line) in REFERENCE.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let (kind, rest) = line.split_once(' ').unwrap_or_else(|| panic!("line {}: {line:?}", line_idx + 1));
        if kind == "env" {
            out.push(Trajectory { env_id: rest.to_owned(), records: Vec::new() });
            continue;
        }
        let groups: Vec<&str> = rest.split(" | ").collect();
        let traj = out.last_mut().expect("a record before the first env line");
        match (kind, groups.as_slice()) {
            ("reset", [seed, state, obs]) => traj.records.push(Record::Reset {
                seed: if *seed == "none" { None } else { Some(seed.parse().unwrap()) },
                state: floats(state),
                obs: floats(obs),
            }),
            ("step", [action, outcome, state, obs]) => {
                let outcome: Vec<&str> = outcome.split_whitespace().collect();
                let [reward, terminated, truncated] = outcome.as_slice() else { panic!("line {}: {line:?}", line_idx + 1) };
                traj.records.push(Record::Step {
                    action: (*action).to_owned(),
                    reward: reward.parse().unwrap(),
                    terminated: *terminated == "1",
                    truncated: *truncated == "1",
                    state: floats(state),
                    obs: floats(obs),
                });
            }
            _ => panic!("line {}: unknown record {line:?}", line_idx + 1),
        }
    }
    out
}

fn registry() -> Registry {
    let mut reg = Registry::new();
    gomdp_classic::register(&mut reg);
    reg
}

/// The raw environment beside the registered (time-limited) one, to read the f64 state.
enum Raw {
    CartPole(CartPole),
    Pendulum(Pendulum),
}

impl Raw {
    fn env(&mut self) -> &mut dyn Env {
        match self {
            Raw::CartPole(e) => e,
            Raw::Pendulum(e) => e,
        }
    }

    fn state(&self) -> Vec<f64> {
        match self {
            Raw::CartPole(e) => e.state().to_vec(),
            Raw::Pendulum(e) => e.state().to_vec(),
        }
    }
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

fn obs_bits(values: &[f32]) -> Vec<u64> {
    values.iter().map(|v| f64::from(*v).to_bits()).collect()
}

#[test]
fn seeded_trajectories_equal_gymnasiums_bit_for_bit() {
    let trajectories = parse();
    let reg = registry();
    let mut n_steps = [0usize; 2];
    let mut n_ends = [0usize; 2];
    for traj in &trajectories {
        let (gomdp_id, is_pendulum) = match traj.env_id.as_str() {
            "CartPole-v1" => ("gomdp/CartPole-v1", false),
            "Pendulum-v1" => ("gomdp/Pendulum-v1", true),
            other => panic!("unknown env {other}"),
        };
        // The registered environment (time limit, checks) and a raw twin stepped alongside, whose
        // f64 state is compared too.
        let mut env = reg.make(gomdp_id, &EnvOptions::new()).unwrap();
        let mut raw = if is_pendulum {
            Raw::Pendulum(Pendulum::new(PendulumConfig::gymnasium()).unwrap())
        } else {
            Raw::CartPole(CartPole::new(CartPoleConfig { sutton_barto_reward: false }))
        };
        for (idx, record) in traj.records.iter().enumerate() {
            let at = format!("{} record {idx}", traj.env_id);
            match record {
                Record::Reset { seed, state, obs } => {
                    let (got_obs, _) = env.reset(*seed).unwrap();
                    raw.env().reset(*seed).unwrap();
                    assert_eq!(bits(&raw.state()), bits(state), "{at}: reset state");
                    assert_eq!(obs_bits(&got_obs), bits(obs), "{at}: reset observation");
                }
                Record::Step { action, reward, terminated, truncated, state, obs } => {
                    let action = if is_pendulum {
                        let u: f64 = action.parse().unwrap();
                        assert_eq!(f64::from(u as f32), u, "{at}: the recorded torque is an f32");
                        Action::Continuous(vec![u as f32])
                    } else {
                        Action::Discrete(action.parse().unwrap())
                    };
                    let (got_obs, got_reward, got_terminated, got_truncated, _) = env.step(&action).unwrap();
                    raw.env().step(&action).unwrap();
                    assert_eq!(bits(&raw.state()), bits(state), "{at}: state");
                    assert_eq!(obs_bits(&got_obs), bits(obs), "{at}: observation");
                    assert_eq!(got_reward.to_bits(), reward.to_bits(), "{at}: reward {got_reward} vs {reward}");
                    assert_eq!((got_terminated, got_truncated), (*terminated, *truncated), "{at}: episode end");
                    n_steps[usize::from(is_pendulum)] += 1;
                    n_ends[usize::from(is_pendulum)] += usize::from(*terminated || *truncated);
                }
            }
        }
    }
    // The data file covers what it claims: hundreds of steps of each env, with episode ends.
    assert!(n_steps[0] >= 900 && n_steps[1] >= 600, "steps per env: {n_steps:?}");
    assert!(n_ends[0] >= 10 && n_ends[1] >= 3, "episode ends per env: {n_ends:?}");
}

#[test]
fn the_reference_covers_both_kinds_of_cartpole_ending() {
    // One balanced episode is truncated at exactly 500 steps; random pushes terminate.
    let trajectories = parse();
    let first = &trajectories[0];
    assert_eq!(first.env_id, "CartPole-v1");
    let end = first.records.iter().skip(1).position(|r| matches!(r, Record::Step { truncated: true, .. }));
    assert_eq!(end, Some(499));
    let terminations = trajectories
        .iter()
        .flat_map(|t| &t.records)
        .filter(|r| matches!(r, Record::Step { terminated: true, .. }))
        .count();
    assert!(terminations >= 10, "{terminations}");
}
