//! Value-iteration benchmark runner on random sparse MDPs (docs/benchmarks.md).
//!
//! Two subcommands share one model file, an uncompressed `.npz` that numpy, pymdptoolbox and
//! mdptoolbox-hiive read directly (`bench/compare_vi.py` drives all of them):
//!
//! ```text
//! cargo run --release -p gomdp-mdp --example vi_bench -- gen --states 100000 --actions 96 \
//!     --seed 0 --out /tmp/gomdp-bench/random.npz
//! cargo run --release -p gomdp-mdp --example vi_bench -- solve /tmp/gomdp-bench/random.npz \
//!     --epsilon 0.01 --out-dir /tmp/gomdp-bench/random.gomdp
//! ```
//!
//! File layout (all little-endian `.npy` entries, stored without compression):
//! `indptr` (int64, `A·S + 1`: rows stacked action-major, row `a·S + s` is `P(a)[s, :]`),
//! `indices` (int32 successor states), `data` (float64 probabilities), `rewards` (float64,
//! shape `(S, A)`, expected reward r(s, a)), `discount` (float64 scalar) and `config` (int64
//! `[S, A, min_successors, max_successors, seed]`).
//!
//! `solve` measures, in one process: the machine's streaming-read bandwidth, the load time, value
//! iteration with pymdptoolbox's span stopping rule at the given epsilon (the comparison run), the
//! best single sweep beside its bytes and the bandwidth bound, the thesis's sup-norm rule
//! (eq. (2.20)), a tight reference V* (span rule at 1e-9, values shifted to the middle of
//! MacQueen's bounds), and the per-sweep time of the crate's reference `value_iteration`. It
//! prints a summary and writes `summary.json` plus the policies and values as `.npy` files.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use gomdp_mdp::sweep::{CompactModel, GatherPrecision, PackedMdp, Probability, RandomMdpConfig, RowLayout, StoppingRule, SweepConfig, SweepSolution};

type BoxError = Box<dyn std::error::Error>;

/// One timed solver run of `solve`.
type Solver<'a> = dyn Fn() -> gomdp_mdp::Result<SweepSolution> + 'a;

fn main() {
    if let Err(err) = run() {
        eprintln!("error: {err}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), BoxError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("gen") => generate(&args[1..]),
        Some("solve") => solve(&args[1..]),
        _ => Err("usage: vi_bench gen --states S --actions A [--min-successors 4] [--max-successors 8] [--discount 0.99] [--seed 0] --out FILE.npz\n       vi_bench solve FILE.npz [--epsilon 0.01] [--out-dir DIR] [--repeats 3] [--skip-sup-norm] [--skip-reference] [--skip-layouts] [--skip-gs] [--evaluation-sweeps 10] [--layout csr|padded|masked|interleaved]".into()),
    }
}

/// Value of `--name VALUE` in `args`, if present.
fn flag<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map(String::as_str)
}

fn parsed<T: std::str::FromStr>(args: &[String], name: &str, default: Option<T>) -> Result<T, BoxError> {
    match flag(args, name) {
        Some(text) => text.parse().map_err(|_| format!("{name}: cannot parse {text:?}").into()),
        None => default.ok_or_else(|| format!("{name} is required").into()),
    }
}

fn generate(args: &[String]) -> Result<(), BoxError> {
    let config = RandomMdpConfig {
        n_states: parsed(args, "--states", None)?,
        n_actions: parsed(args, "--actions", None)?,
        min_successors: parsed(args, "--min-successors", Some(4))?,
        max_successors: parsed(args, "--max-successors", Some(8))?,
        discount: parsed(args, "--discount", Some(0.99))?,
        seed: parsed(args, "--seed", Some(0))?,
    };
    let out: PathBuf = parsed(args, "--out", None)?;
    let start = Instant::now();
    let model = PackedMdp::random(&config)?;
    let generated = start.elapsed().as_secs_f64();
    let (n, m) = (model.n_states(), model.n_actions());
    // Action-major stacking, the layout of pymdptoolbox's P[a].
    let mut indptr = Vec::with_capacity(n * m + 1);
    indptr.push(0i64);
    let mut indices = Vec::with_capacity(model.nnz());
    let mut data = Vec::with_capacity(model.nnz());
    for action in 0..m {
        for state in 0..n {
            let (cols, probs) = model.successors(state, action);
            indices.extend(cols.iter().map(|c| *c as i32));
            data.extend_from_slice(probs);
            indptr.push(indices.len() as i64);
        }
    }
    let config_row = [n as i64, m as i64, config.min_successors as i64, config.max_successors as i64, config.seed as i64];
    let mut npz = NpzWriter::create(&out)?;
    npz.add("indptr", &Npy::I64(indptr), &[n * m + 1])?;
    npz.add("indices", &Npy::I32(indices), &[model.nnz()])?;
    npz.add("data", &Npy::F64(data), &[model.nnz()])?;
    npz.add("rewards", &Npy::F64(model.rewards().to_vec()), &[n, m])?;
    npz.add("discount", &Npy::F64(vec![config.discount]), &[])?;
    npz.add("config", &Npy::I64(config_row.to_vec()), &[5])?;
    npz.finish()?;
    println!(
        "wrote {} (S={n}, A={m}, nnz={}, seed={}) in {:.2} s ({generated:.2} s generating)",
        out.display(),
        model.nnz(),
        config.seed,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn solve(args: &[String]) -> Result<(), BoxError> {
    let path = PathBuf::from(args.first().ok_or("solve needs a model file")?);
    let epsilon: f64 = parsed(args, "--epsilon", Some(0.01))?;
    let out_dir: PathBuf = parsed(args, "--out-dir", Some(path.with_extension("gomdp")))?;
    let repeats: usize = parsed(args, "--repeats", Some(3))?;
    let skip_sup_norm = args.iter().any(|a| a == "--skip-sup-norm");
    let skip_reference = args.iter().any(|a| a == "--skip-reference");
    let skip_layouts = args.iter().any(|a| a == "--skip-layouts");
    let skip_gs = args.iter().any(|a| a == "--skip-gs");
    let evaluation_sweeps: usize = parsed(args, "--evaluation-sweeps", Some(10))?;
    std::fs::create_dir_all(&out_dir)?;
    let threads = rayon::current_num_threads();

    // Memory bandwidth first, while the machine holds nothing else of ours.
    let bandwidth = streaming_read_bandwidth(1 << 26, 5);

    let start = Instant::now();
    let arrays = read_npz(&path)?;
    let get = |name: &str| arrays.iter().find(|(n, _)| n == name).map(|(_, a)| a).ok_or(format!("{} has no entry {name}", path.display()));
    let (Npy::I64(config), Npy::I64(indptr), Npy::I32(indices), Npy::F64(data), Npy::F64(rewards), Npy::F64(discount)) =
        (get("config")?, get("indptr")?, get("indices")?, get("data")?, get("rewards")?, get("discount")?)
    else {
        return Err("model file entries have unexpected dtypes".into());
    };
    let (n, m) = (config[0] as usize, config[1] as usize);
    let indptr: Vec<u64> = indptr.iter().map(|x| *x as u64).collect();
    let indices: Vec<u32> = indices.iter().map(|x| *x as u32).collect();
    let mut model = PackedMdp::from_action_major(n, m, discount[0], &indptr, &indices, data, rewards.clone())?;
    if let Some(layout) = flag(args, "--layout") {
        let layout = match layout {
            "csr" => RowLayout::Csr,
            "padded" => RowLayout::Padded,
            "masked" => RowLayout::Masked,
            "interleaved" => RowLayout::Interleaved,
            other => return Err(format!("--layout: expected csr, padded, masked or interleaved, got {other:?}").into()),
        };
        model = model.with_layout(layout);
    }
    drop(arrays);
    let load_s = start.elapsed().as_secs_f64();
    println!("model {}: S={n} A={m} nnz={} discount={} ({threads} threads, layout {:?})", path.display(), model.nnz(), model.discount(), model.row_layout());
    println!("load (read + validate + pack): {load_s:.3} s");

    // The comparison run: pymdptoolbox's stopping rule at the same epsilon.
    let span_config = SweepConfig { stopping: StoppingRule::Span { epsilon }, max_iterations: 100_000 };
    let mut span_s = f64::INFINITY;
    let mut span_cpu_s = f64::INFINITY;
    let mut span = model.value_iteration(&span_config)?; // untimed warm-up: first-touch page faults
    for _ in 0..repeats.max(1) {
        let (start, cpu_start) = (Instant::now(), process_cpu_seconds());
        span = model.value_iteration(&span_config)?;
        span_s = span_s.min(start.elapsed().as_secs_f64());
        span_cpu_s = span_cpu_s.min(process_cpu_seconds() - cpu_start);
    }
    println!(
        "gomdp VI, span rule eps={epsilon}: {} sweeps, {span_s:.3} s best of {repeats} ({:.1} ms/sweep; CPU {span_cpu_s:.3} s, all threads)",
        span.iterations,
        1e3 * span_s / span.iterations as f64
    );

    // The same run on one thread: the per-core comparison with the single-threaded toolboxes.
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut span_1thread_s = f64::INFINITY;
    let mut span_1thread_cpu_s = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let (start, cpu_start) = (Instant::now(), process_cpu_seconds());
        single.install(|| model.value_iteration(&span_config))?;
        span_1thread_s = span_1thread_s.min(start.elapsed().as_secs_f64());
        span_1thread_cpu_s = span_1thread_cpu_s.min(process_cpu_seconds() - cpu_start);
    }
    println!("gomdp VI, span rule, 1 thread: {span_1thread_s:.3} s best of {repeats} (CPU {span_1thread_cpu_s:.3} s)");

    // The best single sweep beside the bandwidth bound.
    let mut values = span.values.clone();
    let mut next = vec![0.0; n];
    let mut policy = vec![0u32; n];
    let mut sweep_times = Vec::new();
    for _ in 0..7 {
        let t = Instant::now();
        model.sweep(&values, &mut next, &mut policy)?;
        sweep_times.push(t.elapsed().as_secs_f64());
        std::mem::swap(&mut values, &mut next);
    }
    sweep_times.sort_by(f64::total_cmp);
    let (best_sweep, median_sweep) = (sweep_times[0], sweep_times[sweep_times.len() / 2]);
    let bytes = model.bytes_per_sweep() as f64;
    let bound_s = bytes / bandwidth;
    println!(
        "sweep: best {:.2} ms, median {:.2} ms; bytes/sweep {:.1} MB; bandwidth {:.2} GB/s -> bound {:.2} ms; best/bound {:.2}",
        1e3 * best_sweep,
        1e3 * median_sweep,
        bytes / 1e6,
        bandwidth / 1e9,
        1e3 * bound_s,
        best_sweep / bound_s
    );

    // f32 probabilities: fewer bytes, same kernel.
    let model32 = model.to_f32();
    let times32 = best_sweeps(&model32, &values, 5)?;
    let bytes32 = model32.bytes_per_sweep() as f64;
    println!("sweep with f32 probabilities: best {:.2} ms; bytes/sweep {:.1} MB -> bound {:.2} ms", 1e3 * times32[0], bytes32 / 1e6, 1e3 * bytes32 / bandwidth);

    // Every row layout, f64 and f32, beside its bytes and bound.
    let mut layouts = Vec::new();
    if !skip_layouts {
        for layout in [RowLayout::Csr, RowLayout::Padded, RowLayout::Masked, RowLayout::Interleaved] {
            let m64 = model.clone().with_layout(layout);
            let m32 = model32.clone().with_layout(layout);
            let rounded: Vec<f32> = values.iter().map(|v| *v as f32).collect();
            for (precision, (time, cpu), bytes) in [
                ("f64", time_sweeps(&m64, None, &values, 5)?, m64.bytes_per_sweep()),
                ("f32", time_sweeps(&m32, None, &values, 5)?, m32.bytes_per_sweep()),
                ("f32+f32-gather", time_sweeps(&m32, Some(&rounded), &values, 5)?, m32.bytes_per_sweep() - 4 * n as u64),
            ] {
                let bytes = bytes as f64;
                println!(
                    "  layout {layout:?} {precision}: best sweep {:.2} ms (CPU {:.1} ms a sweep, all threads), {:.1} MB -> bound {:.2} ms, sweep/bound {:.2}",
                    1e3 * time,
                    1e3 * cpu,
                    bytes / 1e6,
                    1e3 * bytes / bandwidth,
                    time * bandwidth / bytes
                );
                layouts.push(serde_json::json!({"layout": format!("{layout:?}"), "precision": precision, "sweep_best_s": time, "sweep_cpu_s": cpu, "bytes_per_sweep": bytes}));
            }
        }
    }
    drop(model32);

    // Reference V*: span rule at 1e-9, shifted into the middle of MacQueen's bounds.
    let start = Instant::now();
    let tight = model.value_iteration(&SweepConfig { stopping: StoppingRule::Span { epsilon: 1e-9 }, max_iterations: 100_000 })?;
    let (star_values, star_bound) = tight.midpoint_values();
    let star_s = start.elapsed().as_secs_f64();
    let span_err = max_abs_diff(&span.values, &star_values);
    let (span_mid, span_mid_bound) = span.midpoint_values();
    let span_mid_err = max_abs_diff(&span_mid, &star_values);
    let disagree = span.policy.iter().zip(&tight.policy).filter(|(a, b)| a != b).count();
    println!("reference V* (span rule eps=1e-9, midpoint): {} sweeps, {star_s:.2} s, within {star_bound:.2e} of V*", tight.iterations);
    println!(
        "span-rule run vs V*: max|V_n - V*| = {span_err:.3} (values far from V*), midpoint {span_mid_err:.2e} (bound {span_mid_bound:.2e}); policy differs in {disagree} of {n} states"
    );

    // The other solvers, each to the same span rule, against plain VI's and V*'s policies.
    let star_q_gap = |policy: &[u32]| -> (usize, f64) {
        let mut differ = 0;
        let mut gap = 0.0f64;
        for (state, (a, b)) in policy.iter().zip(&tight.policy).enumerate() {
            if a != b {
                differ += 1;
                gap = gap.max(model.q_value(state, *b as usize, &star_values) - model.q_value(state, *a as usize, &star_values));
            }
        }
        (differ, gap)
    };
    let t = Instant::now();
    let compact = CompactModel::new(&model);
    let compact_setup_s = t.elapsed().as_secs_f64();
    let mut others = serde_json::Map::new();
    let write_policy = |name: &str, policy: &[u32]| write_npy(&out_dir.join(format!("policy_{name}.npy")), &Npy::I32(policy.iter().map(|a| *a as i32).collect()), &[n]);
    // Round-robin: every solver (plain VI again too) runs once per round, so that each one's
    // best time is taken over the same stretch of a shared machine's load.
    let solvers: [(&str, bool, &Solver); 6] = [
        ("vi", true, &|| model.value_iteration(&span_config)),
        ("vi_ae", true, &|| model.value_iteration_eliminating(&span_config)),
        ("compact", true, &|| model.value_iteration_compact(&compact, GatherPrecision::F64, &span_config)),
        ("compact_f32_gather", true, &|| model.value_iteration_compact(&compact, GatherPrecision::F32, &span_config)),
        ("mpi", true, &|| model.modified_policy_iteration(&span_config, evaluation_sweeps)),
        ("gs", !skip_gs, &|| model.gauss_seidel(&span_config)),
    ];
    let mut best = [f64::INFINITY; 6];
    let mut best_cpu = [f64::INFINITY; 6];
    let mut solutions: Vec<Option<SweepSolution>> = vec![None; 6];
    for round in 0..repeats.max(1) {
        for (k, (name, run, solver)) in solvers.iter().enumerate() {
            // Gauss-Seidel (one thread, hundreds of sweeps) runs in the first round only.
            if !*run || (*name == "gs" && round > 0) {
                continue;
            }
            let t = Instant::now();
            let cpu = process_cpu_seconds();
            let sol = solver()?;
            best[k] = best[k].min(t.elapsed().as_secs_f64());
            best_cpu[k] = best_cpu[k].min(process_cpu_seconds() - cpu);
            solutions[k] = Some(sol);
        }
    }
    for (k, ((name, _, _), sol)) in solvers.iter().zip(solutions).enumerate() {
        let Some(sol) = sol else { continue };
        let best = best[k];
        if *name == "vi" {
            println!("gomdp VI again, round-robin with the solvers below: {best:.3} s best of {repeats} (CPU {:.3} s)", best_cpu[k]);
            span_s = span_s.min(best);
            continue;
        }
        let vs_vi = sol.policy.iter().zip(&span.policy).filter(|(a, b)| a != b).count();
        let (vs_star, gap) = star_q_gap(&sol.policy);
        println!(
            "gomdp {name}: {best:.3} s best of {} (CPU {:.3} s); {} sweeps ({} on f32, {} evaluation sweeps, {} pairs eliminated); converged {}; policy differs from VI's in {vs_vi}, from V*'s in {vs_star} states (largest Q*-gap {gap:.2e}); bound {:.3e}",
            if *name == "gs" { 1 } else { repeats },
            best_cpu[k],
            sol.iterations, sol.compact_sweeps, sol.evaluation_sweeps, sol.eliminated_pairs, sol.converged, sol.bound
        );
        write_policy(name, &sol.policy)?;
        others.insert((*name).into(), serde_json::json!({"seconds": best, "cpu_seconds": best_cpu[k], "iterations": sol.iterations, "compact_sweeps": sol.compact_sweeps,
            "evaluation_sweeps": sol.evaluation_sweeps, "eliminated_pairs": sol.eliminated_pairs, "converged": sol.converged, "bound": sol.bound,
            "policy_disagreements_vs_vi": vs_vi, "policy_disagreements_vs_star": vs_star, "max_q_gap_vs_star": gap}));
    }
    let (span_vs_star, span_gap) = star_q_gap(&span.policy);
    println!("gomdp VI policy vs V*'s: {span_vs_star} states differ, largest Q*-gap {span_gap:.2e}; compact set-up (f32 copy) {compact_setup_s:.2} s");
    others.insert("vi".into(), serde_json::json!({"max_q_gap_vs_star": span_gap}));
    drop(compact);

    let mut summary = serde_json::json!({
        "model": path.display().to_string(), "n_states": n, "n_actions": m, "nnz": model.nnz(), "discount": model.discount(),
        "threads": threads, "epsilon": epsilon, "load_s": load_s,
        "bandwidth_bytes_per_s": bandwidth, "bytes_per_sweep": bytes, "bandwidth_bound_s": bound_s,
        "sweep_best_s": best_sweep, "sweep_median_s": median_sweep,
        "sweep_f32_best_s": times32[0], "bytes_per_sweep_f32": bytes32, "layouts": layouts, "layout": format!("{:?}", model.row_layout()),
        "span": {"iterations": span.iterations, "seconds": span_s, "seconds_1_thread": span_1thread_s, "cpu_seconds": span_cpu_s, "cpu_seconds_1_thread": span_1thread_cpu_s, "converged": span.converged, "max_error_vs_star": span_err,
                  "midpoint_error_vs_star": span_mid_err, "policy_disagreements_vs_star": disagree},
        "star": {"iterations": tight.iterations, "seconds": star_s, "bound": star_bound},
        "solvers": others, "compact_setup_s": compact_setup_s,
    });

    if !skip_sup_norm {
        let start = Instant::now();
        let sup = model.value_iteration(&SweepConfig { stopping: StoppingRule::SupNorm { epsilon }, max_iterations: 100_000 })?;
        let sup_s = start.elapsed().as_secs_f64();
        let sup_err = max_abs_diff(&sup.values, &star_values);
        let sup_disagree = sup.policy.iter().zip(&tight.policy).filter(|(a, b)| a != b).count();
        println!(
            "gomdp VI, thesis sup-norm rule eps={epsilon} (eq. 2.20): {} sweeps, {sup_s:.2} s; bound {:.3e} (eq. 2.21), actual error {sup_err:.3e}; policy differs from V*'s in {sup_disagree} states",
            sup.iterations, sup.bound
        );
        summary["sup_norm"] = serde_json::json!({"iterations": sup.iterations, "seconds": sup_s, "bound": sup.bound,
            "max_error_vs_star": sup_err, "policy_disagreements_vs_star": sup_disagree});
    }

    if !skip_reference {
        let mdp = model.to_discounted()?;
        let config = gomdp_mdp::ValueIterationConfig { epsilon: 1e-300, max_iterations: 5 };
        let start = Instant::now();
        let sol = gomdp_mdp::value_iteration(&mdp, &config, &|_, _| {})?;
        let per_sweep = start.elapsed().as_secs_f64() / sol.iterations as f64;
        println!(
            "crate reference value_iteration (per-action CSR): {:.2} ms/sweep ({:.2}x the packed sweep)",
            1e3 * per_sweep,
            per_sweep / best_sweep
        );
        summary["reference_sweep_s"] = serde_json::json!(per_sweep);
    }

    write_npy(&out_dir.join("policy_span.npy"), &Npy::I32(span.policy.iter().map(|a| *a as i32).collect()), &[n])?;
    write_npy(&out_dir.join("values_span.npy"), &Npy::F64(span.values.clone()), &[n])?;
    write_npy(&out_dir.join("policy_star.npy"), &Npy::I32(tight.policy.iter().map(|a| *a as i32).collect()), &[n])?;
    write_npy(&out_dir.join("values_star.npy"), &Npy::F64(star_values), &[n])?;
    std::fs::write(out_dir.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    println!("wrote {}", out_dir.display());
    Ok(())
}

/// User + system CPU seconds of this process so far, from `/proc/self/stat` (Linux; 10 ms
/// ticks), NaN elsewhere. Under contention from other work CPU time moves less than wall time.
fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let Some(rest) = stat.rsplit_once(')').map(|(_, rest)| rest) else { return f64::NAN };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

/// Best wall time of `reps` sweeps from `values` (successor values from `gather` when given) and
/// the CPU seconds per sweep, all threads together.
fn time_sweeps<P: Probability>(model: &PackedMdp<P>, gather: Option<&[f32]>, values: &[f64], reps: usize) -> Result<(f64, f64), BoxError> {
    let n = model.n_states();
    let (mut next, mut policy) = (vec![0.0; n], vec![0u32; n]);
    let mut best = f64::INFINITY;
    let cpu_start = process_cpu_seconds();
    for _ in 0..reps {
        let t = Instant::now();
        match gather {
            Some(gather) => model.sweep_gathering(gather, values, &mut next, &mut policy)?,
            None => model.sweep(values, &mut next, &mut policy)?,
        };
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, (process_cpu_seconds() - cpu_start) / reps as f64))
}

/// Times of `reps` sweeps from `values`, fastest first.
fn best_sweeps<P: Probability>(model: &PackedMdp<P>, values: &[f64], reps: usize) -> Result<Vec<f64>, BoxError> {
    let n = model.n_states();
    let (mut next, mut policy) = (vec![0.0; n], vec![0u32; n]);
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t = Instant::now();
        model.sweep(values, &mut next, &mut policy)?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Bytes per second of a parallel streaming read (sum) of `n_values` f64, best of `reps`.
fn streaming_read_bandwidth(n_values: usize, reps: usize) -> f64 {
    let data: Vec<f64> = (0..n_values).into_par_iter().map(|i| (i % 7) as f64).collect();
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        let total: f64 = data.par_chunks(1 << 16).map(|c| c.iter().sum::<f64>()).sum();
        best = best.min(t.elapsed().as_secs_f64());
        std::hint::black_box(total);
    }
    (n_values * 8) as f64 / best
}

/// A 1-D or 2-D numpy array of one of the dtypes this file uses.
enum Npy {
    I32(Vec<i32>),
    I64(Vec<i64>),
    F64(Vec<f64>),
}

impl Npy {
    fn descr(&self) -> &'static str {
        match self {
            Npy::I32(_) => "<i4",
            Npy::I64(_) => "<i8",
            Npy::F64(_) => "<f8",
        }
    }

    fn bytes(&self) -> Vec<u8> {
        match self {
            Npy::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Npy::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Npy::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
}

/// The `.npy` (format 1.0) encoding of an array.
fn npy_bytes(array: &Npy, shape: &[usize]) -> Vec<u8> {
    let shape_text = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        dims => format!("({})", dims.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    };
    let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape_text}, }}", array.descr());
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend(array.bytes());
    out
}

fn write_npy(path: &Path, array: &Npy, shape: &[usize]) -> Result<(), BoxError> {
    std::fs::write(path, npy_bytes(array, shape))?;
    Ok(())
}

/// Parses a `.npy` payload into an array (1-D, 2-D or scalar, little-endian, C order).
fn parse_npy(name: &str, bytes: &[u8]) -> Result<Npy, BoxError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(format!("entry {name} is not a .npy array").into());
    }
    let (header_len, header_start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(format!("entry {name}: unsupported .npy version {v}").into()),
    };
    let header = std::str::from_utf8(&bytes[header_start..header_start + header_len])?;
    if header.contains("'fortran_order': True") {
        return Err(format!("entry {name}: fortran order is not supported").into());
    }
    let payload = &bytes[header_start + header_len..];
    let array = if header.contains("'<i4'") {
        Npy::I32(payload.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap_or_default())).collect())
    } else if header.contains("'<i8'") {
        Npy::I64(payload.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap_or_default())).collect())
    } else if header.contains("'<f8'") {
        Npy::F64(payload.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default())).collect())
    } else {
        return Err(format!("entry {name}: unsupported dtype in header {header}").into());
    };
    Ok(array)
}

/// Writes an uncompressed zip archive of `.npy` entries (what `numpy.savez` writes).
struct NpzWriter {
    file: BufWriter<File>,
    offset: u64,
    central: Vec<u8>,
    count: u16,
}

impl NpzWriter {
    fn create(path: &Path) -> Result<Self, BoxError> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        Ok(NpzWriter { file: BufWriter::new(File::create(path)?), offset: 0, central: Vec::new(), count: 0 })
    }

    fn add(&mut self, name: &str, array: &Npy, shape: &[usize]) -> Result<(), BoxError> {
        let data = npy_bytes(array, shape);
        let name = format!("{name}.npy");
        let size = u32::try_from(data.len()).map_err(|_| format!("entry {name} exceeds 4 GiB"))?;
        let offset = u32::try_from(self.offset).map_err(|_| "archive exceeds 4 GiB")?;
        let crc = crc32(&data);
        let mut local = Vec::new();
        local.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        local.extend_from_slice(&[20, 0, 0, 0, 0, 0, 0, 0, 0x21, 0]); // version, flags, stored, time, date
        local.extend_from_slice(&crc.to_le_bytes());
        local.extend_from_slice(&size.to_le_bytes());
        local.extend_from_slice(&size.to_le_bytes());
        local.extend_from_slice(&(name.len() as u16).to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        local.extend_from_slice(name.as_bytes());
        self.file.write_all(&local)?;
        self.file.write_all(&data)?;
        self.central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        self.central.extend_from_slice(&[20, 0, 20, 0, 0, 0, 0, 0, 0, 0, 0, 0x21]);
        self.central.extend_from_slice(&crc.to_le_bytes());
        self.central.extend_from_slice(&size.to_le_bytes());
        self.central.extend_from_slice(&size.to_le_bytes());
        self.central.extend_from_slice(&(name.len() as u16).to_le_bytes());
        self.central.extend_from_slice(&[0; 12]); // extra, comment, disk, internal attrs, external attrs
        self.central.extend_from_slice(&offset.to_le_bytes());
        self.central.extend_from_slice(name.as_bytes());
        self.offset += (local.len() + data.len()) as u64;
        self.count += 1;
        Ok(())
    }

    fn finish(mut self) -> Result<(), BoxError> {
        let central_offset = u32::try_from(self.offset).map_err(|_| "archive exceeds 4 GiB")?;
        self.file.write_all(&self.central)?;
        let mut end = Vec::new();
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&[0, 0, 0, 0]);
        end.extend_from_slice(&self.count.to_le_bytes());
        end.extend_from_slice(&self.count.to_le_bytes());
        end.extend_from_slice(&(self.central.len() as u32).to_le_bytes());
        end.extend_from_slice(&central_offset.to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        self.file.write_all(&end)?;
        self.file.flush()?;
        Ok(())
    }
}

/// Reads the entries of an uncompressed `.npz` written by `gen` (or by `numpy.savez` without
/// zip64), checking each entry's CRC-32.
fn read_npz(path: &Path) -> Result<Vec<(String, Npy)>, BoxError> {
    let mut reader = BufReader::new(File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?);
    let mut entries = Vec::new();
    loop {
        let mut head = [0u8; 30];
        reader.read_exact(&mut head)?;
        if u32::from_le_bytes([head[0], head[1], head[2], head[3]]) != 0x0403_4b50 {
            break; // the central directory follows the last entry
        }
        let field = |at: usize| u16::from_le_bytes([head[at], head[at + 1]]);
        let (flags, method) = (field(6), field(8));
        let crc = u32::from_le_bytes([head[14], head[15], head[16], head[17]]);
        let size = u32::from_le_bytes([head[18], head[19], head[20], head[21]]) as usize;
        let (name_len, extra_len) = (field(26) as usize, field(28) as usize);
        let mut name = vec![0u8; name_len + extra_len];
        reader.read_exact(&mut name)?;
        let name = String::from_utf8_lossy(&name[..name_len]).trim_end_matches(".npy").to_string();
        if method != 0 || flags & 0x08 != 0 || size == u32::MAX as usize {
            return Err(format!("{}: entry {name} is compressed, zip64 or streamed; write the file with `vi_bench gen`", path.display()).into());
        }
        let mut data = vec![0u8; size];
        reader.read_exact(&mut data)?;
        if crc32(&data) != crc {
            return Err(format!("{}: entry {name} fails its CRC-32 check", path.display()).into());
        }
        let array = parse_npy(&name, &data)?;
        entries.push((name, array));
    }
    Ok(entries)
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zip requires.
fn crc32(data: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, slot) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
        *slot = c;
    }
    let mut crc = !0u32;
    for byte in data {
        crc = table[((crc ^ u32::from(*byte)) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}
