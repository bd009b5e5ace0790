//! The chapter 5 sweep (moved here from gomdp-nav with the runner): the navigation regressions
//! found on its thesis-scale charts, and the quick sweep's section 5.5 trends, resume and density
//! comparison.

use gomdp_experiments::nav_sweep::{
    ShardSelection, SweepConfig, compare_densities, read_finished, run_shard, run_shards, run_sweep, summarize, summary_csv,
};
use gomdp_nav::*;

fn nav_config(growth: f64, w_max: f64) -> NavigatorConfig {
    NavigatorConfig { growth, w_max, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear }
}

/// Regression found on the thesis-scale sweep: on these
/// thesis-scale charts (`SweepConfig::thesis(0)`, high density) the W = 0 policy used to reach a
/// point off a cell centre beside a narrow passage where every useful move crosses land, value
/// zero throttle as gamma V(p) and stay there until the 25-move limit. Zero throttle is now
/// valued by the best move really reachable from p, so the episodes succeed: under the rules the
/// stall was found with (cell-centre crash check, one-step lookahead), whose path passes the
/// trap, and under the defaults.
#[test]
fn zero_current_never_stalls_beside_a_narrow_passage() {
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
    let start = gomdp_experiments::nav_sweep::sweep_starts(&scn, stream, sweep.starts_per_chart).unwrap()[k];
    (scn, start)
}

/// Regression found on the thesis-scale sweep: high chart 144 start 9 of `SweepConfig::thesis(0)`, the last
/// zero-current failure of the seed-0 thesis sweep. With the cell-centre crash check the grid DP
/// put the cells of two points one move from the target although every move from the points
/// themselves into the target clips a hazard cell, and the W = 0 policy alternated between them
/// for all 25 moves (at every growth rate). The whole-cell check values those cells by moves
/// that exist from anywhere in them, and the episode succeeds.
#[test]
fn zero_current_never_cycles_on_cells_valued_from_their_centre() {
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

/// Regression found on the thesis-scale sweep: high chart 27 start 5 of `SweepConfig::thesis(2)`. With the
/// one-step lookahead the W = 0 policy hops between two points at speed 0.2: V read bilinearly
/// at each is well above every real move from it (a neighbouring cell's better value), so each
/// looks like the way forward from the other. Capping the end point's V by the best real move
/// from it ([`StillLookahead::Capped`]) makes the episode succeed.
#[test]
fn zero_current_never_hops_between_inflated_end_points() {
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
    let rate = |f: &dyn Fn(&gomdp_experiments::nav_sweep::CellSummary) -> bool, pick: fn(&gomdp_experiments::nav_sweep::CellSummary) -> f64| {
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
    let all = |_: &gomdp_experiments::nav_sweep::EpisodeRecord| true;
    let success = compare_densities(&records, "low", "high", NavOutcome::Success, &all);
    let crash = compare_densities(&records, "low", "high", NavOutcome::Crash, &all);
    eprintln!("success {success:?}\ncrash {crash:?}");
    assert_eq!(success.charts, (40, 40));
    assert!(success.interval(1.96).0 > 0.0, "success low - high {success:?}");
    assert!(crash.interval(1.96).1 < 0.0, "crash low - high {crash:?}");
}
