//! A scenario: a chart with its target, the agent's rasterised chart and its W = 0 value function;
//! sampling of targets and reachable starts (thesis §5.4-5.5).

use gomdp_core::derive_seed;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::chart::{Chart, Target, wrap};
use crate::config::{NavConfig, StillLookahead};
use crate::error::{Error, Result};
use crate::value::{CurrentModel, Interpolation, ValueFunction};

/// The square value-function grid: `n` x `n` cells of side h = size / n, points at cell centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Cells per side.
    pub n: usize,
    /// Chart side length.
    pub size: f64,
    /// Cell side h.
    pub h: f64,
}

impl Grid {
    /// The grid of `n` cells per side over a chart of side `size`.
    #[must_use]
    pub fn new(n: usize, size: f64) -> Self {
        Grid { n, size, h: size / n as f64 }
    }

    /// Number of cells.
    #[must_use]
    pub fn len(&self) -> usize {
        self.n * self.n
    }

    /// Whether the grid has no cells.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Index (row-major, `iy * n + ix`) of the cell containing (x, y), periodic.
    #[inline]
    #[must_use]
    pub fn cell(&self, x: f64, y: f64) -> usize {
        let n = self.n as i64;
        let ix = wrap_index((x / self.h).floor() as i64, n);
        let iy = wrap_index((y / self.h).floor() as i64, n);
        (iy * n + ix) as usize
    }

    /// Centre of cell `c`.
    #[must_use]
    pub fn centre(&self, c: usize) -> [f64; 2] {
        [((c % self.n) as f64 + 0.5) * self.h, ((c / self.n) as f64 + 0.5) * self.h]
    }
}

/// The agent's rasterised chart: cell `c` is a hazard when f >= land level at any of the nine
/// points of its half-spacing lattice (corners, edge midpoints, centre), so a hazard raster covers
/// every island wider than h/2. Row-major like [`Grid::cell`].
#[must_use]
pub fn hazard_raster(chart: &Chart, grid: &Grid) -> Vec<bool> {
    let m = 2 * grid.n;
    let half = 0.5 * grid.h;
    let land: Vec<bool> =
        (0..m * m).map(|k| chart.is_land((k % m) as f64 * half, (k / m) as f64 * half)).collect();
    (0..grid.len())
        .map(|c| {
            let (ix, iy) = (c % grid.n, c / grid.n);
            (0..3).any(|dy| (0..3).any(|dx| land[((2 * iy + dy) % m) * m + (2 * ix + dx) % m]))
        })
        .collect()
}

/// A chart, its target, the hazard raster and the W = 0 value function (the agent's knowledge).
#[derive(Debug, Clone)]
pub struct Scenario {
    config: NavConfig,
    chart: Chart,
    target: Target,
    grid: Grid,
    hazard: Vec<bool>,
    value: ValueFunction,
    /// M and r_f of every movement action, [`NavConfig::movement`] and
    /// [`NavConfig::fuel_reward`] tabulated once: the policy reads them for every quadrature
    /// sample (a heading's sine and cosine were 13 % of a sweep's time).
    moves: Vec<([f64; 2], f64)>,
}

/// Attempts at drawing a water point before giving up.
const MAX_DRAWS: usize = 20_000;

impl Scenario {
    /// The scenario of `chart` and `target`, solving the W = 0 value function (eq. 5.2, Alg. 8.6).
    pub fn new(config: &NavConfig, chart: Chart, target: Target) -> Result<Scenario> {
        config.check()?;
        let grid = Grid::new(config.grid, chart.size());
        let hazard = hazard_raster(&chart, &grid);
        let value = ValueFunction::solve(config, &chart, &target, &grid, &hazard, CurrentModel::Still)?;
        Ok(Scenario { moves: move_table(config), config: config.clone(), chart, target, grid, hazard, value })
    }

    /// The chart of (`seed`, `n_islands`) with a target drawn uniformly in water from the stream
    /// `derive_seed(derive_seed(seed, n_islands), 1)`, redrawn until some start can reach it.
    pub fn sample(config: &NavConfig, seed: u64, n_islands: usize) -> Result<Scenario> {
        let chart = Chart::generate(seed, n_islands, &config.chart)?;
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(derive_seed(seed, n_islands as u64), 1));
        let grid = Grid::new(config.grid, chart.size());
        let hazard = hazard_raster(&chart, &grid);
        let err = |m: &str| Error::Sampling { seed, n_islands, message: m.to_owned() };
        for _ in 0..20 {
            let [x, y] = draw_water(&mut rng, &chart, &grid, &hazard).ok_or_else(|| err("no water for a target"))?;
            let target = Target { x, y, radius: config.target_radius };
            let value = ValueFunction::solve(config, &chart, &target, &grid, &hazard, CurrentModel::Still)?;
            let reachable = value.steps().iter().filter(|&&s| (s as usize) <= config.max_moves && s > 0).count();
            // A target in a small lagoon is redrawn: at least 5 % of the sea must reach it.
            let water = hazard.iter().filter(|h| !**h).count();
            if reachable * 20 >= water {
                return Ok(Scenario { moves: move_table(config), config: config.clone(), chart, target, grid, hazard, value });
            }
        }
        Err(err("no target reachable from 5 % of the sea in 20 draws"))
    }

    /// A start drawn uniformly in water outside the target from `rng`, whose cell reaches the
    /// target within `max_moves` moves under the W = 0 value function.
    pub fn sample_start(&self, rng: &mut ChaCha8Rng) -> Result<[f64; 2]> {
        for _ in 0..MAX_DRAWS {
            let Some(p) = draw_water(rng, &self.chart, &self.grid, &self.hazard) else { break };
            if self.target.contains(p[0], p[1], self.chart.size()) {
                continue;
            }
            if self.is_reachable(p) {
                return Ok(p);
            }
        }
        Err(Error::Sampling {
            seed: self.chart.seed(),
            n_islands: self.chart.islands().len(),
            message: "no reachable start found".into(),
        })
    }

    /// Whether the W = 0 value function reaches the target from the cell of `p` within
    /// `max_moves` moves.
    #[must_use]
    pub fn is_reachable(&self, p: [f64; 2]) -> bool {
        let c = self.grid.cell(p[0], p[1]);
        !self.hazard[c] && self.value.steps()[c] as usize <= self.config.max_moves
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &NavConfig {
        &self.config
    }

    /// The chart.
    #[must_use]
    pub fn chart(&self) -> &Chart {
        &self.chart
    }

    /// The target.
    #[must_use]
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The value-function grid.
    #[must_use]
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The hazard raster (see [`hazard_raster`]).
    #[must_use]
    pub fn hazard(&self) -> &[bool] {
        &self.hazard
    }

    /// The W = 0 value function.
    #[must_use]
    pub fn value(&self) -> &ValueFunction {
        &self.value
    }

    /// Whether the straight path p + t v, t in [0, 1], stays off the hazard raster: every cell it
    /// passes through is checked (the agent's crash prediction, eq. 5.1).
    #[inline]
    #[must_use]
    pub fn path_is_clear(&self, p: [f64; 2], v: [f64; 2]) -> bool {
        path_is_clear(&self.grid, &self.hazard, p, v)
    }

    /// Q of movement action `a` from `p` under an assumed constant current `w` over the action:
    /// r_f(a) + (crash reward | target reward | gamma V(p + M + w)) (eqs. 5.1-5.2, 5.4 last line).
    ///
    /// An action that does not move the submarine (M + w = 0: zero throttle in still water) leaves
    /// the state unchanged, so its value is r_f(a) + gamma V(p) with V(p) the best that is really
    /// reachable from p: the largest Q of the moving actions, each with its crash check along the
    /// continuous path, or 0 (never moving) if that is larger (see `Scenario::stay_value`).
    ///
    /// In still water (w = 0) with [`StillLookahead::Capped`] (the default) a move that neither
    /// crashes nor reaches the target is worth r_f(a) + gamma min(V(e), max(0, Q*(e))) instead,
    /// Q*(e) the largest one-step Q of the moves from its end point e ([`StillLookahead`]), and
    /// staying is valued by the best such move.
    ///
    /// Deviation: eq. 5.2 reads V at the end point for every action; for an action that stays
    /// put that is V interpolated at p from grid neighbours whose own moves may be blocked from p,
    /// which can outvalue every feasible move there and stall the agent (docs/nav.md).
    #[must_use]
    pub fn action_value(&self, p: [f64; 2], w: [f64; 2], a: usize, interp: Interpolation) -> f64 {
        let (m, fuel) = self.moves[a];
        let v = [m[0] + w[0], m[1] + w[1]];
        if self.capped(w) {
            if v == [0.0, 0.0] {
                let mut q = vec![0.0; self.moves.len()];
                self.action_values(p, w, interp, &mut q);
                return q[a];
            }
            return self.capped_value(p, a, interp);
        }
        if v == [0.0, 0.0] {
            let best_move = (0..self.moves.len())
                .filter(|&b| !self.stays(b, w))
                .map(|b| self.moving_value(p, w, b, interp))
                .fold(f64::NEG_INFINITY, f64::max);
            return self.stay_value(fuel, best_move);
        }
        self.moving_value(p, w, a, interp)
    }

    /// [`Scenario::action_value`] of every movement action into `q`, the moving ones evaluated
    /// once and each staying one derived from their maximum.
    ///
    /// With the still-water cap ([`StillLookahead::Capped`], w = 0) only the moves that can be
    /// the maximiser are capped: moves are taken in descending one-step value (ties by index) and
    /// capped until the next one-step value falls below the best capped value so far. Every
    /// other move keeps its one-step value, an upper bound of its capped value and below the
    /// maximum, so the maximum and the first maximiser of `q` are those of the capped values
    /// (and every staying action's value is exact). This costs a few times the one-step values
    /// instead of the 80 times that capping every move would.
    pub fn action_values(&self, p: [f64; 2], w: [f64; 2], interp: Interpolation, q: &mut [f64]) {
        let mut best_move = f64::NEG_INFINITY;
        for (a, qa) in q.iter_mut().enumerate() {
            if !self.stays(a, w) {
                *qa = self.moving_value(p, w, a, interp);
                best_move = best_move.max(*qa);
            }
        }
        if self.capped(w) {
            let mut order: Vec<usize> = (0..q.len()).filter(|&a| !self.stays(a, w)).collect();
            order.sort_by(|&x, &y| q[y].total_cmp(&q[x]).then(x.cmp(&y)));
            best_move = f64::NEG_INFINITY;
            for a in order {
                if q[a] < best_move {
                    break;
                }
                q[a] = self.capped_value(p, a, interp);
                best_move = best_move.max(q[a]);
            }
        }
        for (a, qa) in q.iter_mut().enumerate() {
            if self.stays(a, w) {
                *qa = self.stay_value(self.moves[a].1, best_move);
            }
        }
    }

    /// Whether a decision under assumed current `w` caps its end-point values
    /// ([`StillLookahead::Capped`] in still water).
    #[inline]
    fn capped(&self, w: [f64; 2]) -> bool {
        w == [0.0, 0.0] && self.config.still_lookahead == StillLookahead::Capped
    }

    /// The still-water value of moving action `a` from `p` under [`StillLookahead::Capped`]:
    /// a crash or the target as in eq. 5.2, else r_f + gamma min(V(e), max(0, Q*(e))) with Q*(e)
    /// the largest one-step Q ([`Scenario::moving_value`]) of the moves from the end point e.
    fn capped_value(&self, p: [f64; 2], a: usize, interp: Interpolation) -> f64 {
        let still = [0.0, 0.0];
        let (m, fuel) = self.moves[a];
        if !self.path_is_clear(p, m) {
            return fuel + self.config.crash_reward;
        }
        let e = [p[0] + m[0], p[1] + m[1]];
        if self.target.contains(e[0], e[1], self.chart.size()) {
            return fuel + self.config.target_reward;
        }
        let onward = (0..self.moves.len())
            .filter(|&b| !self.stays(b, still))
            .map(|b| self.moving_value(e, still, b, interp))
            .fold(0.0, f64::max);
        fuel + self.config.discount * self.value.at(&self.grid, &self.hazard, e, interp).min(onward)
    }

    /// Q of an action that leaves the submarine where it is: r_f + gamma max(0, `best_move`),
    /// the discounted value of the best real move later (`best_move`, the largest Q of the moving
    /// actions) or of never moving (0, the floor the grid DP's V_0 = 0 start gives every water
    /// cell). At a grid point with nearest-cell V this is what Algorithm 8.6's fixed point gives
    /// the stay action (gamma V(c) with V(c) = max(Q_moves, gamma V(c)) = max(Q_moves, 0)), and
    /// whenever some move has a positive value the move beats staying.
    #[inline]
    fn stay_value(&self, fuel: f64, best_move: f64) -> f64 {
        fuel + self.config.discount * best_move.max(0.0)
    }

    /// Whether action `a` under current `w` does not move the submarine (M + w = 0).
    #[inline]
    fn stays(&self, a: usize, w: [f64; 2]) -> bool {
        let m = self.moves[a].0;
        [m[0] + w[0], m[1] + w[1]] == [0.0, 0.0]
    }

    /// Eq. 5.2's Q of an action that moves: crash check along the straight path, then the target
    /// or gamma V at the end point.
    #[inline]
    fn moving_value(&self, p: [f64; 2], w: [f64; 2], a: usize, interp: Interpolation) -> f64 {
        let (m, fuel) = self.moves[a];
        let v = [m[0] + w[0], m[1] + w[1]];
        if !self.path_is_clear(p, v) {
            return fuel + self.config.crash_reward;
        }
        let e = [p[0] + v[0], p[1] + v[1]];
        if self.target.contains(e[0], e[1], self.chart.size()) {
            return fuel + self.config.target_reward;
        }
        fuel + self.config.discount * self.value.at(&self.grid, &self.hazard, e, interp)
    }

    /// The W = 0 DP policy at `p`: argmax_a of [`Scenario::action_value`] with w = 0 (first
    /// maximiser on ties), and its value.
    #[must_use]
    pub fn dp_action(&self, p: [f64; 2], interp: Interpolation) -> (usize, f64) {
        let mut q = vec![0.0; self.moves.len()];
        self.action_values(p, [0.0, 0.0], interp, &mut q);
        let mut best = (0, f64::NEG_INFINITY);
        for (a, &qa) in q.iter().enumerate() {
            if qa > best.1 {
                best = (a, qa);
            }
        }
        best
    }

    /// Whether `p` is in the target.
    #[must_use]
    pub fn in_target(&self, p: [f64; 2]) -> bool {
        self.target.contains(p[0], p[1], self.chart.size())
    }
}

/// M and r_f of every movement action of `config`.
fn move_table(config: &NavConfig) -> Vec<([f64; 2], f64)> {
    (0..config.n_moves()).map(|a| (config.movement(a), config.fuel_reward(a))).collect()
}

/// See [`Scenario::path_is_clear`]: walks every cell the segment p + t v, t in [0, 1], passes
/// through (Amanatides-Woo traversal, both ends included), so no crossing is missed.
#[inline]
pub(crate) fn path_is_clear(grid: &Grid, hazard: &[bool], p: [f64; 2], v: [f64; 2]) -> bool {
    let n = grid.n as i64;
    let inv_h = 1.0 / grid.h;
    let (u0, w0) = (p[0] * inv_h, p[1] * inv_h);
    let (du, dw) = (v[0] * inv_h, v[1] * inv_h);
    let (fx, fy) = (u0.floor(), w0.floor());
    let (mut ix, mut iy) = (wrap_index(fx as i64, n), wrap_index(fy as i64, n));
    let (ex, ey) = ((u0 + du).floor(), (w0 + dw).floor());
    let (mut nx, mut ny) = ((ex - fx).abs() as i64, (ey - fy).abs() as i64);
    let (sx, sy) = (if du > 0.0 { 1 } else { -1 }, if dw > 0.0 { 1 } else { -1 });
    let (tdx, tdy) = (if du != 0.0 { 1.0 / du.abs() } else { f64::INFINITY }, if dw != 0.0 { 1.0 / dw.abs() } else { f64::INFINITY });
    let mut tx = if du > 0.0 { (fx + 1.0 - u0) * tdx } else if du < 0.0 { (u0 - fx) * tdx } else { f64::INFINITY };
    let mut ty = if dw > 0.0 { (fy + 1.0 - w0) * tdy } else if dw < 0.0 { (w0 - fy) * tdy } else { f64::INFINITY };
    loop {
        if hazard[(iy * n + ix) as usize] {
            return false;
        }
        if nx == 0 && ny == 0 {
            return true;
        }
        if nx > 0 && ny > 0 && (tx - ty).abs() <= CORNER_TIE {
            // Through a corner (up to rounding): check both side cells, then step diagonally.
            let jx = wrap_step(ix + sx, n);
            let jy = wrap_step(iy + sy, n);
            if hazard[(iy * n + jx) as usize] || hazard[(jy * n + ix) as usize] {
                return false;
            }
            (ix, iy) = (jx, jy);
            tx += tdx;
            ty += tdy;
            nx -= 1;
            ny -= 1;
        } else if ny == 0 || (nx > 0 && tx <= ty) {
            ix += sx;
            if ix == n { ix = 0 } else if ix < 0 { ix = n - 1 }
            tx += tdx;
            nx -= 1;
        } else {
            iy += sy;
            if iy == n { iy = 0 } else if iy < 0 { iy = n - 1 }
            ty += tdy;
            ny -= 1;
        }
    }
}

/// Path parameters closer than this count as passing exactly through a cell corner.
pub(crate) const CORNER_TIE: f64 = 1e-9;

#[inline]
fn wrap_step(i: i64, n: i64) -> i64 {
    if i == n { 0 } else if i < 0 { n - 1 } else { i }
}

/// `i` modulo `n`, without a division when `i` is within one period of [0, n).
#[inline]
pub(crate) fn wrap_index(i: i64, n: i64) -> i64 {
    if i >= 0 && i < n {
        i
    } else if i < 0 && i >= -n {
        i + n
    } else if i >= n && i < 2 * n {
        i - n
    } else {
        i.rem_euclid(n)
    }
}

fn draw_water(rng: &mut ChaCha8Rng, chart: &Chart, grid: &Grid, hazard: &[bool]) -> Option<[f64; 2]> {
    let l = chart.size();
    for _ in 0..MAX_DRAWS {
        let (x, y) = (rng.random_range(0.0..l), rng.random_range(0.0..l));
        if !hazard[grid.cell(x, y)] && !chart.is_land(x, y) {
            return Some([wrap(x, l), wrap(y, l)]);
        }
    }
    None
}
