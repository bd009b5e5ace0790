//! The value function on the 152 x 152 grid: Bellman's equation 5.2 by Algorithm 8.6, with each
//! grid point's successor per action precomputed once so that every iteration is a gather.

use rayon::prelude::*;

use crate::chart::{Chart, Target};
use crate::config::{CrashCheck, NavConfig};
use crate::error::{Error, Result};
use crate::scenario::{CORNER_TIE, Grid, path_is_clear, wrap_index};

/// Successor code of an action that crashes (eq. 5.1: t' < 1).
const CRASH: u32 = u32::MAX;
/// Successor code of an action that ends inside the target.
const TARGET: u32 = u32::MAX - 1;
/// Iteration budget of Algorithm 8.6 (it stops after finitely many sweeps; ~30 in practice).
const MAX_ITERATIONS: usize = 5_000;
/// Steps of an unreachable cell.
pub const UNREACHABLE: u16 = u16::MAX;
/// Euler sub-steps of the true-current oracle (each a straight segment checked cell by cell).
const ORACLE_SUBSTEPS: usize = 8;
/// Cells per rayon task of one sweep.
const CHUNK: usize = 256;

/// Which current the dynamic programme assumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurrentModel {
    /// W = 0: the agent's knowledge (thesis §5.3.1, figure 5.2e).
    Still,
    /// The true current for `w_max` (the oracle of figure 5.2f), integrated by 8 Euler sub-steps
    /// with the current at each sub-step's cell centre.
    True {
        /// Maximum current.
        w_max: f64,
    },
}

/// How V is read between grid points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Interpolation {
    /// The value of the cell containing the point (what the DP itself uses for successors).
    Nearest,
    /// Bilinear between the four surrounding cell centres, over the water ones only (hazard
    /// cells' -100 is not smeared into the coast: crashes are caught by the path check instead).
    Bilinear,
}

/// A converged value function V(x, y) on the grid (eq. 5.2), with the greedy policy's number of
/// moves to the target per cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueFunction {
    values: Vec<f64>,
    steps: Vec<u16>,
    iterations: usize,
}

impl ValueFunction {
    /// Solves eq. 5.2 by Algorithm 8.6: V_0 = 0, V_n = max_a r + gamma V_{n-1}(a_M(., W)) until
    /// ‖V_n - V_{n-1}‖_inf = 0. Hazard cells hold the crash reward and cells whose centre lies in
    /// the target the target reward (both terminal); an action's successor is the cell containing
    /// its end point, or crash / target.
    ///
    /// Deviation: Algorithm 8.6 is written as cost minimisation; this is the same recursion as
    /// reward maximisation (eq. 5.2).
    pub fn solve(
        config: &NavConfig,
        chart: &Chart,
        target: &Target,
        grid: &Grid,
        hazard: &[bool],
        model: CurrentModel,
    ) -> Result<ValueFunction> {
        let succ = Successors::build(config, chart, target, grid, hazard, model);
        succ.iterate(config, grid, hazard, target)
    }

    /// Values at the cell centres, row-major.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Moves the greedy grid policy needs from each cell to the target ([`UNREACHABLE`] if it
    /// never arrives; 0 on target cells).
    #[must_use]
    pub fn steps(&self) -> &[u16] {
        &self.steps
    }

    /// Sweeps Algorithm 8.6 needed.
    #[must_use]
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// V at a continuous point.
    #[must_use]
    pub fn at(&self, grid: &Grid, hazard: &[bool], p: [f64; 2], interp: Interpolation) -> f64 {
        match interp {
            Interpolation::Nearest => self.values[grid.cell(p[0], p[1])],
            Interpolation::Bilinear => {
                let n = grid.n as i64;
                let (u, v) = (p[0] / grid.h - 0.5, p[1] / grid.h - 0.5);
                let (i0, j0) = (u.floor(), v.floor());
                let (fx, fy) = (u - i0, v - j0);
                let (i0, j0) = (wrap_index(i0 as i64, n), wrap_index(j0 as i64, n));
                let (i1, j1) = (if i0 + 1 == n { 0 } else { i0 + 1 }, if j0 + 1 == n { 0 } else { j0 + 1 });
                let (mut sum, mut wsum) = (0.0, 0.0);
                for (j, wy) in [(j0, 1.0 - fy), (j1, fy)] {
                    for (i, wx) in [(i0, 1.0 - fx), (i1, fx)] {
                        let c = (j * n + i) as usize;
                        let w = wx * wy;
                        if !hazard[c] && w > 0.0 {
                            sum += w * self.values[c];
                            wsum += w;
                        }
                    }
                }
                if wsum > 0.0 { sum / wsum } else { self.values[grid.cell(p[0], p[1])] }
            }
        }
    }
}

/// Each cell's successor code per movement action: a cell index, [`CRASH`] or [`TARGET`].
struct Successors {
    codes: Vec<u32>,
    n_moves: usize,
    fuel: Vec<f64>,
}

impl Successors {
    fn build(
        config: &NavConfig,
        chart: &Chart,
        target: &Target,
        grid: &Grid,
        hazard: &[bool],
        model: CurrentModel,
    ) -> Successors {
        let n_moves = config.n_moves();
        let moves: Vec<[f64; 2]> = (0..n_moves).map(|a| config.movement(a)).collect();
        let currents: Option<Vec<[f64; 2]>> = match model {
            CurrentModel::Still => None,
            CurrentModel::True { w_max } => Some(
                (0..grid.len())
                    .into_par_iter()
                    .map_init(Vec::new, |scratch, c| {
                        let p = grid.centre(c);
                        chart.current(p[0], p[1], w_max, scratch)
                    })
                    .collect(),
            ),
        };
        let size = chart.size();
        let mut codes = vec![CRASH; grid.len() * n_moves];
        match &currents {
            None => still_successors(config, target, grid, hazard, &mut codes),
            Some(w) => codes.par_chunks_mut(n_moves).enumerate().for_each(|(c, row)| {
                if hazard[c] {
                    return;
                }
                let p = grid.centre(c);
                for (a, code) in row.iter_mut().enumerate() {
                    *code = match euler_path(grid, hazard, w, p, moves[a], ORACLE_SUBSTEPS, config.crash_check) {
                        None => CRASH,
                        Some(e) if target.contains(e[0], e[1], size) => TARGET,
                        Some(e) => grid.cell(e[0], e[1]) as u32,
                    };
                }
            }),
        }
        let fuel = (0..n_moves).map(|a| config.fuel_reward(a)).collect();
        Successors { codes, n_moves, fuel }
    }

    fn iterate(&self, config: &NavConfig, grid: &Grid, hazard: &[bool], target: &Target) -> Result<ValueFunction> {
        let size = grid.size;
        let fixed: Vec<Option<f64>> = (0..grid.len())
            .map(|c| {
                let p = grid.centre(c);
                if hazard[c] {
                    Some(config.crash_reward)
                } else if target.contains(p[0], p[1], size) {
                    Some(config.target_reward)
                } else {
                    None
                }
            })
            .collect();
        let (gamma, crash, goal) = (config.discount, config.crash_reward, config.target_reward);
        // Branch-free gathers: crash and target become two extra slots holding r / gamma.
        let n_cells = grid.len();
        let gather: Vec<u32> = self
            .codes
            .iter()
            .map(|&c| match c {
                CRASH => n_cells as u32,
                TARGET => n_cells as u32 + 1,
                d => d,
            })
            .collect();
        let mut old: Vec<f64> = fixed.iter().map(|f| f.unwrap_or(0.0)).collect();
        old.extend([crash / gamma, goal / gamma]);
        let mut new = old.clone();
        let mut iterations = 0;
        loop {
            iterations += 1;
            let change = new[..n_cells]
                .par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(k, chunk)| {
                    let mut change: f64 = 0.0;
                    for (i, v) in chunk.iter_mut().enumerate() {
                        let c = k * CHUNK + i;
                        if fixed[c].is_some() {
                            continue;
                        }
                        let row = &gather[c * self.n_moves..(c + 1) * self.n_moves];
                        let mut best = f64::NEG_INFINITY;
                        for (&d, fuel) in row.iter().zip(&self.fuel) {
                            best = best.max(fuel + gamma * old[d as usize]);
                        }
                        change = change.max((best - old[c]).abs());
                        *v = best;
                    }
                    change
                })
                .reduce(|| 0.0, f64::max);
            std::mem::swap(&mut old, &mut new);
            if change == 0.0 {
                break;
            }
            if iterations >= MAX_ITERATIONS {
                return Err(Error::NoConvergence { iterations, change });
            }
        }
        old.truncate(n_cells);
        let steps = self.steps(&old, &fixed, config);
        Ok(ValueFunction { values: old, steps, iterations })
    }

    /// Moves to the target under the greedy policy of the converged `values`.
    fn steps(&self, values: &[f64], fixed: &[Option<f64>], config: &NavConfig) -> Vec<u16> {
        let gamma = config.discount;
        let greedy: Vec<u32> = (0..values.len())
            .map(|c| {
                let row = &self.codes[c * self.n_moves..(c + 1) * self.n_moves];
                let mut best = (CRASH, f64::NEG_INFINITY);
                for (code, fuel) in row.iter().zip(&self.fuel) {
                    let q = fuel
                        + match *code {
                            CRASH => config.crash_reward,
                            TARGET => config.target_reward,
                            d => gamma * values[d as usize],
                        };
                    if q > best.1 {
                        best = (*code, q);
                    }
                }
                best.0
            })
            .collect();
        let is_goal = |c: usize| fixed[c].is_some_and(|v| v == config.target_reward && v != config.crash_reward);
        let mut steps: Vec<u16> = (0..values.len()).map(|c| if is_goal(c) { 0 } else { UNREACHABLE }).collect();
        for c in 0..values.len() {
            if fixed[c].is_none() && greedy[c] == TARGET {
                steps[c] = 1;
            }
        }
        loop {
            let mut changed = false;
            for c in 0..values.len() {
                if fixed[c].is_some() || values[c] <= 0.0 {
                    continue;
                }
                let g = greedy[c];
                if g == CRASH || g == TARGET {
                    continue;
                }
                let s = steps[g as usize];
                if s != UNREACHABLE && s + 1 < steps[c] {
                    steps[c] = s + 1;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        steps
    }
}

/// Successors for W = 0. The cells a straight move's crash check visits are the same offsets for
/// every cell, and along one heading a slower action's are a prefix of the fastest one's: so per
/// heading we walk the fastest move's offsets once per cell (in a padded copy of the raster, no
/// wrapping) and read every speed's crash test off the first hazard. With
/// [`CrashCheck::CellCentre`] the offsets are those of the path from the cell centre (identical to
/// [`path_is_clear`] from the centre); with [`CrashCheck::WholeCell`] those of the square the cell
/// sweeps ([`swept_cells`]).
fn still_successors(config: &NavConfig, target: &Target, grid: &Grid, hazard: &[bool], codes: &mut [u32]) {
    let n = grid.n as i64;
    let n_moves = config.n_moves();
    let size = grid.size;
    let s_max = config.speeds.iter().copied().fold(0.0, f64::max);
    // Relative offsets (dx, dy) of the fastest move per heading, ascending in the path parameter
    // (a fraction of the fastest move) at which each cell is entered: a speed of fraction f
    // crashes when a hazard is entered at t <= f (cell centre) or at some t < f (whole cell, whose
    // square overlaps a cell on an open interval of t).
    let heading_paths: Vec<Vec<(i64, i64, f64)>> = (0..config.headings)
        .map(|k| {
            let m = config.movement((config.speeds.len() - 1) * config.headings + k);
            let d = [m[0] / grid.h, m[1] / grid.h];
            match config.crash_check {
                CrashCheck::CellCentre => relative_cells(d),
                CrashCheck::WholeCell => swept_cells(d),
            }
        })
        .collect();
    let strict = config.crash_check == CrashCheck::WholeCell;
    let pad = heading_paths.iter().flatten().map(|&(dx, dy, _)| dx.abs().max(dy.abs())).max().unwrap_or(0) + 1;
    let width = n + 2 * pad;
    let padded: Vec<bool> = (0..width * width)
        .map(|k| {
            let (px, py) = (k % width - pad, k / width - pad);
            hazard[(py.rem_euclid(n) * n + px.rem_euclid(n)) as usize]
        })
        .collect();
    // Cells whose centre is within r + h of the target centre may end an action inside it.
    let near_target: Vec<bool> = (0..grid.len())
        .map(|c| {
            let p = grid.centre(c);
            let (dx, dy) = (crate::chart::torus_delta(target.x, p[0], size), crate::chart::torus_delta(target.y, p[1], size));
            (dx * dx + dy * dy).sqrt() <= target.radius + grid.h
        })
        .collect();
    let moves: Vec<[f64; 2]> = (0..n_moves).map(|a| config.movement(a)).collect();
    let fractions: Vec<f64> = config.speeds.iter().map(|&s| if s_max > 0.0 { s / s_max } else { 0.0 }).collect();
    let end_offsets: Vec<(i64, i64)> = (0..n_moves)
        .map(|a| {
            let m = config.movement(a);
            ((0.5 + m[0] / grid.h).floor() as i64, (0.5 + m[1] / grid.h).floor() as i64)
        })
        .collect();
    codes.par_chunks_mut(n_moves).enumerate().for_each(|(c, row)| {
        if hazard[c] {
            return;
        }
        let (ix, iy) = ((c as i64) % n, (c as i64) / n);
        let base = (iy + pad) * width + (ix + pad);
        let centre = grid.centre(c);
        for (k, path) in heading_paths.iter().enumerate() {
            let first_hazard = path
                .iter()
                .find(|&&(dx, dy, _)| padded[(base + dy * width + dx) as usize])
                .map_or(f64::INFINITY, |&(_, _, t)| t);
            for (l, &frac) in fractions.iter().enumerate() {
                let a = l * config.headings + k;
                let crashes = if strict { first_hazard < frac } else { first_hazard <= frac };
                row[a] = if crashes {
                    CRASH
                } else {
                    let (ex, ey) = end_offsets[a];
                    let d = (wrap_index(iy + ey, n) * n + wrap_index(ix + ex, n)) as usize;
                    let m = moves[a];
                    if near_target[d] && target.contains(centre[0] + m[0], centre[1] + m[1], size) {
                        TARGET
                    } else {
                        d as u32
                    }
                };
            }
        }
    });
}

/// The cells (relative to the start cell) crossed by the segment from (0.5, 0.5) to
/// (0.5, 0.5) + d in cell units, with the fraction of the segment at which each is entered.
fn relative_cells(d: [f64; 2]) -> Vec<(i64, i64, f64)> {
    let (u0, w0) = (0.5, 0.5);
    let (ex, ey) = ((u0 + d[0]).floor() as i64, (w0 + d[1]).floor() as i64);
    let (mut nx, mut ny) = (ex.abs(), ey.abs());
    let (sx, sy) = (if d[0] > 0.0 { 1 } else { -1 }, if d[1] > 0.0 { 1 } else { -1 });
    let tdx = if d[0] != 0.0 { 1.0 / d[0].abs() } else { f64::INFINITY };
    let tdy = if d[1] != 0.0 { 1.0 / d[1].abs() } else { f64::INFINITY };
    let (mut tx, mut ty) = (0.5 * tdx, 0.5 * tdy);
    let (mut ix, mut iy) = (0, 0);
    let mut out = vec![(0, 0, 0.0)];
    while nx > 0 || ny > 0 {
        if nx > 0 && ny > 0 && (tx - ty).abs() <= CORNER_TIE {
            // Through a corner: both side cells, then the diagonal one (as in `path_is_clear`).
            out.push((ix + sx, iy, tx));
            out.push((ix, iy + sy, tx));
            ix += sx;
            iy += sy;
            out.push((ix, iy, tx));
            tx += tdx;
            ty += tdy;
            nx -= 1;
            ny -= 1;
        } else if ny == 0 || (nx > 0 && tx <= ty) {
            ix += sx;
            out.push((ix, iy, tx));
            tx += tdx;
            nx -= 1;
        } else {
            iy += sy;
            out.push((ix, iy, ty));
            ty += tdy;
            ny -= 1;
        }
    }
    out
}

/// The cells (relative to the start cell [0, 1)^2, in cell units) that the start cell overlaps
/// while it is translated by t d, t in [0, 1], with the infimum of the t at which each is first
/// overlapped, ascending: a move of fraction f of `d` passes, from some point of the start cell,
/// through exactly the cells entered at some t < f (for f > 0; the start cell itself at every t).
///
/// The translated half-open square [t dx, t dx + 1) x [t dy, t dy + 1) overlaps cell (i, j) when
/// |t dx - i| < 1 and |t dy - j| < 1, an open interval of t per axis. Overlaps thinner than
/// [`CORNER_TIE`] cells are ignored, so a heading whose sine or cosine is a rounding error (north:
/// cos(pi/2) = 6e-17) does not touch the next column.
fn swept_cells(d: [f64; 2]) -> Vec<(i64, i64, f64)> {
    let reach = |u: f64| u.abs().ceil() as i64 + 1;
    let mut out = Vec::new();
    for j in -reach(d[1])..=reach(d[1]) {
        let Some((ly, hy)) = overlap_interval(0.0, d[1], j) else { continue };
        for i in -reach(d[0])..=reach(d[0]) {
            let Some((lx, hx)) = overlap_interval(0.0, d[0], i) else { continue };
            let (lo, hi) = (lx.max(ly).max(0.0), hx.min(hy).min(1.0));
            // Overlapped at some t in [0, 1]: the start cell from t = 0 on, others from t > lo.
            if (i, j) == (0, 0) {
                out.push((0, 0, f64::NEG_INFINITY));
            } else if lo < hi {
                out.push((i, j, lo));
            }
        }
    }
    out.sort_by(|a, b| a.2.total_cmp(&b.2));
    out
}

/// End of the path p' = M + W(cell(p)) from the centre `p` of a cell over one time unit, by
/// `substeps` Euler steps each checked against the hazard raster; `None` on a crash. With
/// [`CrashCheck::WholeCell`] each step checks the square of side h around the path point (the
/// cell, carried along: under this integration every point of the cell moves with the centre's
/// current), with the cell-centre rule the path point alone.
fn euler_path(
    grid: &Grid,
    hazard: &[bool],
    w: &[[f64; 2]],
    p: [f64; 2],
    m: [f64; 2],
    substeps: usize,
    check: CrashCheck,
) -> Option<[f64; 2]> {
    let dt = 1.0 / substeps as f64;
    let mut x = p;
    for _ in 0..substeps {
        let wc = w[grid.cell(x[0], x[1])];
        let v = [(m[0] + wc[0]) * dt, (m[1] + wc[1]) * dt];
        let clear = match check {
            CrashCheck::CellCentre => path_is_clear(grid, hazard, x, v),
            CrashCheck::WholeCell => square_path_is_clear(grid, hazard, [x[0] / grid.h - 0.5, x[1] / grid.h - 0.5], [v[0] / grid.h, v[1] / grid.h]),
        };
        if !clear {
            return None;
        }
        x = [x[0] + v[0], x[1] + v[1]];
    }
    Some(x)
}

/// The open interval of t over which the unit interval [o + t u, o + t u + 1) overlaps the cell
/// interval [k, k + 1) by more than [`CORNER_TIE`] (|o + t u - k| < 1 - tie), or `None`.
#[inline]
fn overlap_interval(o: f64, u: f64, k: i64) -> Option<(f64, f64)> {
    let w = 1.0 - CORNER_TIE;
    let k = k as f64 - o;
    if u == 0.0 {
        return (k.abs() < w).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((k - w) / u, (k + w) / u);
    Some(if u > 0.0 { (a, b) } else { (b, a) })
}

/// Whether the square [x, x + 1) x [y, y + 1) (lower corner `corner`, in cell units) misses
/// every hazard cell while it is translated by t d, t in [0, 1] (the whole-cell crash check of
/// one straight segment, periodic).
fn square_path_is_clear(grid: &Grid, hazard: &[bool], corner: [f64; 2], d: [f64; 2]) -> bool {
    let n = grid.n as i64;
    // Cell i can overlap [o + t u, o + t u + 1) only if o + min(u, 0) - 1 < i < o + max(u, 0) + 1.
    let range = |o: f64, u: f64| ((o + u.min(0.0)).floor() as i64, (o + u.max(0.0)).ceil() as i64);
    let (jlo, jhi) = range(corner[1], d[1]);
    let (ilo, ihi) = range(corner[0], d[0]);
    for j in jlo..=jhi {
        let Some((ly, hy)) = overlap_interval(corner[1], d[1], j) else { continue };
        for i in ilo..=ihi {
            let Some((lx, hx)) = overlap_interval(corner[0], d[0], i) else { continue };
            let (lo, hi) = (lx.max(ly).max(0.0), hx.min(hy).min(1.0));
            if lo < hi && hazard[(wrap_index(j, n) * n + wrap_index(i, n)) as usize] {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, hazard_raster};

    /// With the cell-centre rule the offset-table successors equal a direct cell-by-cell path test
    /// from every cell centre.
    #[test]
    fn still_successors_equal_direct_path_tests() {
        let config = NavConfig { crash_check: CrashCheck::CellCentre, ..NavConfig::thesis() };
        let scn = Scenario::sample(&config, 21, 14).unwrap();
        let (grid, target) = (*scn.grid(), *scn.target());
        let hazard = hazard_raster(scn.chart(), &grid);
        let succ = Successors::build(&config, scn.chart(), &target, &grid, &hazard, CurrentModel::Still);
        let n_moves = config.n_moves();
        let mut mismatches = 0;
        for c in (0..grid.len()).step_by(7) {
            if hazard[c] {
                continue;
            }
            let p = grid.centre(c);
            for a in 0..n_moves {
                let m = config.movement(a);
                let direct = if !path_is_clear(&grid, &hazard, p, m) {
                    CRASH
                } else if target.contains(p[0] + m[0], p[1] + m[1], grid.size) {
                    TARGET
                } else {
                    grid.cell(p[0] + m[0], p[1] + m[1]) as u32
                };
                if direct != succ.codes[c * n_moves + a] {
                    mismatches += 1;
                }
            }
        }
        assert_eq!(mismatches, 0);
    }

    /// The whole-cell rule against paths from points of the cell: a move crashes for the cell
    /// exactly when the straight path from some point of the cell crosses a hazard cell. Every
    /// move that crashes from one of 11 x 11 points spread over the cell (corners and edges
    /// included) crashes for the cell (the rule is conservative), every move that crashes for the
    /// cell crashes from some point of a 41 x 41 lattice or passes within a lattice spacing of a
    /// hazard cell (the rule is tight up to the lattice), and it never allows a move that the
    /// centre rule forbids. The successor cell and the target test stay the centre's.
    #[test]
    fn whole_cell_crash_check_is_the_union_over_the_cell() {
        let config = NavConfig::thesis();
        assert_eq!(config.crash_check, CrashCheck::WholeCell);
        let centre_config = NavConfig { crash_check: CrashCheck::CellCentre, ..config.clone() };
        let scn = Scenario::sample(&centre_config, 21, 14).unwrap();
        let (grid, target) = (*scn.grid(), *scn.target());
        let hazard = hazard_raster(scn.chart(), &grid);
        let whole = Successors::build(&config, scn.chart(), &target, &grid, &hazard, CurrentModel::Still);
        let centre = Successors::build(&centre_config, scn.chart(), &target, &grid, &hazard, CurrentModel::Still);
        let n_moves = config.n_moves();
        let h = grid.h;
        let lattice = |k: usize| -> Vec<[f64; 2]> {
            // Just inside the cell: a point on its lower edge could round into the neighbour.
            let step = (1.0 - 2e-7) / (k - 1) as f64;
            (0..k * k).map(|i| [1e-7 + (i % k) as f64 * step, 1e-7 + (i / k) as f64 * step]).collect()
        };
        let (coarse, fine) = (lattice(11), lattice(41));
        let (mut crashes, mut checked) = (0, 0);
        // Cells next to land, where the two rules differ.
        let coastal: Vec<usize> = (0..grid.len())
            .filter(|&c| !hazard[c] && {
                let (ix, iy) = ((c % grid.n) as i64, (c / grid.n) as i64);
                (-2..=2).any(|dy| (-2..=2).any(|dx| hazard[(wrap_index(iy + dy, grid.n as i64) * grid.n as i64 + wrap_index(ix + dx, grid.n as i64)) as usize]))
            })
            .step_by(9)
            .collect();
        assert!(coastal.len() > 100, "{} coastal cells", coastal.len());
        for &c in &coastal {
            let corner = [(c % grid.n) as f64 * h, (c / grid.n) as f64 * h];
            let from = |q: &[f64; 2]| [corner[0] + q[0] * h, corner[1] + q[1] * h];
            for a in 0..n_moves {
                let m = config.movement(a);
                let (w, ce) = (whole.codes[c * n_moves + a], centre.codes[c * n_moves + a]);
                checked += 1;
                // The offset table equals the direct swept-square walk (the oracle's check).
                let direct = square_path_is_clear(&grid, &hazard, [corner[0] / h, corner[1] / h], [m[0] / h, m[1] / h]);
                assert_eq!(w == CRASH, !direct, "cell {c} action {a}: offset table vs swept-square walk");
                if ce == CRASH {
                    assert_eq!(w, CRASH, "cell {c} action {a}: the centre crashes, the cell does not");
                }
                let some_point_crashes = coarse.iter().any(|q| !path_is_clear(&grid, &hazard, from(q), m));
                if some_point_crashes {
                    assert_eq!(w, CRASH, "cell {c} action {a}: a point of the cell crashes");
                }
                if w == CRASH {
                    crashes += 1;
                    // Tight: some lattice point's path, or one displaced by a lattice spacing
                    // towards the move's sides, crosses land.
                    let e = 1.0 / 40.0 * h;
                    let found = fine.iter().any(|q| {
                        let p = from(q);
                        [[0.0, 0.0], [e, 0.0], [-e, 0.0], [0.0, e], [0.0, -e]]
                            .iter()
                            .any(|o| !path_is_clear(&grid, &hazard, [p[0] + o[0], p[1] + o[1]], m))
                    });
                    assert!(found, "cell {c} action {a}: the cell crashes but no point near it does");
                } else {
                    assert_eq!(w, ce, "cell {c} action {a}: a feasible move keeps the centre's successor");
                }
            }
        }
        assert!(crashes > checked / 20, "{crashes} crashes of {checked} moves");
    }
}
