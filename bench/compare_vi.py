#!/usr/bin/env python3
"""Value iteration on random sparse MDPs: gomdp against pymdptoolbox and mdptoolbox-hiive.

Issue 2, item 6. For each size the script, in one run:

1. writes one model file with gomdp's generator (`vi_bench gen`, fixed seed), an uncompressed
   `.npz` that every tool below reads;
2. times gomdp's packed value iteration on it (`vi_bench solve`: load time, the run with
   pymdptoolbox's span stopping rule, the best sweep beside the measured memory bandwidth and the
   bytes it touches, the thesis's sup-norm rule, and a tight reference V*);
3. times mdptoolbox-hiive's and pymdptoolbox's `ValueIteration.run()` and a plain numpy/scipy CSR
   loop with the same stopping rule and epsilon on the same arrays (set-up timed separately);
4. compares the policies with gomdp's and with the reference V*'s, and the values with V*,
   because the span rule stops with values far from V* (an almost constant offset) while the
   greedy policy is already epsilon-optimal;
5. prints the time ratios;
6. beside the headline (gomdp VI against the toolboxes' ValueIteration) adds extra rows: gomdp's
   certified f32 value iteration, modified policy iteration and Gauss-Seidel value iteration, and
   mdptoolbox-hiive's own PolicyIterationModified and ValueIterationGS, all with the same span
   rule and epsilon, their policies compared with gomdp VI's and V*'s.

Set-up: see bench/README.md (one venv with numpy, scipy, pymdptoolbox, mdptoolbox-hiive).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SIZES = "1000x4,1000x96,10000x4,10000x96,100000x4,100000x96"
QUICK_SIZES = "1000x4,1000x96,10000x4,10000x96"


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", default=DEFAULT_SIZES, help="comma-separated SxA list (default: %(default)s)")
    p.add_argument("--quick", action="store_true", help=f"only {QUICK_SIZES}")
    p.add_argument("--seed", type=int, default=0, help="model seed (default: %(default)s)")
    p.add_argument("--epsilon", type=float, default=0.01, help="pymdptoolbox's epsilon (default: %(default)s)")
    p.add_argument("--discount", type=float, default=0.99, help="discount (default: %(default)s)")
    p.add_argument("--work-dir", default="/tmp/gomdp-bench", help="where models and results go (default: %(default)s)")
    p.add_argument("--runner", default=None, help="path to a built vi_bench example (default: build it with cargo)")
    p.add_argument("--pymdptoolbox-max-states", type=int, default=10_000,
                   help="skip pymdptoolbox above this many states (default: %(default)s)")
    p.add_argument("--skip-sup-norm", action="store_true", help="skip gomdp's sup-norm (thesis eq. 2.20) run")
    p.add_argument("--repeats", type=int, default=3, help="timed runs per tool, the best is kept (default: %(default)s)")
    p.add_argument("--json", default=None, help="also write all results to this JSON file")
    p.add_argument("--gs-max-pairs", type=int, default=4000,
                   help="run Gauss-Seidel (gomdp's, and hiive's ValueIterationGS: a Python loop over states and actions "
                        "on dense matrices) only up to this many state-action pairs (default: %(default)s)")
    p.add_argument("--mpi-max-states", type=int, default=10000,
                   help="run hiive's PolicyIterationModified only up to this many states: its policy evaluation "
                        "builds a dense S x S matrix (default: %(default)s)")
    p.add_argument("--skip-layouts", action="store_true", help="skip vi_bench's per-layout sweep timings")
    return p.parse_args()


def build_runner():
    cmd = ["cargo", "build", "--release", "-p", "gomdp-mdp", "--example", "vi_bench"]
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return str(target / "release" / "examples" / "vi_bench")


def load_model(path):
    """The model as pymdptoolbox wants it: a tuple of A sparse S x S matrices and an (S, A) reward."""
    z = np.load(path)
    n, m = (int(x) for x in z["config"][:2])
    indptr, indices, data = z["indptr"], z["indices"], z["data"]
    transitions = []
    for a in range(m):
        ptr = indptr[a * n:(a + 1) * n + 1]
        lo, hi = int(ptr[0]), int(ptr[-1])
        transitions.append(sp.csr_matrix((data[lo:hi], indices[lo:hi], ptr - lo), shape=(n, n)))
    stacked = sp.csr_matrix((data, indices, indptr), shape=(m * n, n))
    return n, m, float(z["discount"]), tuple(transitions), np.ascontiguousarray(z["rewards"]), stacked


def fast_bound_iter(self, epsilon):
    """Vectorised equivalent of (py)mdptoolbox's ValueIteration._boundIter.

    The original builds an A x S dense array for every state (O(S^2 A) time: hours at S = 1e5);
    this computes the same k = 1 - sum_j min_{s,a} P(j | s, a) (Puterman 1994, Theorem 6.6.6) and
    the same max_iter column-wise. The script checks both agree at S = 1000.
    """
    gamma = self.gamma if hasattr(self, "gamma") else self.discount
    h = np.full(self.S, np.inf)
    for a in range(self.A):
        csc = sp.csc_matrix(self.P[a])
        counts = np.diff(csc.indptr)
        colmin = np.zeros(self.S)
        full = np.flatnonzero(counts == self.S)
        for j in full:  # only columns with no structural zero have a positive minimum
            colmin[j] = csc.data[csc.indptr[j]:csc.indptr[j + 1]].min()
        h = np.minimum(h, colmin)
    k = 1 - h.sum()
    _, value = self._bellmanOperator()
    span = float(np.ptp(value - self.V))
    max_iter = math.log((epsilon * (1 - gamma) / gamma) / span) / math.log(gamma * k)
    self.max_iter = int(math.ceil(max_iter))


def run_toolbox(name, cls, transitions, rewards, discount, epsilon, patch_bound, repeats, **kwargs):
    original = getattr(cls, "_boundIter", None)
    if patch_bound and original is not None:
        cls._boundIter = fast_bound_iter
    try:
        t0 = time.perf_counter()
        vi = cls(transitions, rewards, discount, epsilon=epsilon, **kwargs)
        setup = time.perf_counter() - t0
    finally:
        if original is not None:
            cls._boundIter = original
    v0 = np.array(vi.V, dtype=np.float64).copy()  # zeros for VI and GS, min(R)/(1-gamma) for MPI
    run, cpu = math.inf, math.inf
    for _ in range(repeats):
        vi.V, vi.iter = v0.copy(), 0  # run() starts from the current V and iteration count
        t0, c0 = time.perf_counter(), time.process_time()
        vi.run()
        run, cpu = min(run, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return {"tool": name, "setup_s": setup, "run_s": run, "cpu_s": cpu, "iterations": int(vi.iter), "max_iter": int(vi.max_iter),
            "policy": np.asarray(vi.policy, dtype=np.int64), "values": np.asarray(vi.V, dtype=np.float64)}


def run_numpy(stacked, rewards, n, m, discount, epsilon, repeats):
    """A plain scipy CSR loop with the span rule: the floor a Python user gets without a toolbox."""
    r_stack = np.ascontiguousarray(rewards.T).ravel()  # action-major, like the stacked rows
    thresh = epsilon * (1 - discount) / discount
    best, cpu = math.inf, math.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        v = np.zeros(n)
        it = 0
        while True:
            it += 1
            q = (r_stack + discount * (stacked @ v)).reshape(m, n)
            v_new = q.max(axis=0)
            policy = q.argmax(axis=0)
            variation = np.ptp(v_new - v)
            v = v_new
            if variation < thresh or it >= 100_000:
                break
        best, cpu = min(best, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return {"tool": "numpy CSR loop", "setup_s": 0.0, "run_s": best, "cpu_s": cpu, "iterations": it,
            "policy": policy.astype(np.int64), "values": v}


def ratio(a, b):
    """a / b, NaN when b is 0 (CPU times of runs shorter than the 10 ms clock tick)."""
    return a / b if b > 0 else float("nan")


def main():
    args = parse_args()
    sizes = QUICK_SIZES if args.quick else args.sizes
    work = Path(args.work_dir)
    work.mkdir(parents=True, exist_ok=True)
    runner = args.runner or build_runner()

    import hiive.mdptoolbox.mdp as hiive_mdp
    import mdptoolbox.mdp as pymdp_mdp

    print(f"machine: {os.cpu_count()} cores; load average {os.getloadavg()} (shared with other work)")
    import scipy
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}")
    all_results = []
    for size in sizes.split(","):
        n, m = (int(x) for x in size.lower().split("x"))
        model = work / f"random_S{n}_A{m}_succ4-8_g{args.discount}_seed{args.seed}.npz"
        out_dir = model.with_suffix(".gomdp")
        print(f"\n=== S={n} A={m} seed={args.seed} epsilon={args.epsilon} ===", flush=True)
        subprocess.run([runner, "gen", "--states", str(n), "--actions", str(m), "--discount", str(args.discount),
                        "--seed", str(args.seed), "--out", str(model)], check=True)
        solve = [runner, "solve", str(model), "--epsilon", str(args.epsilon), "--out-dir", str(out_dir),
                 "--repeats", str(args.repeats)]
        if args.skip_sup_norm:
            solve.append("--skip-sup-norm")
        if args.skip_layouts:
            solve.append("--skip-layouts")
        if n * m > args.gs_max_pairs:
            solve.append("--skip-gs")
        if n * m > 1_000_000:
            solve.append("--skip-reference")  # the per-action copy would double the memory
        subprocess.run(solve, check=True)
        gomdp = json.loads((out_dir / "summary.json").read_text())
        gomdp_policy = np.load(out_dir / "policy_span.npy").astype(np.int64)
        star_policy = np.load(out_dir / "policy_star.npy").astype(np.int64)
        star_values = np.load(out_dir / "values_star.npy")

        t0 = time.perf_counter()
        n, m, discount, transitions, rewards, stacked = load_model(model)
        load_s = time.perf_counter() - t0
        print(f"python load (np.load + scipy CSR per action): {load_s:.3f} s", flush=True)

        rows = [run_numpy(stacked, rewards, n, m, discount, args.epsilon, args.repeats)]
        patch = n > 1000
        hiive = run_toolbox("mdptoolbox-hiive", hiive_mdp.ValueIteration, transitions, rewards, discount, args.epsilon,
                            patch, args.repeats, skip_check=True)
        rows.append(hiive)
        if not patch:
            check = run_toolbox("hiive (fast bound)", hiive_mdp.ValueIteration, transitions, rewards, discount,
                                args.epsilon, True, 1, skip_check=True)
            assert check["max_iter"] == hiive["max_iter"], (check["max_iter"], hiive["max_iter"])
            print(f"fast _boundIter agrees with the original: max_iter {hiive['max_iter']} "
                  f"(original set-up {hiive['setup_s']:.2f} s, fast {check['setup_s']:.2f} s)")
        extra = []
        if n <= args.mpi_max_states:
            # hiive's policy evaluation builds a dense S x S matrix (80 GB at S = 1e5).
            extra.append(run_toolbox("hiive MPI", hiive_mdp.PolicyIterationModified, transitions, rewards, discount,
                                     args.epsilon, False, args.repeats, skip_check=True))
        else:
            print(f"note: hiive PolicyIterationModified skipped at S={n} (> {args.mpi_max_states}): it builds a dense "
                  f"S x S policy matrix ({8 * n * n / 1e9:.0f} GB)")
        if n * m <= args.gs_max_pairs:
            # hiive's ValueIterationGS fails on scipy sparse rows (float() of a 1-element array): dense P.
            dense = tuple(t.toarray() for t in transitions)
            extra.append(run_toolbox("hiive GS", hiive_mdp.ValueIterationGS, dense, rewards, discount,
                                     args.epsilon, patch, 1, skip_check=True))
            del dense
        if n <= args.pymdptoolbox_max_states:
            rows.append(run_toolbox("pymdptoolbox", pymdp_mdp.ValueIteration, transitions, rewards, discount,
                                    args.epsilon, patch, args.repeats))
        else:
            print(f"note: pymdptoolbox skipped at S={n} (> {args.pymdptoolbox_max_states}): its input check and "
                  "dense set-up take minutes and run out of memory at this size")

        g_run = gomdp["span"]["seconds"]
        g_cpu1 = gomdp["span"]["cpu_seconds_1_thread"]
        print(f"load average now {os.getloadavg()[0]:.1f}; 'x gomdp' = run time / gomdp's (2 threads), "
              f"'cpu x' = CPU time / gomdp's on 1 thread")
        print(f"\n{'tool':<20} {'setup s':>9} {'run s':>9} {'cpu s':>8} {'iters':>6} {'x gomdp':>8} {'cpu x':>6} "
              f"{'pol!=gomdp':>10} {'pol!=V*':>8} {'max|V-V*|':>10}")
        for label, run_s, cpu_s in [("gomdp (span rule)", g_run, gomdp["span"]["cpu_seconds"]),
                                    ("gomdp (1 thread)", gomdp["span"]["seconds_1_thread"], g_cpu1)]:
            print(f"{label:<20} {gomdp['load_s']:>9.3f} {run_s:>9.4f} {cpu_s:>8.2f} {gomdp['span']['iterations']:>6} "
                  f"{ratio(run_s, g_run):>8.2f} {ratio(cpu_s, g_cpu1):>6.2f} {0:>10} "
                  f"{gomdp['span']['policy_disagreements_vs_star']:>8} {gomdp['span']['max_error_vs_star']:>10.3f}")
        result = {"n_states": n, "n_actions": m, "nnz": gomdp["nnz"], "gomdp": gomdp, "python_load_s": load_s, "tools": []}
        for row in rows:
            run_ratio = ratio(row["run_s"], g_run)
            diff_gomdp = int(np.sum(row["policy"] != gomdp_policy))
            diff_star = int(np.sum(row["policy"] != star_policy))
            err = float(np.max(np.abs(row["values"] - star_values)))
            print(f"{row['tool']:<20} {row['setup_s']:>9.3f} {row['run_s']:>9.4f} {row['cpu_s']:>8.2f} {row['iterations']:>6} "
                  f"{run_ratio:>8.2f} {ratio(row['cpu_s'], g_cpu1):>6.2f} {diff_gomdp:>10} {diff_star:>8} {err:>10.3f}")
            result["tools"].append({k: v for k, v in row.items() if k not in ("policy", "values")}
                                   | {"ratio_vs_gomdp": run_ratio, "policy_disagreements_vs_gomdp": diff_gomdp,
                                      "policy_disagreements_vs_star": diff_star, "max_error_vs_star": err})
        # Extra rows: gomdp's other solvers and hiive's, same rule; 'x gomdp' is against gomdp VI.
        print(f"\nextra rows (same span rule, epsilon {args.epsilon}; 'x gomdp' against gomdp VI's {g_run:.4f} s; "
              f"gomdp iters: full sweeps, +f32 or +evaluation sweeps)")
        print(f"{'tool':<20} {'run s':>9} {'iters':>10} {'x gomdp':>8} {'pol!=gomdp':>10} {'pol!=V*':>8} {'max Q*-gap':>10}")
        result["extra"] = []
        labels = {"vi_ae": "gomdp VI+elim", "compact": "gomdp f32 VI", "compact_f32_gather": "gomdp f32 VI+gather", "mpi": "gomdp MPI", "gs": "gomdp GS"}
        for key, label in labels.items():
            if key not in gomdp.get("solvers", {}):
                continue
            g = gomdp["solvers"][key]
            iters = f"{g['iterations']}" + (f"+{g['evaluation_sweeps']}e" if g["evaluation_sweeps"] else "") + \
                (f" ({g['compact_sweeps']} f32)" if g["compact_sweeps"] else "")
            print(f"{label:<20} {g['seconds']:>9.4f} {iters:>10} {ratio(g['seconds'], g_run):>8.2f} "
                  f"{g['policy_disagreements_vs_vi']:>10} {g['policy_disagreements_vs_star']:>8} {g['max_q_gap_vs_star']:>10.2e}")
            result["extra"].append({"tool": label} | g)
        for row in extra:
            diff_gomdp = int(np.sum(row["policy"] != gomdp_policy))
            diff_star = int(np.sum(row["policy"] != star_policy))
            print(f"{row['tool']:<20} {row['run_s']:>9.4f} {row['iterations']:>10} {ratio(row['run_s'], g_run):>8.2f} "
                  f"{diff_gomdp:>10} {diff_star:>8} {'':>10}")
            result["extra"].append({k: v for k, v in row.items() if k not in ("policy", "values")}
                                   | {"ratio_vs_gomdp": ratio(row["run_s"], g_run), "policy_disagreements_vs_gomdp": diff_gomdp,
                                      "policy_disagreements_vs_star": diff_star})
        for key, label in [("vi_ae", "gomdp VI+elim"), ("compact_f32_gather", "gomdp f32 VI+gather"), ("compact", "gomdp f32 VI"),
                           ("mpi", "gomdp MPI")]:
            if key in gomdp.get("solvers", {}):
                print(f"hiive VI / {label}: {ratio(hiive['run_s'], gomdp['solvers'][key]['seconds']):.2f}")
        if extra and extra[0]["tool"] == "hiive MPI" and "mpi" in gomdp.get("solvers", {}):
            print(f"hiive MPI / gomdp MPI: {ratio(extra[0]['run_s'], gomdp['solvers']['mpi']['seconds']):.2f}")
        print(f"hiive VI / gomdp VI (the headline): {ratio(hiive['run_s'], g_run):.2f}")
        for layout in gomdp.get("layouts", []):
            print(f"  sweep layout {layout['layout']:<7} {layout['precision']:<15} {1e3 * layout['sweep_best_s']:>8.2f} ms "
                  f"{layout['bytes_per_sweep'] / 1e6:>8.1f} MB  sweep/bound "
                  f"{layout['sweep_best_s'] * gomdp['bandwidth_bytes_per_s'] / layout['bytes_per_sweep']:.2f}")
        sweep, bound = gomdp["sweep_best_s"], gomdp["bandwidth_bound_s"]
        print(f"gomdp sweep: {1e3 * sweep:.2f} ms best; {gomdp['bytes_per_sweep'] / 1e6:.1f} MB touched; "
              f"bandwidth {gomdp['bandwidth_bytes_per_s'] / 1e9:.2f} GB/s (streaming read, same run) -> "
              f"bound {1e3 * bound:.2f} ms; sweep/bound {sweep / bound:.2f}")
        if "sup_norm" in gomdp:
            s = gomdp["sup_norm"]
            print(f"gomdp thesis rule (eq. 2.20, sup-norm <= {args.epsilon}): {s['iterations']} sweeps, {s['seconds']:.2f} s, "
                  f"bound {s['bound']:.3f}, error vs V* {s['max_error_vs_star']:.3f}")
        all_results.append(result)
        del transitions, stacked, rows, hiive, extra

    if args.json:
        Path(args.json).write_text(json.dumps(all_results, indent=2))
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
