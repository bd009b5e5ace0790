//! The value function on the 152 x 152 grid: Bellman's equation 5.2 by Algorithm 8.6, with each
//! grid point's successor per action precomputed once so that every iteration is a gather.

use rayon::prelude::*;

use crate::chart::{Chart, Target};
use crate::config::NavConfig;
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
                    *code = match euler_path(grid, hazard, w, p, moves[a], ORACLE_SUBSTEPS) {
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

/// Successors for W = 0. From a cell centre, the cells a straight path crosses are the same
/// offsets for every cell, and along one heading a slower action's path is a prefix of the
/// fastest one's: so per heading we walk the fastest path's offsets once per cell (in a padded
/// copy of the raster, no wrapping) and read every speed's crash test off the first hazard.
/// Identical to [`path_is_clear`] from the cell centre.
fn still_successors(config: &NavConfig, target: &Target, grid: &Grid, hazard: &[bool], codes: &mut [u32]) {
    let n = grid.n as i64;
    let n_moves = config.n_moves();
    let size = grid.size;
    let s_max = config.speeds.iter().copied().fold(0.0, f64::max);
    // Relative offsets (dx, dy) of the fastest path per heading, with the path parameter at which
    // each cell is entered (as a fraction of the fastest path).
    let heading_paths: Vec<Vec<(i64, i64, f64)>> = (0..config.headings)
        .map(|k| {
            let m = config.movement((config.speeds.len() - 1) * config.headings + k);
            let unit = if s_max > 0.0 { [m[0] / s_max, m[1] / s_max] } else { [0.0, 0.0] };
            relative_cells([unit[0] * s_max / grid.h, unit[1] * s_max / grid.h])
        })
        .collect();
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
                row[a] = if first_hazard <= frac {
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

/// End of the path p' = M + W(cell(p)) from `p` over one time unit, by `substeps` Euler steps each
/// checked against the hazard raster; `None` on a crash.
fn euler_path(grid: &Grid, hazard: &[bool], w: &[[f64; 2]], p: [f64; 2], m: [f64; 2], substeps: usize) -> Option<[f64; 2]> {
    let dt = 1.0 / substeps as f64;
    let mut x = p;
    for _ in 0..substeps {
        let wc = w[grid.cell(x[0], x[1])];
        let v = [(m[0] + wc[0]) * dt, (m[1] + wc[1]) * dt];
        if !path_is_clear(grid, hazard, x, v) {
            return None;
        }
        x = [x[0] + v[0], x[1] + v[1]];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, hazard_raster};

    /// The offset-table successors equal a direct cell-by-cell path test from every cell centre.
    #[test]
    fn still_successors_equal_direct_path_tests() {
        let config = NavConfig::thesis();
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
}
