//! Charts: periodic areas of Gaussian islands (thesis §5.2, appendix 8.4.2, eqs. 8.1-8.2).

use gomdp_core::derive_seed;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::current::max_norm_signed_sum;
use crate::error::{Error, Result};

/// Skip a periodic image once its Gaussian exponent exceeds this (e^-50 ~ 2e-22 of the amplitude).
const EXPONENT_CUTOFF: f64 = 50.0;

/// The distributions charts are drawn from (appendix 8.4.2).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChartParams {
    /// Side length of the periodic square, x_max = y_max (thesis §5.4: 10).
    pub size: f64,
    /// Island amplitude A ~ U[lo, hi] (thesis: [1, 2]; authors' code: [0.9, 2]).
    pub amplitude: (f64, f64),
    /// Inverse widths a, c ~ U[lo, hi]. The thesis's [1, inf) cannot be sampled; the default
    /// [1.5, 3] is the authors' published code's range.
    pub inverse_width: (f64, f64),
    /// Height at which the submarine operates: land where f >= this (thesis: 0.9).
    pub land_level: f64,
}

impl ChartParams {
    /// Thesis §5.4 and appendix 8.4.2, with a, c ~ U[1.5, 3] (authors' code) for [1, inf).
    #[must_use]
    pub fn thesis() -> Self {
        ChartParams { size: 10.0, amplitude: (1.0, 2.0), inverse_width: (1.5, 3.0), land_level: 0.9 }
    }

    /// The authors' published code (SubWorld_DP v1.0): A ~ U[0.9, 2].
    #[must_use]
    pub fn paper() -> Self {
        ChartParams { amplitude: (0.9, 2.0), ..ChartParams::thesis() }
    }

    /// Checks the ranges.
    pub fn check(&self) -> Result<()> {
        let ok_range = |(lo, hi): (f64, f64)| lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi;
        if !(self.size.is_finite() && self.size > 0.0) {
            return Err(Error::Config(format!("chart size must be positive, got {}", self.size)));
        }
        if !ok_range(self.amplitude) || !ok_range(self.inverse_width) {
            return Err(Error::Config(format!(
                "amplitude {:?} and inverse width {:?} must be positive ranges lo <= hi",
                self.amplitude, self.inverse_width
            )));
        }
        if !self.land_level.is_finite() {
            return Err(Error::Config(format!("land level must be finite, got {}", self.land_level)));
        }
        Ok(())
    }
}

/// One island: the Gaussian g(x, y) = A exp(-(a dx^2 + 2 b dx dy + c dy^2)), eq. 8.1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Island {
    /// Amplitude A.
    pub amplitude: f64,
    /// Centre x0 in [0, x_max).
    pub x0: f64,
    /// Centre y0 in [0, y_max).
    pub y0: f64,
    /// Coefficient a of dx^2.
    pub a: f64,
    /// Coefficient b of 2 dx dy, |b| < sqrt(ac).
    pub b: f64,
    /// Coefficient c of dy^2.
    pub c: f64,
}

/// A chart: the periodic square with its islands (thesis §5.2).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Chart {
    params: ChartParams,
    islands: Vec<Island>,
    seed: u64,
    /// Normaliser c of the current magnitude: the largest |w| over the grid (see [`Chart::current`]).
    current_scale: f64,
}

/// Resolution of the lattice on which the current normaliser is taken (the value-function grid).
pub const CURRENT_SCALE_RESOLUTION: usize = 152;

/// Most islands a chart may have (the thesis's densest class has 20): every current and hazard
/// evaluation sums over the islands, so a chart of millions would run for hours.
pub const MAX_ISLANDS: usize = 1000;

impl Chart {
    /// The chart of (`seed`, `n_islands`): islands drawn in the order A, x0, y0, a, c, b from the
    /// stream `derive_seed(seed, n_islands)` (appendix 8.4.2).
    pub fn generate(seed: u64, n_islands: usize, params: &ChartParams) -> Result<Chart> {
        params.check()?;
        if n_islands > MAX_ISLANDS {
            return Err(Error::Config(format!("{n_islands} islands is above the limit {MAX_ISLANDS}")));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, n_islands as u64));
        let l = params.size;
        let mut islands = Vec::with_capacity(n_islands);
        for _ in 0..n_islands {
            let amplitude = uniform(&mut rng, params.amplitude);
            let x0 = rng.random_range(0.0..l);
            let y0 = rng.random_range(0.0..l);
            let a = uniform(&mut rng, params.inverse_width);
            let c = uniform(&mut rng, params.inverse_width);
            let bound = (a * c).sqrt();
            // Open interval (-sqrt(ac), sqrt(ac)): redraw the (probability-zero) endpoint.
            let mut b = rng.random_range(-bound..bound);
            while b <= -bound {
                b = rng.random_range(-bound..bound);
            }
            islands.push(Island { amplitude, x0, y0, a, b, c });
        }
        Ok(Chart::from_islands(seed, params.clone(), islands))
    }

    /// A chart with the given islands (for tests and hand-made charts).
    #[must_use]
    pub fn from_islands(seed: u64, params: ChartParams, islands: Vec<Island>) -> Chart {
        let mut chart = Chart { params, islands, seed, current_scale: 0.0 };
        let n = CURRENT_SCALE_RESOLUTION;
        let h = chart.params.size / n as f64;
        let mut scratch = Vec::new();
        let mut scale: f64 = 0.0;
        for iy in 0..n {
            for ix in 0..n {
                let w = chart.current_direction((ix as f64 + 0.5) * h, (iy as f64 + 0.5) * h, &mut scratch);
                scale = scale.max(w[0].hypot(w[1]));
            }
        }
        chart.current_scale = scale;
        chart
    }

    /// The distributions this chart was drawn from.
    #[must_use]
    pub fn params(&self) -> &ChartParams {
        &self.params
    }

    /// The islands.
    #[must_use]
    pub fn islands(&self) -> &[Island] {
        &self.islands
    }

    /// The seed the chart was generated from.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Side length x_max = y_max.
    #[must_use]
    pub fn size(&self) -> f64 {
        self.params.size
    }

    /// The normaliser c = max |w| over the 152 x 152 cell centres.
    #[must_use]
    pub fn current_scale(&self) -> f64 {
        self.current_scale
    }

    /// Land height f(x, y), eq. 8.2 with periodic images j, k in {-1, 0, 1}.
    #[must_use]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (x, y) = (wrap(x, self.size()), wrap(y, self.size()));
        self.islands.iter().map(|isl| island_terms(isl, x, y, self.size()).0).sum()
    }

    /// Gradient of f at (x, y).
    #[must_use]
    pub fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        let (x, y) = (wrap(x, self.size()), wrap(y, self.size()));
        let mut g = [0.0; 2];
        for isl in &self.islands {
            let (_, gi) = island_terms(isl, x, y, self.size());
            g[0] += gi[0];
            g[1] += gi[1];
        }
        g
    }

    /// Whether (x, y) is land, f >= 0.9 (thesis §5.2).
    #[must_use]
    pub fn is_land(&self, x: f64, y: f64) -> bool {
        self.height(x, y) >= self.params.land_level
    }

    /// Land at the centres of an `nx` x `ny` grid, row-major: index `iy * nx + ix` is the cell
    /// centred at ((ix + 0.5) x_max / nx, (iy + 0.5) y_max / ny).
    #[must_use]
    pub fn occupancy_grid(&self, nx: usize, ny: usize) -> Vec<bool> {
        let (hx, hy) = (self.size() / nx as f64, self.size() / ny as f64);
        let mut out = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                out.push(self.is_land((ix as f64 + 0.5) * hx, (iy as f64 + 0.5) * hy));
            }
        }
        out
    }

    /// Fraction of land on an `n` x `n` grid of cell centres.
    #[must_use]
    pub fn land_fraction(&self, n: usize) -> f64 {
        let g = self.occupancy_grid(n, n);
        g.iter().filter(|&&l| l).count() as f64 / g.len().max(1) as f64
    }

    /// Unnormalised current direction w(x, y), eq. 8.3: the signed island gradients rotated by
    /// 90 degrees, signs m_i maximising |w| (found exactly by a half-plane sweep).
    ///
    /// `scratch` is reused between calls to avoid allocation.
    pub fn current_direction(&self, x: f64, y: f64, scratch: &mut Vec<[f64; 2]>) -> [f64; 2] {
        let (x, y) = (wrap(x, self.size()), wrap(y, self.size()));
        scratch.clear();
        scratch.extend(self.islands.iter().map(|isl| island_terms(isl, x, y, self.size()).1));
        let s = max_norm_signed_sum(scratch);
        [-s[1], s[0]]
    }

    /// Water current W(x, y) for maximum current `w_max`, eqs. 8.3-8.5.
    ///
    /// |W| = w_max (1 - |w| / c) for |w| <= c, where c = [`Chart::current_scale`]: bounded by
    /// `w_max`, largest in open water and falling linearly with |grad f| (thesis §5.2).
    /// W = 0 on land and where w = 0 (no direction; e.g. a chart without islands).
    ///
    /// Deviation: eq. 8.4 as printed, (w_max - |w|) / (2 w_max |w|) w, has magnitude
    /// (w_max - |w|) / (2 w_max) <= 1/2 whatever w_max is, and eq. 8.5 divides by |w| = 0; we take
    /// the stated intent (magnitude bounded by w_max, linear in -|grad f|) with the gradient scale
    /// c of the authors' code (there: c = max |component|, here max |w|, so the zero branch only
    /// applies off-grid).
    pub fn current(&self, x: f64, y: f64, w_max: f64, scratch: &mut Vec<[f64; 2]>) -> [f64; 2] {
        if self.is_land(x, y) || self.current_scale <= 0.0 {
            return [0.0, 0.0];
        }
        let w = self.current_direction(x, y, scratch);
        let norm = w[0].hypot(w[1]);
        if norm <= 0.0 || norm > self.current_scale {
            return [0.0, 0.0];
        }
        let magnitude = w_max * (1.0 - norm / self.current_scale);
        [w[0] / norm * magnitude, w[1] / norm * magnitude]
    }
}

/// The circular target region (thesis §5.2; radius 0.5 by default).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Target {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

impl Target {
    /// Whether (x, y) lies strictly inside the target on the torus of side `size`.
    #[must_use]
    #[inline]
    pub fn contains(&self, x: f64, y: f64, size: f64) -> bool {
        let dx = torus_delta(self.x, x, size);
        let dy = torus_delta(self.y, y, size);
        dx * dx + dy * dy < self.radius * self.radius
    }
}

/// `x` wrapped into [0, size).
#[must_use]
pub fn wrap(x: f64, size: f64) -> f64 {
    let r = x.rem_euclid(size);
    if r >= size { 0.0 } else { r }
}

/// The shortest signed displacement from `a` to `b` on a circle of circumference `size`.
#[must_use]
#[inline]
pub fn torus_delta(a: f64, b: f64, size: f64) -> f64 {
    let d = b - a;
    let half = 0.5 * size;
    if d >= -half && d < half {
        d
    } else if d >= half && d < 3.0 * half {
        d - size
    } else if d < -half && d >= -3.0 * half {
        d + size
    } else {
        (d + half).rem_euclid(size) - half
    }
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    if lo == hi { lo } else { rng.random_range(lo..=hi) }
}

/// Height and gradient of one island summed over its periodic images j, k in {-1, 0, 1}, at a
/// point already wrapped into [0, size)^2.
fn island_terms(isl: &Island, x: f64, y: f64, size: f64) -> (f64, [f64; 2]) {
    let (mut f, mut gx, mut gy) = (0.0, 0.0, 0.0);
    let (dx0, dy0) = (x - isl.x0, y - isl.y0);
    for j in -1..=1 {
        let dx = dx0 + f64::from(j) * size;
        for k in -1..=1 {
            let dy = dy0 + f64::from(k) * size;
            let q = isl.a * dx * dx + 2.0 * isl.b * dx * dy + isl.c * dy * dy;
            if q < EXPONENT_CUTOFF {
                let g = isl.amplitude * (-q).exp();
                f += g;
                gx -= 2.0 * g * (isl.a * dx + isl.b * dy);
                gy -= 2.0 * g * (isl.b * dx + isl.c * dy);
            }
        }
    }
    (f, [gx, gy])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_is_a_pure_function_of_seed_and_island_count() {
        let p = ChartParams::thesis();
        let a = Chart::generate(7, 12, &p).unwrap();
        let b = Chart::generate(7, 12, &p).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, Chart::generate(8, 12, &p).unwrap());
        assert_eq!(a.islands().len(), 12);
        for isl in a.islands() {
            assert!((1.0..=2.0).contains(&isl.amplitude));
            assert!((1.5..=3.0).contains(&isl.a) && (1.5..=3.0).contains(&isl.c));
            assert!(isl.b.abs() < (isl.a * isl.c).sqrt());
            assert!((0.0..10.0).contains(&isl.x0) && (0.0..10.0).contains(&isl.y0));
        }
    }

    #[test]
    fn height_is_periodic_and_peaks_at_an_isolated_island() {
        let isl = Island { amplitude: 1.5, x0: 0.2, y0: 9.9, a: 2.0, b: 0.5, c: 2.5 };
        let chart = Chart::from_islands(0, ChartParams::thesis(), vec![isl]);
        // Periodic: f(x + 10, y - 10) = f(x, y).
        for &(x, y) in &[(0.1, 0.3), (9.95, 0.05), (5.0, 5.0)] {
            assert!((chart.height(x, y) - chart.height(x + 10.0, y - 10.0)).abs() < 1e-12);
        }
        // The image across both boundaries is summed: f at the centre is A.
        assert!((chart.height(0.2, 9.9) - 1.5).abs() < 1e-9);
        // Gradient against central differences, across the periodic seam.
        for &(x, y) in &[(0.05, 0.1), (9.8, 9.7), (0.5, 9.5)] {
            let e = 1e-6;
            let g = chart.gradient(x, y);
            let gx = (chart.height(x + e, y) - chart.height(x - e, y)) / (2.0 * e);
            let gy = (chart.height(x, y + e) - chart.height(x, y - e)) / (2.0 * e);
            assert!((g[0] - gx).abs() < 1e-6 && (g[1] - gy).abs() < 1e-6, "{g:?} vs {gx} {gy}");
        }
        assert!(chart.is_land(0.2, 9.9));
        assert!(!chart.is_land(5.0, 5.0));
    }

    #[test]
    fn occupancy_grid_is_row_major_over_cell_centres() {
        let chart = Chart::generate(3, 8, &ChartParams::thesis()).unwrap();
        let (nx, ny) = (20, 10);
        let g = chart.occupancy_grid(nx, ny);
        assert_eq!(g.len(), nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = ((ix as f64 + 0.5) * 0.5, (iy as f64 + 0.5) * 1.0);
                assert_eq!(g[iy * nx + ix], chart.is_land(x, y));
            }
        }
    }

    #[test]
    fn current_is_bounded_perpendicular_to_the_gradient_and_zero_on_land() {
        let chart = Chart::generate(11, 10, &ChartParams::thesis()).unwrap();
        let mut scratch = Vec::new();
        let w_max = 0.6;
        for i in 0..400 {
            let (x, y) = ((i % 20) as f64 * 0.5 + 0.13, (i / 20) as f64 * 0.5 + 0.29);
            let w = chart.current(x, y, w_max, &mut scratch);
            let norm = w[0].hypot(w[1]);
            assert!(norm <= w_max + 1e-12);
            if chart.is_land(x, y) {
                assert_eq!(w, [0.0, 0.0]);
            }
            // With one island, w is perpendicular to grad g; with many, to the signed sum.
            let d = chart.current_direction(x, y, &mut scratch);
            assert!((d[0] * w[1] - d[1] * w[0]).abs() < 1e-9 * (1.0 + d[0].hypot(d[1])));
        }
        // One island: w is perpendicular to grad f.
        let isl = Island { amplitude: 1.5, x0: 5.0, y0: 5.0, a: 2.0, b: 0.3, c: 1.7 };
        let one = Chart::from_islands(0, ChartParams::thesis(), vec![isl]);
        let w = one.current(5.8, 5.4, 0.5, &mut scratch);
        let g = one.gradient(5.8, 5.4);
        assert!((w[0] * g[0] + w[1] * g[1]).abs() < 1e-12);
        assert!(w[0].hypot(w[1]) > 0.0);
        // Linear in -|w|: |W| = w_max (1 - |w|/c).
        let d = one.current_direction(5.8, 5.4, &mut scratch);
        let expect = 0.5 * (1.0 - d[0].hypot(d[1]) / one.current_scale());
        assert!((w[0].hypot(w[1]) - expect).abs() < 1e-12);
    }

    #[test]
    fn no_islands_no_land_no_current() {
        let chart = Chart::generate(1, 0, &ChartParams::thesis()).unwrap();
        assert_eq!(chart.land_fraction(30), 0.0);
        assert_eq!(chart.current(3.0, 4.0, 1.0, &mut Vec::new()), [0.0, 0.0]);
    }

    #[test]
    fn torus_geometry() {
        assert!((torus_delta(9.9, 0.1, 10.0) - 0.2).abs() < 1e-12);
        assert!((torus_delta(0.1, 9.9, 10.0) + 0.2).abs() < 1e-12);
        assert_eq!(wrap(-0.5, 10.0), 9.5);
        let t = Target { x: 9.8, y: 0.1, radius: 0.5 };
        assert!(t.contains(0.1, 9.9, 10.0));
        assert!(!t.contains(5.0, 5.0, 10.0));
    }
}
