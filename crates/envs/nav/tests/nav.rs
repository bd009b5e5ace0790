//! The chapter 5 checks (docs/nav.md): physics and policy properties with fixed seeds.

use gomdp_core::{Action, Env, EnvOptions, Outcome, Registry};
use gomdp_nav::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn nav_config(growth: f64, w_max: f64) -> NavigatorConfig {
    NavigatorConfig { growth, w_max, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear }
}

/// One low, one medium and one high density scenario.
fn scenarios() -> Vec<Scenario> {
    let cfg = NavConfig::thesis();
    [(11, 3), (12, 10), (13, 18)].iter().map(|&(seed, n)| Scenario::sample(&cfg, seed, n).unwrap()).collect()
}

#[test]
fn without_current_every_reachable_start_succeeds() {
    for scn in scenarios() {
        let mut rng = ChaCha8Rng::seed_from_u64(scn.chart().seed());
        for _ in 0..6 {
            let start = scn.sample_start(&mut rng).unwrap();
            assert!(scn.is_reachable(start));
            for growth in [0.0, 0.4, 1.0] {
                let nav = Navigator::new(&scn, nav_config(growth, 0.0));
                let v = sail(&Sea::new(&scn, 0.0), &nav, start);
                assert_eq!(v.outcome, NavOutcome::Success, "chart {} start {start:?} growth {growth}", scn.chart().seed());
                // w_max = 0: the growth rate changes nothing (thesis §5.5) and nothing is measured.
                assert_eq!(v.measurement_cost, 0.0);
            }
        }
    }
}

/// Zero throttle in still water is worth gamma max(0, best move's Q), from the bulk and the
/// single-action evaluations alike; with a current it is a drift valued like any move.
#[test]
fn zero_throttle_is_valued_by_the_best_reachable_move() {
    for scn in scenarios() {
        let cfg = scn.config();
        let one_step = Scenario::new(&NavConfig { still_lookahead: StillLookahead::OneStep, ..cfg.clone() }, scn.chart().clone(), *scn.target()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut q = vec![0.0; cfg.n_moves()];
        for _ in 0..20 {
            let p = scn.sample_start(&mut rng).unwrap();
            scn.action_values(p, [0.0, 0.0], Interpolation::Bilinear, &mut q);
            let best_move = (0..cfg.n_moves()).filter(|&a| cfg.speed(a) > 0.0).map(|a| q[a]).fold(f64::NEG_INFINITY, f64::max);
            // Capped still-water values (the default): every staying action and every move
            // that can win are exact; the others keep an upper bound below the maximum.
            let exact: Vec<f64> = (0..cfg.n_moves()).map(|a| scn.action_value(p, [0.0, 0.0], a, Interpolation::Bilinear)).collect();
            let mut q1 = vec![0.0; cfg.n_moves()];
            one_step.action_values(p, [0.0, 0.0], Interpolation::Bilinear, &mut q1);
            for (a, &qa) in q.iter().enumerate() {
                assert_eq!(q1[a], one_step.action_value(p, [0.0, 0.0], a, Interpolation::Bilinear), "one-step action {a}");
                if cfg.speed(a) == 0.0 {
                    assert_eq!(qa, cfg.discount * best_move.max(0.0));
                    assert_eq!(qa, exact[a], "action {a}");
                } else {
                    assert!(exact[a] <= q1[a], "action {a}: the cap raised {} to {}", q1[a], exact[a]);
                    assert!(qa == exact[a] || (qa == q1[a] && qa < best_move), "action {a}: {qa} vs exact {}", exact[a]);
                }
            }
            assert_eq!(best_move, (0..cfg.n_moves()).filter(|&a| cfg.speed(a) > 0.0).map(|a| exact[a]).fold(f64::NEG_INFINITY, f64::max));
            // A reachable start has a move of positive value, and the DP policy takes it.
            assert!(best_move > 0.0);
            assert!(cfg.speed(scn.dp_action(p, Interpolation::Bilinear).0) > 0.0);
            // With a current, zero throttle drifts: eq. 5.2 at the drifted end point.
            let w = [0.05, -0.03];
            let drift = scn.action_value(p, w, 0, Interpolation::Bilinear);
            let end = [p[0] + w[0], p[1] + w[1]];
            if scn.path_is_clear(p, w) && !scn.in_target(end) {
                assert_eq!(drift, cfg.discount * scn.value().at(scn.grid(), scn.hazard(), end, Interpolation::Bilinear));
            }
        }
    }
}

#[test]
fn growth_zero_is_the_still_water_dp_policy() {
    for scn in scenarios() {
        let nav = Navigator::new(&scn, nav_config(0.0, 0.5));
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        // The decision at any belief equals the W = 0 DP action at the estimate.
        for _ in 0..40 {
            let p = scn.sample_start(&mut rng).unwrap();
            let b = nav.initial_belief(p, [0.3, -0.2]);
            assert_eq!(b.current, [0.0, 0.0]);
            assert_eq!(nav.decide(&b, &Taken::default()), Decision::Move(scn.dp_action(p, Interpolation::Bilinear).0));
        }
        // Whole episodes equal a hand-rolled W = 0 DP agent that dead-reckons and takes a GPS fix
        // only when it believes it is in the target.
        let sea = Sea::new(&scn, 0.5);
        for _ in 0..4 {
            let start = scn.sample_start(&mut rng).unwrap();
            let v = sail(&sea, &nav, start);
            let (mut pos, mut est) = (start, start);
            let mut scratch = Vec::new();
            for (i, wp) in v.waypoints.iter().enumerate() {
                if scn.in_target(est) {
                    est = [wrap(pos[0], 10.0), wrap(pos[1], 10.0)];
                }
                let a = scn.dp_action(est, Interpolation::Bilinear).0;
                assert_eq!((wp.action, wp.estimate), (a, est), "step {i}");
                let m = sea.advance(pos, a, &mut scratch);
                pos = m.end;
                let mv = scn.config().movement(a);
                est = [est[0] + mv[0], est[1] + mv[1]];
            }
            assert_eq!(pos, v.end);
        }
    }
}

#[test]
fn open_sea_value_is_the_closed_form_shortest_time_value() {
    let cfg = NavConfig::thesis();
    let chart = Chart::generate(0, 0, &cfg.chart).unwrap();
    let target = Target { x: 5.0, y: 5.0, radius: 0.5 };
    let scn = Scenario::new(&cfg, chart, target).unwrap();
    let (g, grid) = (cfg.discount, *scn.grid());
    let (mut exact, mut water) = (0, 0);
    for c in 0..grid.len() {
        let p = grid.centre(c);
        let d = (p[0] - 5.0).hypot(p[1] - 5.0);
        let v = scn.value().values()[c];
        if d < 0.5 {
            assert_eq!(v, 1.0);
            continue;
        }
        water += 1;
        // Fewest moves: straight at speed 1 (lower bound) or along the worst of 16 headings.
        let k_lo = ((d - 0.5).floor() as u16) + 1;
        let k_hi = (((d - 0.5) / (std::f64::consts::PI / 16.0).cos()).floor() as u16) + 1;
        let k = scn.value().steps()[c];
        assert!(k + 1 >= k_lo && k <= k_hi + 1, "cell {c} d {d}: {k} moves vs [{k_lo}, {k_hi}]");
        if (k_lo..=k_hi).contains(&k) {
            exact += 1;
        }
        // V = gamma^(k-1) * 1 minus the discounted fuel of k moves at speed <= 1.
        let top = g.powi(i32::from(k) - 1);
        let fuel = 0.01 * (1.0 - g.powi(i32::from(k))) / (1.0 - g);
        assert!(v <= top + 1e-12 && v >= top - fuel - 1e-12, "cell {c}: V {v} outside [{}, {top}]", top - fuel);
    }
    assert!(exact as f64 >= 0.97 * water as f64, "{exact} of {water} cells at the closed-form time");
}

#[test]
fn true_current_oracle_at_zero_current_is_the_still_value_function() {
    let scn = &scenarios()[1];
    let cfg = scn.config();
    let oracle = ValueFunction::solve(cfg, scn.chart(), scn.target(), scn.grid(), scn.hazard(), CurrentModel::True { w_max: 0.0 }).unwrap();
    let same = oracle.values().iter().zip(scn.value().values()).filter(|(a, b)| (*a - *b).abs() < 1e-9).count();
    assert!(same as f64 >= 0.995 * scn.grid().len() as f64, "{same}");
    // With a current the oracle differs, and knowing the current never hurts on average.
    let with = ValueFunction::solve(cfg, scn.chart(), scn.target(), scn.grid(), scn.hazard(), CurrentModel::True { w_max: 0.5 }).unwrap();
    assert_ne!(with.values(), scn.value().values());
}

#[test]
fn crash_part_way_along_an_action_is_caught() {
    let mut cfg = NavConfig::thesis();
    cfg.grid = 100;
    // A thin north-south wall at x = 5 (|x - 5| < 0.126 is land).
    let wall = Island { amplitude: 2.0, x0: 5.0, y0: 5.0, a: 50.0, b: 0.0, c: 0.0 };
    let chart = Chart::from_islands(0, cfg.chart.clone(), vec![wall]);
    assert!(chart.is_land(5.0, 2.0) && !chart.is_land(5.6, 2.0) && !chart.is_land(4.6, 2.0));
    let scn = Scenario::new(&cfg, chart, Target { x: 8.0, y: 8.0, radius: 0.5 }).unwrap();
    let east_full = 5 * cfg.headings; // speed 1, heading 0
    let m = Sea::new(&scn, 0.0).advance([4.6, 2.0], east_full, &mut Vec::new());
    assert!(m.crashed);
    // The crash point is the first land sub-step (the wall's three y-images make it |x - 5| < 0.195).
    assert!(scn.chart().is_land(m.end[0], m.end[1]) && (m.end[0] - 5.0).abs() < 0.2, "crash point {:?}", m.end);
    assert!(!scn.chart().is_land(m.end[0] - 1.0 / 40.0, m.end[1]));
    // The agent's prediction agrees: the straight path is not clear.
    assert!(!scn.path_is_clear([4.6, 2.0], [1.0, 0.0]));
    assert!(scn.path_is_clear([5.3, 2.0], [1.0, 0.0]));
}

#[test]
fn quadrature_matches_a_much_finer_rule() {
    let scn = &scenarios()[1];
    let cfg = nav_config(0.3, 0.4);
    let nav = Navigator::new(scn, cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let beliefs: Vec<Belief> = (0..4)
        .map(|i| {
            let p = scn.sample_start(&mut rng).unwrap();
            let mut b = nav.initial_belief(p, [0.2, 0.1]);
            b.sigma_p = 0.1 + 0.1 * f64::from(i);
            b.sigma_w = 0.1;
            b
        })
        .collect();
    let (mean, max) = quadrature_error(scn, cfg, DiscRule { rings: 4, spokes: 16 }, &beliefs);
    eprintln!("quadrature 1x6 vs 4x16: mean |dQ| {mean:.4}, max {max:.3}");
    // Q ranges over [-100, 1]: the rule is accurate to a few percent of the crash penalty.
    assert!(mean < 2.0, "mean {mean}");
    // A finer rule is closer still.
    let (mean2, _) = quadrature_error(scn, NavigatorConfig { rule: DiscRule { rings: 2, spokes: 8 }, ..cfg }, DiscRule { rings: 4, spokes: 16 }, &beliefs);
    assert!(mean2 < mean, "{mean2} vs {mean}");
}

#[test]
fn pruned_best_move_is_the_argmax_of_all_q_values() {
    let scn = &scenarios()[2];
    let nav = Navigator::new(scn, nav_config(0.4, 0.5));
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut q = vec![0.0; scn.config().n_moves()];
    for i in 0..30 {
        let p = scn.sample_start(&mut rng).unwrap();
        let mut b = nav.initial_belief(p, [0.1, -0.3]);
        b.sigma_p = 0.05 * f64::from(i % 6);
        b.sigma_w = 0.1 * f64::from(i % 3);
        nav.q_values(&b, &mut q);
        let mut best = (0, f64::NEG_INFINITY);
        for (a, &v) in q.iter().enumerate() {
            if v > best.1 {
                best = (a, v);
            }
        }
        assert_eq!(nav.best_move(&b), best, "belief {i}");
    }
}

#[test]
fn scenarios_and_voyages_are_deterministic_per_seed() {
    let cfg = NavConfig::thesis();
    let a = Scenario::sample(&cfg, 4, 9).unwrap();
    let b = Scenario::sample(&cfg, 4, 9).unwrap();
    assert_eq!(a.chart(), b.chart());
    assert_eq!(a.target(), b.target());
    assert_eq!(a.value().values(), b.value().values());
    let start = a.sample_start(&mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    assert_eq!(start, b.sample_start(&mut ChaCha8Rng::seed_from_u64(3)).unwrap());
    let nav_a = Navigator::new(&a, nav_config(0.5, 0.4));
    let nav_b = Navigator::new(&b, nav_config(0.5, 0.4));
    let va = sail(&Sea::new(&a, 0.4), &nav_a, start);
    assert_eq!(va, sail(&Sea::new(&b, 0.4), &nav_b, start));
    // Results do not depend on the thread count.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = pool.install(|| Scenario::sample(&cfg, 4, 9).unwrap());
    assert_eq!(c.value().values(), a.value().values());
}

#[test]
fn env_contract_and_outcomes() {
    let mut reg = Registry::new();
    register(&mut reg);
    let opts = EnvOptions::new().with("islands", 6).with("w_max", 0.3).with("chart_seed", 2);
    let mut env = reg.make(NAUTICAL_NAV_ID, &opts).unwrap();
    let mut env2 = reg.make(NAUTICAL_NAV_ID, &opts).unwrap();
    assert_eq!(env.action_space(), &gomdp_core::Space::Discrete { n: 98 });
    let (o1, _) = env.reset(Some(5)).unwrap();
    let (o2, _) = env2.reset(Some(5)).unwrap();
    assert_eq!(o1, o2);
    assert!(env.observation_space().contains_flat(&o1));
    let mut outcomes = std::collections::HashMap::new();
    for episode in 0..12u64 {
        let (_, _) = env.reset(Some(episode)).unwrap();
        let (_, _) = env2.reset(Some(episode)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(episode);
        let mut steps = 0;
        loop {
            let a = env.action_space().sample(&mut rng);
            let (ob, r, term, trunc, info) = env.step(&a).unwrap();
            let (ob2, r2, term2, trunc2, _) = env2.step(&a).unwrap();
            assert_eq!((&ob, r, term, trunc), (&ob2, r2, term2, trunc2));
            assert!(env.observation_space().contains_flat(&ob), "{ob:?}");
            assert!(!(term && trunc));
            steps += 1;
            if term || trunc {
                let o = Outcome::from_info(&info).unwrap();
                if term {
                    assert_ne!(o, Outcome::Timeout);
                    assert!(r >= 0.5 || r <= -100.0);
                } else {
                    assert_eq!(o, Outcome::Timeout);
                }
                *outcomes.entry(o).or_insert(0) += 1;
                assert!(env.step(&Action::Discrete(0)).is_err());
                break;
            }
        }
        assert!(steps <= 75);
    }
    assert!(!outcomes.is_empty());
    // Measurements: a GPS fix reveals the true position and costs 0.45.
    env.reset(Some(1)).unwrap();
    env.step(&Action::Discrete(5 * 16 + 4)).unwrap();
    let (ob, r, ..) = env.step(&Action::Discrete(96)).unwrap();
    assert!((r + 0.45).abs() < 1e-12);
    assert_eq!(ob[2], 0.0);
    let (ob, r, ..) = env.step(&Action::Discrete(97)).unwrap();
    assert!((r + 0.1).abs() < 1e-12);
    assert_eq!(ob[5], 0.0);
    // Bad options are errors naming the value.
    let bad = EnvOptions::new().with("w_max", -1.0);
    assert!(reg.make(NAUTICAL_NAV_ID, &bad).is_err());
    assert!(reg.make(NAUTICAL_NAV_ID, &EnvOptions::new().with("islands_typo", 3)).is_err());
    assert!(env.step(&Action::Discrete(98)).is_err());
}

/// `gomdp/NauticalNav-v0` stays registered with the cell-centre crash check it was released
/// with; v1 draws its starts under the whole-cell check (docs/nav.md).
#[test]
fn nautical_nav_v0_keeps_the_cell_centre_crash_check() {
    let mut reg = Registry::new();
    register(&mut reg);
    let opts = EnvOptions::new().with("islands", 6).with("chart_seed", 2);
    for (id, check) in [(NAUTICAL_NAV_V0_ID, CrashCheck::CellCentre), (NAUTICAL_NAV_ID, CrashCheck::WholeCell)] {
        let mut env = reg.make(id, &opts).unwrap();
        let nav = NavConfig { crash_check: check, ..NavConfig::thesis() };
        let config = NauticalNavConfig { nav, chart_seed: 2, islands: 6, w_max: 0.3, new_chart_each_reset: false };
        let mut direct = NauticalNav::new(config).unwrap();
        assert_eq!(direct.scenario().config().crash_check, check);
        for seed in 0..4 {
            assert_eq!(env.reset(Some(seed)).unwrap().0, direct.reset(Some(seed)).unwrap().0, "{id} seed {seed}");
        }
    }
}
