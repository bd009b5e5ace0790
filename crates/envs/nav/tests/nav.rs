//! The chapter 5 checks (docs/nav.md): physics and policy properties with fixed seeds.

use gomdp_core::{Action, Env, EnvOptions, Outcome, Registry};
use gomdp_nav::sweep::{ShardSelection, SweepConfig, compare_densities, read_finished, run_shard, run_shards, run_sweep, summarize, summary_csv};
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

/// Regression (docs/nav.md, "Zero-current timeouts"): on these
/// thesis-scale charts (`SweepConfig::thesis(0)`, high density) the W = 0 policy used to reach a
/// point off a cell centre beside a narrow passage where every useful move crosses land, value
/// zero throttle as gamma V(p) and stay there until the 25-move limit. Zero throttle is now
/// valued by the best move really reachable from p, so the episodes succeed: under the rules the
/// stall was found with (cell-centre crash check, one-step lookahead), whose path passes the
/// trap, and under the defaults.
#[test]
fn issue_4_zero_current_never_stalls_beside_a_narrow_passage() {
    let nav = SweepConfig::thesis(0).nav;
    let legacy = NavConfig { crash_check: CrashCheck::CellCentre, still_lookahead: StillLookahead::OneStep, ..nav.clone() };
    for (chart, start_idx) in [(34, 6), (195, 3)] {
        for rules in [&legacy, &nav] {
            let (scn, start) = thesis_start(0, chart, start_idx, rules);
            assert!(scn.is_reachable(start));
            let cfg = scn.config();
            for growth in [0.0, 1.0] {
                let v = sail(&Sea::new(&scn, 0.0), &Navigator::new(&scn, nav_config(growth, 0.0)), start);
                assert_eq!(v.outcome, NavOutcome::Success, "high chart {chart} start {start_idx} growth {growth} {:?}", rules.crash_check);
                assert!(v.moves <= 12, "{} moves", v.moves);
                assert!(v.waypoints.iter().all(|wp| cfg.speed(wp.action) > 0.0));
            }
        }
        // The trap is on this path: at some waypoint eq. 5.2 read literally (zero throttle worth
        // gamma V(p), bilinear) beats every move, so the old policy stopped there.
        let (scn, start) = thesis_start(0, chart, start_idx, &legacy);
        let (cfg, grid, hazard) = (scn.config(), *scn.grid(), scn.hazard());
        let v = sail(&Sea::new(&scn, 0.0), &Navigator::new(&scn, nav_config(0.0, 0.0)), start);
        let trapped = v.waypoints.iter().any(|wp| {
            let mut q = vec![0.0; cfg.n_moves()];
            scn.action_values(wp.position, [0.0, 0.0], Interpolation::Bilinear, &mut q);
            let best_move = (0..cfg.n_moves()).filter(|&a| cfg.speed(a) > 0.0).map(|a| q[a]).fold(f64::NEG_INFINITY, f64::max);
            cfg.discount * scn.value().at(&grid, hazard, wp.position, Interpolation::Bilinear) > best_move
        });
        assert!(trapped, "high chart {chart} start {start_idx}: no waypoint where staying used to win");
    }
}

/// The last two waypoints of a voyage that alternates between two points until the move limit.
fn alternating_pair(v: &Voyage) -> [[f64; 2]; 2] {
    let n = v.waypoints.len();
    assert_eq!(v.outcome, NavOutcome::Timeout);
    let (a, b) = (v.waypoints[n - 2].position, v.waypoints[n - 1].position);
    for k in (n - 8)..n {
        let want = if (n - 1 - k).is_multiple_of(2) { b } else { a };
        let p = v.waypoints[k].position;
        assert!((p[0] - want[0]).hypot(p[1] - want[1]) < 1e-9, "waypoint {k} {p:?} is not on the 2-cycle {a:?} <-> {b:?}");
    }
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) > 0.1);
    [a, b]
}

/// High-density chart `chart` of `SweepConfig::thesis(seed)` under `nav` and its sweep start `k`.
fn thesis_start(seed: u64, chart: usize, k: usize, nav: &NavConfig) -> (Scenario, [f64; 2]) {
    let sweep = SweepConfig::thesis(seed);
    let high = sweep.densities.iter().position(|d| d.name == "high").unwrap();
    let (stream, n_islands) = sweep.chart_identity(high, chart);
    let scn = Scenario::sample(nav, stream, n_islands).unwrap();
    let start = gomdp_nav::sweep::sweep_starts(&scn, stream, sweep.starts_per_chart).unwrap()[k];
    (scn, start)
}

/// Regression (docs/nav.md, "Zero-current timeouts"): high chart 144 start 9 of `SweepConfig::thesis(0)`, the last
/// zero-current failure of the seed-0 thesis sweep. With the cell-centre crash check the grid DP
/// put the cells of two points one move from the target although every move from the points
/// themselves into the target clips a hazard cell, and the W = 0 policy alternated between them
/// for all 25 moves (at every growth rate). The whole-cell check values those cells by moves
/// that exist from anywhere in them, and the episode succeeds.
#[test]
fn issue_4_zero_current_never_cycles_on_cells_valued_from_their_centre() {
    let nav = SweepConfig::thesis(0).nav;
    assert_eq!((nav.crash_check, nav.still_lookahead), (CrashCheck::WholeCell, StillLookahead::Capped));
    let old_nav = NavConfig { crash_check: CrashCheck::CellCentre, still_lookahead: StillLookahead::OneStep, ..nav.clone() };
    let (old, start) = thesis_start(0, 144, 9, &old_nav);
    let v = sail(&Sea::new(&old, 0.0), &Navigator::new(&old, nav_config(0.0, 0.0)), start);
    let traps = alternating_pair(&v);
    let cfg = old.config();
    for trap in traps {
        let c = old.grid().cell(trap[0], trap[1]);
        assert_eq!(old.value().steps()[c], 1, "trap {trap:?}");
        // From the centre some move ends in the target; from the trap point every such move crashes.
        let into_target = |p: [f64; 2]| -> Vec<usize> {
            (0..cfg.n_moves())
                .filter(|&a| {
                    let m = cfg.movement(a);
                    old.in_target([p[0] + m[0], p[1] + m[1]])
                })
                .collect()
        };
        let centre = old.grid().centre(c);
        assert!(into_target(centre).iter().any(|&a| old.path_is_clear(centre, cfg.movement(a))));
        let from_trap = into_target(trap);
        assert!(!from_trap.is_empty() && from_trap.iter().all(|&a| !old.path_is_clear(trap, cfg.movement(a))), "trap {trap:?}");
    }
    // The same start under the default rules: the trap cells are farther than one move, and
    // the episode succeeds at every growth rate.
    let (new, new_start) = thesis_start(0, 144, 9, &nav);
    assert_eq!((new.target(), new_start), (old.target(), start));
    assert!(new.is_reachable(start));
    for trap in traps {
        assert!(new.value().steps()[new.grid().cell(trap[0], trap[1])] > 1, "trap {trap:?}");
    }
    for growth in [0.0, 0.4, 1.0] {
        let v = sail(&Sea::new(&new, 0.0), &Navigator::new(&new, nav_config(growth, 0.0)), start);
        assert_eq!(v.outcome, NavOutcome::Success, "growth {growth}");
        assert!(v.moves <= 12, "{} moves", v.moves);
    }
}

/// Regression (docs/nav.md, "Zero-current timeouts"): high chart 27 start 5 of `SweepConfig::thesis(2)`. With the
/// one-step lookahead the W = 0 policy hops between two points at speed 0.2: V read bilinearly
/// at each is well above every real move from it (a neighbouring cell's better value), so each
/// looks like the way forward from the other. Capping the end point's V by the best real move
/// from it ([`StillLookahead::Capped`]) makes the episode succeed.
#[test]
fn issue_4_zero_current_never_hops_between_inflated_end_points() {
    let nav = SweepConfig::thesis(2).nav;
    let one_step = NavConfig { still_lookahead: StillLookahead::OneStep, ..nav.clone() };
    let (old, start) = thesis_start(2, 27, 5, &one_step);
    let v = sail(&Sea::new(&old, 0.0), &Navigator::new(&old, nav_config(0.0, 0.0)), start);
    let (cfg, grid, hazard) = (old.config(), *old.grid(), old.hazard());
    for p in alternating_pair(&v) {
        let mut q = vec![0.0; cfg.n_moves()];
        old.action_values(p, [0.0, 0.0], Interpolation::Bilinear, &mut q);
        let best_move = (0..cfg.n_moves()).filter(|&a| cfg.speed(a) > 0.0).map(|a| q[a]).fold(f64::NEG_INFINITY, f64::max);
        let v_p = old.value().at(&grid, hazard, p, Interpolation::Bilinear);
        assert!(v_p > best_move + 0.05, "{p:?}: V {v_p} vs best move {best_move}");
    }
    // The Capped rule changes only decisions, not the value function or the starts.
    let (new, new_start) = thesis_start(2, 27, 5, &nav);
    assert_eq!((new.value(), new_start), (old.value(), start));
    for growth in [0.0, 1.0] {
        let v = sail(&Sea::new(&new, 0.0), &Navigator::new(&new, nav_config(growth, 0.0)), start);
        assert_eq!(v.outcome, NavOutcome::Success, "growth {growth}");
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

#[test]
fn quick_sweep_shows_the_section_5_5_trends_and_resumes_exactly() {
    let cfg = SweepConfig::quick(0);
    let dir = std::env::temp_dir().join(format!("gomdp-nav-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let records = run_sweep(&cfg, &dir, false, &|_, _| {}).unwrap();
    assert_eq!(records.len(), cfg.n_episodes());
    let cells = summarize(&cfg, &records);
    let csv = summary_csv(&cells);
    eprintln!("{csv}");
    assert!(csv.starts_with("density,w_max,growth,success,crash,timeout,measurement_cost"));
    let rate = |f: &dyn Fn(&gomdp_nav::sweep::CellSummary) -> bool, pick: fn(&gomdp_nav::sweep::CellSummary) -> f64| {
        let sel: Vec<_> = cells.iter().filter(|c| f(c)).collect();
        sel.iter().map(|c| pick(c)).sum::<f64>() / sel.len() as f64
    };
    // w_max = 0: every episode succeeds (§5.5).
    assert_eq!(rate(&|c| c.w_max == 0.0, |c| c.success), 1.0);
    // Moderate current: any non-zero growth raises success and cuts crashes.
    let s0 = rate(&|c| c.w_max == 0.25 && c.growth == 0.0, |c| c.success);
    let s1 = rate(&|c| c.w_max == 0.25 && c.growth > 0.0, |c| c.success);
    let c0 = rate(&|c| c.w_max == 0.25 && c.growth == 0.0, |c| c.crash);
    let c1 = rate(&|c| c.w_max == 0.25 && c.growth > 0.0, |c| c.crash);
    assert!(s1 > s0 && c1 < c0, "success {s0} -> {s1}, crash {c0} -> {c1}");
    // Island density: at growth 0 (plain DP) crashes rise with density (thesis §5.5, remark of
    // §5.2). The fall of success with density needs more charts than this quick sweep's 4 per
    // class: see `success_falls_with_island_density`.
    let crash0 = |d: &'static str| rate(&move |c| c.density == d && c.w_max > 0.0 && c.growth == 0.0, |c| c.crash);
    assert!(crash0("low") < crash0("high"), "low {} high {}", crash0("low"), crash0("high"));
    // Measurement cost per action rises with the growth rate (thesis §5.5's three regimes).
    let cost = |g: f64| rate(&move |c| c.w_max > 0.0 && c.growth == g, |c| c.measurement_cost);
    assert!(cost(0.3) > cost(0.0) && cost(0.3) < 0.55 && cost(0.6) < 0.55);
    // Resume: drop some shard files, resume, and get the same tables.
    let shards = dir.join("shards");
    for shard in [0, 5, 11] {
        std::fs::remove_file(shards.join(cfg.shard_file(shard).unwrap())).unwrap();
    }
    // Worker 1 of 2 (odd shards) fills in 5 and 11; the finished records are the other ten.
    let odd = ShardSelection::new(1, 2).unwrap();
    assert_eq!(run_shards(&cfg, &dir, true, odd, &|_, total| assert_eq!(total, 6)).unwrap(), 2);
    let (partial, finished) = read_finished(&cfg, &dir).unwrap();
    assert_eq!(finished, 11);
    assert_eq!(partial, records[27..].to_vec());
    let count = std::sync::atomic::AtomicUsize::new(0);
    let resumed = run_sweep(&cfg, &dir, true, &|done, _| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        assert!(done >= 11);
    })
    .unwrap();
    assert_eq!(resumed, records);
    assert_eq!(count.into_inner(), 2);
    // A worker never writes into a directory holding another configuration, even without resume.
    assert!(run_shards(&SweepConfig::quick(1), &dir, false, odd, &|_, _| {}).is_err());
    assert!(ShardSelection::new(2, 2).is_err());
    // A shard is a pure function of (config, index).
    assert_eq!(run_shard(&cfg, 5).unwrap(), records[5 * 27..6 * 27].to_vec());
    // Resuming with another configuration is refused.
    assert!(run_sweep(&SweepConfig::quick(1), &dir, true, &|_, _| {}).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Thesis §5.5 and the remark of §5.2: success falls and crashes rise with island density. The
/// charts, not the episodes, are the independent units (episodes on one chart share its islands,
/// target and currents), so the test compares per-chart rates with Welch's statistic and asks
/// for the 95 % interval of success(low) - success(high) to lie above 0. Seed 1 is independent
/// of the seed-0 thesis-scale sweep the size was chosen from (docs/nav.md: expected z about 4).
#[test]
fn success_falls_with_island_density() {
    use rayon::prelude::*;
    let cfg = SweepConfig::density_trend(1);
    let records: Vec<_> = (0..cfg.n_shards())
        .into_par_iter()
        .map(|s| run_shard(&cfg, s).unwrap())
        .collect::<Vec<_>>()
        .concat();
    assert_eq!(records.len(), 2400);
    let all = |_: &gomdp_nav::sweep::EpisodeRecord| true;
    let success = compare_densities(&records, "low", "high", NavOutcome::Success, &all);
    let crash = compare_densities(&records, "low", "high", NavOutcome::Crash, &all);
    eprintln!("success {success:?}\ncrash {crash:?}");
    assert_eq!(success.charts, (40, 40));
    assert!(success.interval(1.96).0 > 0.0, "success low - high {success:?}");
    assert!(crash.interval(1.96).1 < 0.0, "crash low - high {crash:?}");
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
