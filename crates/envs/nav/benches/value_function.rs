//! Benchmarks: one chart's W = 0 value function (152 x 152 grid x 96 actions) on one core, with
//! the whole-cell (default) and cell-centre crash checks, still-water decisions with capped and
//! one-step end points, and one policy decision of the controlled-sensing navigator. The
//! thesis-scale sweep shards are `cargo bench -p gomdp-experiments --bench nav_sweep`.

use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_nav::{CrashCheck, CurrentModel, DiscRule, Interpolation, NavConfig, Navigator, NavigatorConfig, Scenario, StillLookahead, ValueFunction};

fn value_function(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("thread pool");
    let config = NavConfig::thesis();
    let scenario = Scenario::sample(&config, 2525, 18).expect("scenario");
    let (chart, target) = (scenario.chart().clone(), *scenario.target());
    c.bench_function("scenario/hazard-raster+value-function/grid-152x152/actions-96/islands-18/threads-1", |b| {
        b.iter(|| pool.install(|| Scenario::new(&config, chart.clone(), target).expect("solve")));
    });
    let (grid, hazard) = (*scenario.grid(), scenario.hazard().to_vec());
    c.bench_function("value_function/successors+alg-8.6/grid-152x152/actions-96/islands-18/threads-1", |b| {
        b.iter(|| {
            pool.install(|| ValueFunction::solve(&config, &chart, &target, &grid, &hazard, CurrentModel::Still).expect("solve"))
        });
    });
    // The cell-centre crash check (the default is the whole cell), same chart, same run.
    let centre = NavConfig { crash_check: CrashCheck::CellCentre, ..config.clone() };
    c.bench_function("value_function/successors+alg-8.6/grid-152x152/actions-96/islands-18/threads-1/cell-centre", |b| {
        b.iter(|| {
            pool.install(|| ValueFunction::solve(&centre, &chart, &target, &grid, &hazard, CurrentModel::Still).expect("solve"))
        });
    });
    // One still-water decision (growth 0 or w_max = 0), capped end points (the default) and
    // eq. 5.2's one-step lookahead, at 16 reachable starts.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(2);
    let starts: Vec<[f64; 2]> = (0..16).map(|_| scenario.sample_start(&mut rng).expect("start")).collect();
    let one_step = Scenario::new(&NavConfig { still_lookahead: StillLookahead::OneStep, ..config.clone() }, chart.clone(), target).expect("solve");
    for (name, scn) in [("capped", &scenario), ("one-step", &one_step)] {
        c.bench_function(&format!("scenario/dp_action/still-water/starts-16/{name}"), |b| {
            b.iter(|| starts.iter().map(|&p| scn.dp_action(p, Interpolation::Bilinear).0).sum::<usize>());
        });
    }
    let nav = Navigator::new(
        &scenario,
        NavigatorConfig { growth: 0.3, w_max: 0.3, rule: DiscRule::standard(), interpolation: Interpolation::Bilinear },
    );
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let start = scenario.sample_start(&mut rng).expect("start");
    let mut belief = nav.initial_belief(start, [0.1, 0.0]);
    belief.sigma_p = 0.3;
    belief.sigma_w = 0.2;
    c.bench_function("navigator/q_values/rule-1x6/both-discs", |b| {
        let mut q = vec![0.0; config.n_moves()];
        b.iter(|| nav.q_values(&belief, &mut q));
    });
    c.bench_function("navigator/best_move-pruned/rule-1x6/both-discs", |b| b.iter(|| nav.best_move(&belief)));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = value_function
}
criterion_main!(benches);
