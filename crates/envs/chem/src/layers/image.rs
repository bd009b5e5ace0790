//! The 100-pixel layer image (the original's `separate.map_to_state`, docs/chemgymrl-reference.md §5b; thesis appendix
//! 8.5.2): pixel budgets per layer, then one draw per pixel, bottom to top, picking a layer in
//! proportion to its clipped Gaussian. [`LayerState::refresh_image_reference`] is the original's
//! loop as written; [`LayerState::refresh_image`] takes the same decisions with less arithmetic
//! and is tested against it image for image and draw for draw.

use std::sync::Arc;

use super::{AIR_COLOR, LAYER_PIXELS, LayerState, LayeredVessel, MINP, argmin, f32r};
use crate::error::Result;
use crate::legacy_rng::LegacyRng;

impl LayerState {
    /// Draws the 100-pixel layer image from the last mix (the original's `map_to_state`, spec
    /// §5b): pixel budgets n = ⌊100·A/ΣA + 0.95⌋, then bottom to top each pixel samples a layer in
    /// proportion to its clipped Gaussian P_j = A_j/σ_j·exp(−½((x − B_j)/σ_j)²) (one `rand()`
    /// per pixel until the top layer fills the rest).
    ///
    /// Same images, indices and draws as [`LayerState::refresh_image_reference`] (tested on
    /// random states, on scripted rare draws and along episodes), computed with less work. Each
    /// pixel goes to the first of these that can decide it:
    ///
    /// 1. a pixel table (`PixelTable`) of the reference's own weights and shares, when the state is the one
    ///    the table was computed for (a bench's reset template): exact by construction;
    /// 2. the log-domain tier (`Margins::log_pick`): clipped, exhausted and lone layers need no
    ///    `exp`, several live layers n − 1 of them;
    /// 3. Gaussians with a reciprocal of σ instead of a division (relative error ≈ 1e−12) and a
    ///    cumulative pick that compares A_j with (r − 1e−6)·S instead of dividing;
    /// 4. the reference's arithmetic.
    ///
    /// Tiers 2 and 3 take a decision (the clip at MINP, j_min's MINP and 1e−12 tests, ΣP against
    /// 1e−6, the cumulative pick) only when it is at least a relative 1e−8 away from its
    /// threshold, 10⁴ times their worst error. The argmins are recomputed only when their layer
    /// runs out of pixels, and nothing is allocated. Only decisions leave the kernel (indices
    /// and colours), so the outputs are the reference's exactly.
    ///
    /// An image no budget of which can run out within the 100 pixels (every budget negative
    /// or at least 100, as in a vessel whose solvent overfills it) takes exactly one draw per
    /// pixel, so its draws are stored and its picks computed only when the image is read. (The
    /// benches' solvent stock vessels were such images until they stopped drawing any, as the
    /// original's take none: see `settle_working`.)
    pub fn refresh_image(&mut self, rng: &mut LegacyRng) {
        if let Some(old) = self.pending.take() {
            self.scratch.image.draws = old;
        }
        self.drop_pending_layers();
        self.lazy = std::cell::OnceCell::new();
        if self.draws_every_pixel() {
            let mut draws = self.image_draws_buffer();
            draws.extend((0..LAYER_PIXELS).map(|_| rng.rand()));
            self.pending = Some(draws);
            return;
        }
        self.refresh_image_margin(rng, DECISION_MARGIN);
    }

    /// A recycled buffer for stored draws.
    fn image_draws_buffer(&mut self) -> Vec<f64> {
        let mut v = std::mem::take(&mut self.scratch.image.draws);
        v.clear();
        v
    }

    /// Whether the image's budgets make every pixel draw and none exit early: no budget in
    /// [0, 100) (none can run out before the last pixel, so the argmins and the early-exit test
    /// stay as they are at the first pixel) and the early exit not taken at once.
    fn draws_every_pixel(&self) -> bool {
        let a = &self.layer_volumes;
        let n_layers = a.len();
        if n_layers == 0 || self.positions.len() != n_layers {
            return false;
        }
        let total = f32r(a.iter().sum());
        let sum_a = if total == 0.0 { 1.0 } else { total };
        let mut n = [0i64; 8];
        if n_layers > n.len() {
            return false;
        }
        for j in 0..n_layers {
            n[j] = (a[j] / sum_a * LAYER_PIXELS as f64 + f32r(0.95)).trunc() as i64;
        }
        let count: i64 = n[..n_layers - 1].iter().sum::<i64>() - LAYER_PIXELS as i64;
        if count > 0 {
            take_excess(&mut n[..n_layers], count);
        } else {
            n[n_layers - 1] = -count;
        }
        // A budget of n > 0 can run out only after n pixels: at least 100 never does in time.
        if n[..n_layers].iter().any(|&x| (0..LAYER_PIXELS as i64).contains(&x)) {
            return false;
        }
        let b = &self.positions;
        let mut j_max = (0..n_layers).fold(0, |m, j| if b[j] > b[m] { j } else { m }) as isize;
        if (0..n_layers).filter(|&j| (b[j_max as usize] - b[j]).abs() < 1e-4).count() > 1 {
            j_max = -10;
        }
        let lowest = argmin(b.iter().copied());
        !(lowest as isize == j_max && n[lowest] > 0)
    }

    /// [`LayerState::refresh_image`] with the relative decision margin `margin` (tests force
    /// many exact recomputations with a large one); returns the number of recomputed pixels.
    pub(super) fn refresh_image_margin(&mut self, rng: &mut impl UnitDraw, margin: f64) -> usize {
        let n_layers = self.layer_volumes.len();
        let mut image = self.image.take().unwrap_or_else(|| std::mem::take(&mut self.scratch.image.spare_image));
        image.clear();
        self.indices.clear();
        if n_layers == 0 {
            image.resize(LAYER_PIXELS, AIR_COLOR);
            self.indices.resize(LAYER_PIXELS, 0);
            self.image = Some(image);
            return 0;
        }
        let a = &self.layer_volumes;
        let b = &self.positions;
        if self.image_table.as_ref().is_some_and(|t| !t.matches(a, b, &self.draw_variances)) {
            self.image_table = None;
        }
        let table = self.image_table.as_deref();
        let scratch = &mut self.scratch.image;
        scratch.reset(n_layers);
        let ImageScratch { c, width, b1, n, p, p_clip, k, inv, lc, revived, log_decided, table_pixels, .. } = scratch;
        let mut approximable = true;
        let mut log_ok = true;
        for j in 0..n_layers {
            c[j] = self.draw_variances[j].max(1e-10);
            width[j] = c[j] * 3.5 / 2.0;
            b1[j] = b[j];
            // The reference's a/c·P_clip is (a/c)·P_clip: the same bits with a/c hoisted.
            k[j] = a[j] / c[j];
            inv[j] = 1.0 / c[j];
            // The error bounds assume finite weights, centres and widths.
            approximable &= k[j].is_finite() && b[j].is_finite() && inv[j].is_finite();
            // The log-domain tier also needs weights of one sign (ln of a negative air volume).
            log_ok &= k[j] >= 0.0;
        }
        log_ok &= approximable;
        let total = f32r(a.iter().sum());
        let mut j_max = (0..n_layers).fold(0, |m, j| if b[j] > b[m] { j } else { m }) as isize;
        if (0..n_layers).filter(|&j| (b[j_max as usize] - b[j]).abs() < 1e-4).count() > 1 {
            j_max = -10;
        }
        let sum_a = if total == 0.0 { 1.0 } else { total };
        for j in 0..n_layers {
            n[j] = (a[j] / sum_a * LAYER_PIXELS as f64 + f32r(0.95)).trunc() as i64;
        }
        let count: i64 = n[..n_layers - 1].iter().sum::<i64>() - LAYER_PIXELS as i64;
        if count > 0 {
            take_excess(n, count);
        } else {
            n[n_layers - 1] = -count;
        }
        let total32 = total as f32;
        let k_abs: f64 = k.iter().map(|x| x.abs()).sum();
        lc.clear();
        lc.extend((0..n_layers).map(|j| Lay { b: b[j], inv: inv[j], k: k[j], lk: if log_ok { k[j].ln() } else { 0.0 }, n: n[j], since: 0 }));
        let bounds = Margins::new(margin, k_abs);
        let exact = Exact { a, b, c: &*c, colors: &self.colors };
        let mut recomputed = 0;
        *revived = 0;
        *log_decided = 0;
        *table_pixels = 0;
        // Argmins of b1 − width (j_min) and b1 (lowest): only exhausted layers' b1 change
        // (they grow), so an argmin moves only when its own layer is exhausted; their pushes
        // are replayed then (and on revival), not at every pixel.
        let mut j_min = argmin((0..n_layers).map(|j| b1[j] - width[j]));
        let mut lowest = argmin(b1.iter().copied());
        let mut exhausted = lc.iter().filter(|x| x.n == 0).count();
        let mut start = 0;
        if let Some(table) = table
            && exhausted == 0
            && j_min == table.j_min
            && !(lowest as isize == j_max && lc[lowest].n > 0)
        {
            // While no budget runs out, the argmins and the early-exit test stay as they are
            // and every pixel's weights are the stored ones: the stored shares decide.
            start = table.prefix(rng, lc, &mut image, &mut self.indices, &self.colors, &mut exhausted);
            *table_pixels += start;
        }
        for (l, &px) in PIXEL_X.iter().enumerate().skip(start) {
            // Pixels are written in order (pushed), positions computed only for drawn pixels.
            let xl = f64::from(px * total32);
            if exhausted > 0 && (lc[j_min].n == 0 || lc[lowest].n == 0) {
                for (lay, b1j) in lc.iter_mut().zip(b1.iter_mut()) {
                    if lay.n == 0 {
                        catch_up(b1j, lay, l + 1);
                    }
                }
                j_min = argmin((0..n_layers).map(|j| b1[j] - width[j]));
                lowest = argmin(b1.iter().copied());
            }
            if lowest as isize == j_max && lc[lowest].n > 0 {
                image.resize(LAYER_PIXELS, self.colors[lowest]);
                self.indices.resize(LAYER_PIXELS, lowest);
                self.image = Some(image);
                return recomputed;
            }
            let r = rng.draw();
            if let Some(table) = table {
                let chosen = table.pick(l, xl, r, j_min, exhausted, lc, b, p, p_clip);
                *table_pixels += 1;
                image.push(self.colors[chosen]);
                self.indices.push(chosen);
                take_pixel(lc, b1, chosen, l, &mut exhausted, revived);
                continue;
            }
            let mut fast = if log_ok { bounds.log_pick(xl, r, j_min, lc, p) } else { None };
            if fast.is_some() {
                *log_decided += 1;
            } else if approximable {
                fast = bounds.pick(xl, r, j_min, lc, p);
            }
            let chosen = match fast {
                Some(j) => j,
                None => {
                    recomputed += 1;
                    exact.pick(xl, r, j_min, lc, p, p_clip)
                }
            };
            image.push(self.colors[chosen]);
            self.indices.push(chosen);
            take_pixel(lc, b1, chosen, l, &mut exhausted, revived);
        }
        self.image = Some(image);
        recomputed
    }

    /// The plain `map_to_state` (one `exp` per layer per pixel, the original's loop as written):
    /// the reference [`LayerState::refresh_image`] is tested against, image for image and draw
    /// for draw.
    pub fn refresh_image_reference(&mut self, rng: &mut LegacyRng) {
        self.refresh_image_reference_from(rng);
    }

    /// [`LayerState::refresh_image_reference`] from any source of draws in [0, 1).
    fn refresh_image_reference_from(&mut self, rng: &mut impl UnitDraw) {
        self.pending = None;
        self.drop_pending_layers();
        self.lazy = std::cell::OnceCell::new();
        let a = &self.layer_volumes;
        let n_layers = a.len();
        if n_layers == 0 {
            self.image = Some(vec![AIR_COLOR; LAYER_PIXELS]);
            self.indices = vec![0; LAYER_PIXELS];
            return;
        }
        let b = &self.positions;
        let c: Vec<f64> = self.draw_variances.iter().map(|x| x.max(1e-10)).collect();
        let width: Vec<f64> = c.iter().map(|x| x * 3.5 / 2.0).collect();
        let total = f32r(a.iter().sum());
        let mut b1 = b.clone();
        let mut j_max = (0..n_layers).fold(0, |m, j| if b[j] > b[m] { j } else { m }) as isize;
        if (0..n_layers).filter(|&j| (b[j_max as usize] - b[j]).abs() < 1e-4).count() > 1 {
            j_max = -10;
        }
        let mut colors = vec![*self.colors.last().unwrap_or(&AIR_COLOR); LAYER_PIXELS];
        let mut idx = vec![n_layers - 1; LAYER_PIXELS];
        let sum_a = if total == 0.0 { 1.0 } else { total };
        let mut n: Vec<i64> = a.iter().map(|ai| (ai / sum_a * LAYER_PIXELS as f64 + f32r(0.95)).trunc() as i64).collect();
        let count: i64 = n[..n_layers - 1].iter().sum::<i64>() - LAYER_PIXELS as i64;
        if count > 0 {
            take_excess(&mut n, count);
        } else {
            n[n_layers - 1] = -count;
        }
        let mut p = vec![0.0; n_layers];
        let mut p_clip = vec![0.0; n_layers];
        for l in 0..LAYER_PIXELS {
            let xl = f64::from(layer_x(l) * total as f32);
            for j in 0..n_layers {
                if n[j] == 0 {
                    // Exhausted layers are never placed (their clipped Gaussian is not read).
                    p_clip[j] = 0.0;
                    p[j] = 0.0;
                    b1[j] += 1e9;
                    continue;
                }
                let raw = (-0.5 * ((xl - b[j]) / c[j]).powi(2)).exp();
                p_clip[j] = if raw > MINP || xl > b[j] { raw } else { 0.0 };
                p[j] = a[j] / c[j] * p_clip[j];
            }
            let j_min = argmin((0..n_layers).map(|j| b1[j] - width[j]));
            let lowest = argmin(b1.iter().copied());
            if lowest as isize == j_max && n[lowest] > 0 {
                for k in l..LAYER_PIXELS {
                    colors[k] = self.colors[lowest];
                    idx[k] = lowest;
                }
                self.image = Some(colors);
                self.indices = idx;
                return;
            }
            let r = rng.draw();
            let mut place_jmin = false;
            if p_clip[j_min] < MINP && n[j_min] > 0 && xl > b[j_min] {
                if p_clip[j_min] < 1e-12 {
                    place_jmin = true;
                } else {
                    p[j_min] = a[j_min] / c[j_min] * MINP;
                }
            }
            let chosen = if place_jmin { j_min } else { reference_pick(&p, r, j_min) };
            colors[l] = self.colors[chosen];
            idx[l] = chosen;
            n[chosen] -= 1;
        }
        self.image = Some(colors);
        self.indices = idx;
    }
}

/// Takes pixel `l` from the budget of layer `j`, counting exhausted layers.
#[inline]
fn take_pixel(lc: &mut [Lay], b1: &mut [f64], j: usize, l: usize, exhausted: &mut usize, revived: &mut usize) {
    let lay = &mut lc[j];
    if lay.n == 0 {
        // The reference may pick a layer without pixels (r < 1e−6): its budget goes to −1 and
        // it takes part again, its centre pushed up at every pixel through this one.
        *revived += 1;
        *exhausted -= 1;
        catch_up(&mut b1[j], lay, l + 1);
    }
    lay.n -= 1;
    if lay.n == 0 {
        *exhausted += 1;
        lay.since = l + 1;
    }
}

/// Applies the reference's pushes b1 += 1e9 of an exhausted layer, one per pixel from
/// `lay.since` to `upto` (exclusive), in order (the same bits as pushing at every pixel).
fn catch_up(b1: &mut f64, lay: &mut Lay, upto: usize) {
    for _ in lay.since..upto {
        *b1 += 1e9;
    }
    lay.since = upto;
}

/// The reference's per-pixel weights of one layer state, computed once with the reference's
/// arithmetic: a bench draws the first image of every episode from the same state (its reset
/// template after `observe`'s mix with t = 0), so those images need no Gaussian at all, and
/// their decisions are the reference's exactly (same values, same comparisons).
#[derive(Debug)]
pub(crate) struct PixelTable {
    /// The layer arrays the table belongs to: volumes, centres, drawing variances.
    key: [Vec<f64>; 3],
    n_layers: usize,
    /// Per pixel, per layer (row-major): the clipped Gaussian P_clip and a/σ·P_clip.
    clip: Vec<f64>,
    weight: Vec<f64>,
    /// a/σ·MINP per layer (j_min's raised weight).
    k_minp: Vec<f64>,
    /// The lowest-reaching layer while no budget has run out...
    j_min: usize,
    /// ...and, for such pixels, the reference's cumulative shares acc_j/ΣP (row-major, the
    /// same sums and divisions), or `None` where it would pick j_min without them (ΣP < 1e−6)
    /// or raise j_min's weight to MINP first.
    shares: Vec<f64>,
    plain: Vec<Option<bool>>,
}

impl PixelTable {
    /// The table of layer arrays `a` (volumes), `b` (centres), `var` (drawing variances).
    fn new(a: &[f64], b: &[f64], var: &[f64]) -> PixelTable {
        let n_layers = a.len();
        let c: Vec<f64> = var.iter().map(|x| x.max(1e-10)).collect();
        let total = f32r(a.iter().sum());
        let (mut clip, mut weight) = (Vec::with_capacity(LAYER_PIXELS * n_layers), Vec::with_capacity(LAYER_PIXELS * n_layers));
        for l in 0..LAYER_PIXELS {
            let xl = f64::from(layer_x(l) * total as f32);
            for j in 0..n_layers {
                // As in `refresh_image_reference_from`, expression for expression.
                let raw = (-0.5 * ((xl - b[j]) / c[j]).powi(2)).exp();
                let p_clip = if raw > MINP || xl > b[j] { raw } else { 0.0 };
                clip.push(p_clip);
                weight.push(a[j] / c[j] * p_clip);
            }
        }
        let k_minp = (0..n_layers).map(|j| a[j] / c[j] * MINP).collect();
        let width: Vec<f64> = c.iter().map(|x| x * 3.5 / 2.0).collect();
        let j_min = argmin((0..n_layers).map(|j| b[j] - width[j]));
        let mut shares = Vec::with_capacity(LAYER_PIXELS * n_layers);
        let mut plain = Vec::with_capacity(LAYER_PIXELS);
        for l in 0..LAYER_PIXELS {
            let xl = f64::from(layer_x(l) * total as f32);
            let p = &weight[l * n_layers..(l + 1) * n_layers];
            let raised = clip[l * n_layers + j_min] < MINP && xl > b[j_min];
            let psum: f64 = p.iter().sum();
            plain.push(if raised { None } else { Some(psum >= 1e-6) });
            let mut acc = 0.0;
            for pj in p {
                acc += pj;
                shares.push(acc / psum);
            }
        }
        PixelTable { key: [a.to_vec(), b.to_vec(), var.to_vec()], n_layers, clip, weight, k_minp, j_min, shares, plain }
    }

    /// Whether the table belongs to these layer arrays (bit for bit).
    fn matches(&self, a: &[f64], b: &[f64], var: &[f64]) -> bool {
        let same = |x: &[f64], y: &[f64]| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        same(&self.key[0], a) && same(&self.key[1], b) && same(&self.key[2], var)
    }

    /// Draws pixels 0, 1, … from the stored shares while every budget is left and j_min's weight
    /// is not raised (the caller checks the argmins and the early exit at pixel 0); returns the
    /// number of pixels drawn. The pixel that exhausts a budget is the last one.
    fn prefix(&self, rng: &mut impl UnitDraw, lc: &mut [Lay], image: &mut Vec<f32>, indices: &mut Vec<usize>, colors: &[f32], exhausted: &mut usize) -> usize {
        let n = self.n_layers;
        for l in 0..LAYER_PIXELS {
            let chosen = match self.plain[l] {
                None => return l,
                Some(false) => {
                    let _ = rng.draw();
                    self.j_min
                }
                Some(true) => {
                    let r = rng.draw();
                    let shares = &self.shares[l * n..(l + 1) * n];
                    shares.iter().position(|s| r - s < 1e-6).unwrap_or(n - 1)
                }
            };
            image.push(colors[chosen]);
            indices.push(chosen);
            let lay = &mut lc[chosen];
            lay.n -= 1;
            if lay.n == 0 {
                *exhausted += 1;
                lay.since = l + 1;
                return l + 1;
            }
        }
        LAYER_PIXELS
    }

    /// The reference's pick at pixel `l` (position `xl`, draw `r`) from the stored weights.
    #[allow(clippy::too_many_arguments)]
    fn pick(&self, l: usize, xl: f64, r: f64, j_min: usize, exhausted: usize, layers: &[Lay], b: &[f64], p: &mut [f64], p_clip: &mut [f64]) -> usize {
        let row = l * self.n_layers;
        if exhausted == 0 && j_min == self.j_min {
            // Every weight is the stored one: the reference's shares decide.
            match self.plain[l] {
                Some(false) => return j_min,
                Some(true) => {
                    let shares = &self.shares[row..row + self.n_layers];
                    return shares.iter().position(|s| r - s < 1e-6).unwrap_or(self.n_layers - 1);
                }
                None => {}
            }
        }
        for (j, lay) in layers.iter().enumerate() {
            let (pc, w) = if lay.n == 0 { (0.0, 0.0) } else { (self.clip[row + j], self.weight[row + j]) };
            p_clip[j] = pc;
            p[j] = w;
        }
        if p_clip[j_min] < MINP && layers[j_min].n > 0 && xl > b[j_min] {
            if p_clip[j_min] < 1e-12 {
                return j_min;
            }
            p[j_min] = self.k_minp[j_min];
        }
        reference_pick(p, r, j_min)
    }
}

impl LayeredVessel {
    /// Precomputes the reference's pixel weights of the state this vessel's first image will
    /// be drawn from (after `observe`'s mix with t = 0), so that its copies (a bench's reset
    /// templates) draw that image from a table; the draws and picks are the same.
    pub fn prepare_first_image(&mut self) -> Result<()> {
        if self.vessel.ignore_layout || self.layers.image.is_some() {
            return Ok(());
        }
        let mut probe = self.clone();
        probe.layers.mix(&mut probe.vessel, 0.0)?;
        probe.attach_image_table();
        self.layers.image_table = probe.layers.image_table.take();
        Ok(())
    }

    /// Attaches the pixel table of the current layer state (a template about to be drawn).
    pub(crate) fn attach_image_table(&mut self) {
        let l = &self.layers;
        if !l.layer_volumes.is_empty() {
            self.layers.image_table = Some(Arc::new(PixelTable::new(&l.layer_volumes, &l.positions, &l.draw_variances)));
        }
    }
}

/// Removes `count` pixels from the budgets the way the original does, one at a time from the
/// (first) largest; a stock vessel holding 1e6 mol has budgets of millions, so whole runs are
/// taken at once (same result: the largest drops to the next largest, ties in index order).
fn take_excess(n: &mut [i64], count: i64) {
    let mut left = count;
    while left > 0 && !n.is_empty() {
        // The k budgets tied at the largest value lose one each in index order (after the
        // first loses one, the next is the first largest), so whole rounds go at once, down to
        // the next value below.
        let top = n.iter().copied().max().unwrap_or(0);
        let k = n.iter().filter(|&&x| x == top).count() as i64;
        let next = n.iter().copied().filter(|&x| x < top).max();
        let rounds = next.map_or(i64::MAX, |v| top - v).min(left / k);
        if rounds == 0 {
            // A last partial round: the first `left` of the tied budgets.
            for x in n.iter_mut().filter(|x| **x == top).take(left as usize) {
                *x -= 1;
            }
            return;
        }
        n.iter_mut().filter(|x| **x == top).for_each(|x| *x -= rounds);
        left -= rounds * k;
    }
}

/// x position of pixel `l` before scaling by the volume: linspace(0, 1, 100) − 0.019 in f32.
fn layer_x(l: usize) -> f32 {
    PIXEL_X[l]
}

/// [`layer_x`] of every pixel, computed once.
const PIXEL_X: [f32; LAYER_PIXELS] = pixel_positions();

const fn pixel_positions() -> [f32; LAYER_PIXELS] {
    let mut x = [0.0f32; LAYER_PIXELS];
    let mut l = 0;
    while l < LAYER_PIXELS {
        x[l] = (l as f64 / (LAYER_PIXELS - 1) as f64) as f32 - 1.9e-2f32;
        l += 1;
    }
    x
}

/// The original's pick: the lowest-reaching layer `j_min` when ΣP < 1e−6, else the first layer
/// whose cumulative share reaches r (within the original's 1e−6).
fn reference_pick(p: &[f64], r: f64, j_min: usize) -> usize {
    let psum: f64 = p.iter().sum();
    if psum < 1e-6 {
        return j_min;
    }
    let mut acc = 0.0;
    for (j, pj) in p.iter().enumerate() {
        acc += pj;
        if r - acc / psum < 1e-6 {
            return j;
        }
    }
    p.len() - 1
}


/// The image's source of uniform draws (`np.random.rand()`); tests script rare values.
pub(super) trait UnitDraw {
    fn draw(&mut self) -> f64;
}

/// Stored draws replayed in order (a pending image).
pub(super) struct Replay<'d>(pub(super) std::slice::Iter<'d, f64>);

impl UnitDraw for Replay<'_> {
    fn draw(&mut self) -> f64 {
        self.0.next().copied().unwrap_or(0.0)
    }
}

impl UnitDraw for LegacyRng {
    #[inline]
    fn draw(&mut self) -> f64 {
        self.rand()
    }
}

/// Relative distance from a threshold beyond which the fast image kernel takes a decision from
/// its Gaussians (their relative error is about 1e−12: a reciprocal instead of a division).
pub(super) const DECISION_MARGIN: f64 = 1e-8;

/// A layer as the fast image kernel reads it: centre B, 1/σ, a/σ, ln(a/σ) and its pixel budget.
#[derive(Debug, Clone, Copy, Default)]
struct Lay {
    b: f64,
    inv: f64,
    k: f64,
    lk: f64,
    n: i64,
    /// First pixel whose b1 push is not applied yet (exhausted layers).
    since: usize,
}

/// −ln MINP = ½·1.75²: a Gaussian is below MINP beyond 1.75 σ from its centre.
const Q_MINP: f64 = 1.531_249_999_999_478_9;
/// −ln 1e−12 (j_min's outright placement).
const Q_TINY: f64 = 27.631_021_115_928_547;
/// ln 1e−6 (the ΣP floor below which j_min is placed).
const LN_FLOOR: f64 = -13.815_510_557_964_274;
/// Weights more than e^−40 below the largest are taken as 0 by the log-domain tier...
const Q_FAR: f64 = 40.0;
/// ...which moves a cumulative share by at most this much each.
const E_FAR: f64 = 4.25e-18;

/// The thresholds of the fast image kernel's decisions, widened by its relative margin.
struct Margins {
    margin: f64,
    minp_tol: f64,
    tiny_tol: f64,
    /// Σ|a/σ|·1e−300: bounds the Gaussians below e^−700 that are taken as 0.
    underflow: f64,
}

impl Margins {
    fn new(margin: f64, k_abs: f64) -> Margins {
        Margins { margin, minp_tol: MINP * margin, tiny_tol: 1e-12 * margin, underflow: k_abs * 1e-300 }
    }

    /// The reference's pick decided in the log domain, with no `exp` for most pixels; `None`
    /// when a decision is within the margin of its threshold (the other tiers then decide).
    ///
    /// With q_j = ½((x − B_j)/σ_j)² the clip P_raw ≤ MINP is q_j ≥ −ln MINP and j_min's
    /// outright placement q > −ln 1e−12, so clipped and exhausted layers cost no `exp`. The
    /// live layers' weights are λ_j = ln(a_j/σ_j) − q_j; ΣP lies in [e^λmax, n·e^λmax], which
    /// decides ΣP against 1e−6; a single live layer is picked outright (the reference's
    /// cumulative share is 0 before it and exactly 1 at it), and several compare their shares
    /// e^(λ_j − λmax) (each within ~1e−13, a layer below e^−40 taken as 0) with (r − 1e−6)·S.
    /// `lam` is scratch (one entry per layer). Draws below 2e−6 are left to the other tiers.
    /// Inlined into the pixel loop, which keeps its constants in registers across pixels: 4 %
    /// fewer instructions per GenWurtzExtract-v2 step than a call per pixel.
    #[inline(always)]
    fn log_pick(&self, xl: f64, r: f64, j_min: usize, layers: &[Lay], lam: &mut [f64]) -> Option<usize> {
        if r < 2e-6 {
            return None;
        }
        let margin = self.margin;
        let (mut best, mut lam_max, mut live) = (0, f64::NEG_INFINITY, 0usize);
        for (j, (lay, lj)) in layers.iter().zip(lam.iter_mut()).enumerate() {
            *lj = f64::NEG_INFINITY;
            if lay.n == 0 {
                continue;
            }
            let t = (xl - lay.b) * lay.inv;
            let q = 0.5 * (t * t);
            let above = xl > lay.b;
            let is_min = j == j_min;
            let band = margin * (1.0 + q);
            if (!above || is_min) && (q - Q_MINP).abs() < band {
                return None;
            }
            let low = q > Q_MINP;
            if !above && low {
                continue;
            }
            let mut l = lay.lk - q;
            if is_min && above && low && lay.n > 0 {
                if (q - Q_TINY).abs() < band {
                    return None;
                }
                if q > Q_TINY {
                    return Some(j_min);
                }
                l = lay.lk - Q_MINP;
            }
            *lj = l;
            live += 1;
            if l > lam_max {
                lam_max = l;
                best = j;
            }
        }
        if lam_max == f64::NEG_INFINITY {
            // No live layer, or only weights a/σ = 0: ΣP = 0.
            return Some(j_min);
        }
        let band = margin * (1.0 + lam_max.abs());
        // ΣP ≥ e^λmax: clear of the floor unless λmax is near or below it.
        let near_floor = !(lam_max > LN_FLOOR + band);
        if near_floor && lam_max + (live as f64).ln() < LN_FLOOR - band {
            return Some(j_min);
        }
        if live == 1 && !near_floor {
            return Some(best);
        }
        let (mut s, mut far) = (0.0, 0.0);
        for (j, lj) in lam.iter_mut().enumerate() {
            let e = if j == best {
                1.0
            } else if *lj < lam_max - Q_FAR {
                // −∞ (no weight) or negligible.
                if *lj > f64::NEG_INFINITY {
                    far += E_FAR;
                }
                0.0
            } else {
                (*lj - lam_max).exp()
            };
            *lj = e;
            s += e;
        }
        if near_floor {
            // ΣP = e^λmax·S against 1e−6, in the log domain (λmax within ln n of the floor).
            let gap = lam_max + s.ln() - LN_FLOOR;
            if gap.abs() < band + margin {
                return None;
            }
            if gap < 0.0 {
                return Some(j_min);
            }
            if live == 1 {
                return Some(best);
            }
        }
        let thr = (r - 1e-6) * s;
        let slack = margin * s + far;
        let mut acc = 0.0;
        for (j, e) in lam.iter().enumerate() {
            acc += e;
            if acc > thr + slack {
                return Some(j);
            }
            if acc >= thr - slack {
                return None;
            }
        }
        None
    }

    /// The layer the reference picks at `xl` with draw `r`, from Gaussians evaluated with a
    /// reciprocal of σ (written to `p`), or `None` when a decision is too
    /// close to its threshold for their error: the clip at MINP, j_min's MINP and 1e−12 tests,
    /// ΣP against 1e−6 and the cumulative pick r − A_j/S < 1e−6. Partial sums are within
    /// ε·Σ|P| of the reference's (ε ≈ 1e−12 ≪ margin), which the slack covers.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn pick(&self, xl: f64, r: f64, j_min: usize, layers: &[Lay], p: &mut [f64]) -> Option<usize> {
        let (mut psum, mut pabs) = (0.0, 0.0);
        for (j, (&Lay { b: bj, inv: ij, k: kj, n: nj, .. }, pj)) in layers.iter().zip(p.iter_mut()).enumerate() {
            if nj == 0 {
                *pj = 0.0;
                continue;
            }
            let t = (xl - bj) * ij;
            let raw = (-0.5 * (t * t)).exp();
            let above = xl > bj;
            let is_min = j == j_min;
            if (raw - MINP).abs() < self.minp_tol && (!above || is_min) {
                return None;
            }
            let pc = if above || raw > MINP { raw } else { 0.0 };
            let mut w = kj * pc;
            if is_min && nj > 0 && above && pc < MINP {
                if (raw - 1e-12).abs() < self.tiny_tol {
                    return None;
                }
                if pc < 1e-12 {
                    return Some(j_min);
                }
                w = kj * MINP;
            }
            *pj = w;
            psum += w;
            pabs += w.abs();
        }
        let slack = self.margin * (pabs + self.underflow);
        let margin = self.margin;
        if psum < 1e-6 - slack - margin * 1e-6 {
            return Some(j_min);
        }
        if psum <= 1e-6 + slack + margin * 1e-6 || psum <= slack {
            return None;
        }
        // r − A_j/S < 1e−6 ⇔ A_j > (r − 1e−6)·S for S > 0.
        let thr = (r - 1e-6) * psum;
        let (lo, hi) = (thr - slack, thr + slack);
        let mut acc = 0.0;
        for (j, pj) in p.iter().enumerate() {
            acc += pj;
            if acc > hi {
                return Some(j);
            }
            if acc >= lo {
                return None;
            }
        }
        None
    }
}

/// The reference's arithmetic for one pixel (for pixels the fast kernel cannot decide safely).
struct Exact<'s> {
    a: &'s [f64],
    b: &'s [f64],
    c: &'s [f64],
    colors: &'s [f32],
}

impl Exact<'_> {
    /// The layer the reference's pixel at `xl` picks with draw `r`, given the budgets `n`.
    fn pick(&self, xl: f64, r: f64, j_min: usize, layers: &[Lay], p: &mut [f64], p_clip: &mut [f64]) -> usize {
        let (a, b, c) = (self.a, self.b, self.c);
        let n = |j: usize| layers[j].n;
        debug_assert_eq!(self.colors.len(), a.len());
        for j in 0..a.len() {
            if n(j) == 0 {
                p_clip[j] = 0.0;
                p[j] = 0.0;
                continue;
            }
            let raw = (-0.5 * ((xl - b[j]) / c[j]).powi(2)).exp();
            p_clip[j] = if raw > MINP || xl > b[j] { raw } else { 0.0 };
            p[j] = a[j] / c[j] * p_clip[j];
        }
        if p_clip[j_min] < MINP && n(j_min) > 0 && xl > b[j_min] {
            if p_clip[j_min] < 1e-12 {
                return j_min;
            }
            p[j_min] = a[j_min] / c[j_min] * MINP;
        }
        reference_pick(p, r, j_min)
    }
}

/// Per-layer work arrays of the image kernel, kept between calls to avoid allocation.
#[derive(Debug, Clone, Default)]
pub(super) struct ImageScratch {
    c: Vec<f64>,
    width: Vec<f64>,
    b1: Vec<f64>,
    n: Vec<i64>,
    p: Vec<f64>,
    p_clip: Vec<f64>,
    /// a/σ and 1/σ per layer.
    k: Vec<f64>,
    inv: Vec<f64>,
    /// Per-layer constants and budgets of the fast kernel.
    lc: Vec<Lay>,
    /// Pixels of the last image given to a layer whose budget had run out (tests).
    revived: usize,
    /// Pixels of the last image the log-domain tier decided (tests).
    log_decided: usize,
    /// Pixels of the last image picked from a [`PixelTable`] (tests).
    table_pixels: usize,
    /// Recycled buffer of a pending image's draws.
    pub(super) draws: Vec<f64>,
    /// A recycled image buffer and pending-image layer arrays (see `LayerState::clone_from`).
    pub(super) spare_image: Vec<f32>,
    pub(super) spare_layers: Option<Box<super::ImageLayers>>,
}

impl ImageScratch {
    fn reset(&mut self, n_layers: usize) {
        for v in [&mut self.c, &mut self.width, &mut self.b1, &mut self.p, &mut self.p_clip, &mut self.k, &mut self.inv] {
            v.clear();
            v.resize(n_layers, 0.0);
        }
        self.n.clear();
        self.n.resize(n_layers, 0);
    }
}

#[cfg(test)]
mod tests {
    use rand::RngExt;

    use super::*;

    #[test]
    fn pixel_budgets_take_runs_from_the_largest_like_single_pixels() {
        // Reference: the original's loop, one pixel at a time from the first largest budget.
        let slow = |mut n: Vec<i64>, count: i64| {
            for _ in 0..count {
                let m = (0..n.len()).fold(0, |m, j| if n[j] > n[m] { j } else { m });
                n[m] -= 1;
            }
            n
        };
        for (n, count) in [(vec![50i64, 50, 30, 3], 30i64), (vec![1000, 7, -900], 907), (vec![40, 40, 40, 0], 20), (vec![5, 90, 12, 0], 7), (vec![13_156_500, 1, -13_156_400], 13_156_401), (vec![3_000_000, 3_000_000, -5_999_900], 5_999_999), (vec![7, 7, 7, 7], 6)] {
            let mut fast = n.clone();
            take_excess(&mut fast, count);
            assert_eq!(fast, slow(n.clone(), count), "{n:?} {count}");
        }
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for case in 0..3000 {
            let len = rng.random_range(1..=6usize);
            let n: Vec<i64> = (0..len).map(|_| if rng.random_bool(0.3) { 40 } else { rng.random_range(-50..200) }).collect();
            let count = rng.random_range(0..300);
            let mut fast = n.clone();
            take_excess(&mut fast, count);
            assert_eq!(fast, slow(n.clone(), count), "case {case}: {n:?} {count}");
        }
    }

    /// A random layer state in one of three regimes: settled (stacked centres, variance v/3.5),
    /// mixed (centres at V/2, variance V/3) or anywhere (random centres, log-uniform variances).
    fn random_state(rng: &mut impl RngExt) -> LayerState {
        let n_layers = rng.random_range(1..=6usize);
        let mut a: Vec<f64> = (0..n_layers)
            .map(|_| match rng.random_range(0..6) {
                0 => 0.0,
                1 => 10f64.powf(rng.random_range(-14.0..-3.0)),
                2 => rng.random_range(0.0..1e3),
                _ => rng.random_range(0.0..0.6),
            })
            .map(f32r)
            .collect();
        if rng.random_bool(0.1) {
            a.iter_mut().for_each(|x| *x = 0.0);
        }
        let total: f64 = a.iter().sum();
        let regime = rng.random_range(0..3);
        let g: f64 = rng.random_range(0.0..1.0);
        let mut positions = vec![0.0; n_layers];
        let mut variances = vec![0.0; n_layers];
        let mut cum = 0.0;
        for j in 0..n_layers {
            let settled = (cum + a[j] / 2.0, a[j] / 3.5);
            let mixed = (total / 2.0, total / 3.0);
            cum += a[j];
            let (x, v) = match regime {
                0 => settled,
                1 => (settled.0 + (mixed.0 - settled.0) * g, settled.1 + (mixed.1 - settled.1) * g),
                _ => (rng.random_range(-0.1..1.1) * total, 10f64.powf(rng.random_range(-11.0..0.5))),
            };
            positions[j] = f32r(x);
            variances[j] = f32r(v);
        }
        if rng.random_bool(0.1) && n_layers > 1 {
            positions[1] = positions[0];
        }
        let mut state = LayerState::new(1.0);
        state.layer_volumes = a;
        state.positions = positions;
        state.draw_variances = variances;
        state.colors = (0..n_layers).map(|_| rng.random_range(0.0..1.0f32)).collect();
        state
    }

    #[test]
    fn fast_image_equals_the_reference_draw_for_draw_on_random_states() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
        let mut placed_multi = 0usize;
        for case in 0..20_000u64 {
            let state = random_state(&mut rng);
            let (mut fast, mut slow) = (state.clone(), state);
            let (mut r_fast, mut r_slow) = (LegacyRng::new(case), LegacyRng::new(case));
            // Start mid-stream in some cases.
            for _ in 0..case % 7 {
                r_fast.next_u32();
                r_slow.next_u32();
            }
            fast.refresh_image(&mut r_fast);
            slow.refresh_image_reference(&mut r_slow);
            assert_eq!(fast.indices, slow.indices, "case {case}: {slow:?}");
            assert_eq!(fast.image, slow.image, "case {case}");
            assert_eq!(r_fast.next_u32(), r_slow.next_u32(), "case {case}: different number of draws");
            placed_multi += usize::from(slow.indices.iter().any(|&k| k != slow.indices[0]));
            // Redrawing into the kept buffers gives the same again.
            fast.refresh_image(&mut r_fast);
            slow.refresh_image_reference(&mut r_slow);
            assert_eq!(fast.indices, slow.indices, "case {case}, second image");
        }
        // The random states exercise images with several layers, not just single-layer fills.
        assert!(placed_multi > 5_000, "{placed_multi}");
    }

    #[test]
    fn fast_image_equals_the_reference_when_forced_to_recompute_near_thresholds() {
        // A margin of 0.3 sends many pixels to the exact path: both paths and their hand-over
        // (budgets, argmins, draws) must give the reference's image.
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
        let (mut recomputed, mut pixels) = (0usize, 0usize);
        for case in 0..5_000u64 {
            let state = random_state(&mut rng);
            let (mut fast, mut slow) = (state.clone(), state);
            let (mut r_fast, mut r_slow) = (LegacyRng::new(case), LegacyRng::new(case));
            recomputed += fast.refresh_image_margin(&mut r_fast, 0.3);
            slow.refresh_image_reference(&mut r_slow);
            pixels += LAYER_PIXELS;
            assert_eq!(fast.indices, slow.indices, "case {case}: {slow:?}");
            assert_eq!(r_fast.next_u32(), r_slow.next_u32(), "case {case}: different number of draws");
        }
        assert!(recomputed > pixels / 50 && recomputed < pixels, "{recomputed} of {pixels}");
    }

    /// Uniform draws with, now and then, the values at which the reference's rare branches fire:
    /// r = 0, r below 1e−6 (a layer without pixels picked), r just below 1.
    struct Scripted(rand_chacha::ChaCha8Rng);

    impl UnitDraw for Scripted {
        fn draw(&mut self) -> f64 {
            match self.0.random_range(0..40) {
                0 => 0.0,
                1 => self.0.random_range(0.0..2e-6),
                2 => 1.0 - self.0.random_range(1.0..1e6) * f64::EPSILON / 2.0,
                _ => self.0.random_range(0.0..1.0),
            }
        }
    }

    #[test]
    fn fast_image_equals_the_reference_on_rare_draws() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let mut revived = 0usize;
        for case in 0..10_000u64 {
            let state = random_state(&mut rng);
            let (mut fast, mut slow) = (state.clone(), state);
            let (mut d_fast, mut d_slow) = (Scripted(rand_chacha::ChaCha8Rng::seed_from_u64(case)), Scripted(rand_chacha::ChaCha8Rng::seed_from_u64(case)));
            fast.refresh_image_margin(&mut d_fast, DECISION_MARGIN);
            slow.refresh_image_reference_from(&mut d_slow);
            assert_eq!(fast.indices, slow.indices, "case {case}: {slow:?}");
            assert_eq!(d_fast.0.random_range(0..u32::MAX), d_slow.0.random_range(0..u32::MAX), "case {case}: different number of draws");
            revived += fast.scratch.image.revived;
        }
        assert!(revived > 100, "{revived}");
    }

    #[test]
    fn pending_images_of_overfull_vessels_equal_the_reference() {
        // Stock-vessel-like states: an overfull layer (budget above 100) and a negative air
        // layer, plus optional small layers with negative volumes: every pixel draws, and the
        // picks are computed only when read.
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let mut deferred = 0;
        for case in 0..3_000u64 {
            let mut state = random_state(&mut rng);
            let big = 10f64.powf(rng.random_range(0.5..6.0));
            let n = state.layer_volumes.len();
            state.layer_volumes[0] = f32r(big);
            for j in 1..n {
                state.layer_volumes[j] = f32r(if j == n - 1 { 1.0 - big } else { -rng.random_range(0.0..2.0) * big / n as f64 });
            }
            let (mut fast, mut slow) = (state.clone(), state);
            let (mut r_fast, mut r_slow) = (LegacyRng::new(case), LegacyRng::new(case));
            fast.refresh_image(&mut r_fast);
            slow.refresh_image_reference(&mut r_slow);
            deferred += usize::from(fast.pending.is_some());
            assert_eq!(r_fast.next_u32(), r_slow.next_u32(), "case {case}: different number of draws");
            assert_eq!(fast.pixel_layers(), slow.indices.as_slice(), "case {case}: {slow:?}");
            assert_eq!(fast.image(), slow.image.as_deref(), "case {case}");
            assert!(fast == slow, "case {case}");
            // Forcing through `&mut self` gives the same, with or without a lazy copy.
            let mut forced = fast.clone();
            forced.force();
            assert!(forced.pending.is_none() && forced.indices == slow.indices, "case {case}");
            fast.force();
            assert_eq!(fast.indices, slow.indices, "case {case}");
        }
        assert!(deferred > 200, "{deferred}");
    }

    #[test]
    fn table_images_equal_the_reference_and_a_stale_table_is_not_used() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(55);
        let (mut from_table, mut stale) = (0usize, 0usize);
        for case in 0..5_000u64 {
            let state = random_state(&mut rng);
            let (mut fast, mut slow) = (state.clone(), state);
            fast.image_table = Some(Arc::new(PixelTable::new(&fast.layer_volumes, &fast.positions, &fast.draw_variances)));
            // Now and then the state moves away from its table.
            let moved = case % 5 == 0;
            if moved {
                let j = case as usize % fast.positions.len();
                fast.positions[j] = f32r(fast.positions[j] + 1e-3);
                slow.positions[j] = fast.positions[j];
            }
            let (mut d_fast, mut d_slow) = (Scripted(rand_chacha::ChaCha8Rng::seed_from_u64(case)), Scripted(rand_chacha::ChaCha8Rng::seed_from_u64(case)));
            fast.refresh_image_margin(&mut d_fast, DECISION_MARGIN);
            slow.refresh_image_reference_from(&mut d_slow);
            assert_eq!(fast.indices, slow.indices, "case {case}: {slow:?}");
            assert_eq!(fast.image, slow.image, "case {case}");
            assert_eq!(d_fast.0.random_range(0..u32::MAX), d_slow.0.random_range(0..u32::MAX), "case {case}: different number of draws");
            if moved {
                assert_eq!(fast.scratch.image.table_pixels, 0, "case {case}: stale table used");
                stale += usize::from(fast.image_table.is_none());
            } else {
                from_table += fast.scratch.image.table_pixels;
            }
        }
        assert!(from_table > 50_000 && stale == 1_000, "{from_table} {stale}");
    }

    /// A stream of draws that counts them.
    struct Counting(LegacyRng, usize);

    impl UnitDraw for Counting {
        fn draw(&mut self) -> f64 {
            self.1 += 1;
            self.0.rand()
        }
    }

    #[test]
    fn bench_resets_draw_their_first_image_from_the_template_table() {
        use crate::{DataSet, ExtractBench, ExtractConfig, ExtractKind};
        for kind in [ExtractKind::WurtzV2, ExtractKind::WaterOilV0] {
            let mut bench = ExtractBench::new(kind, &ExtractConfig::new(DataSet::ChemGymRL)).unwrap();
            let mut obs = vec![0.0; 3 * 130];
            for seed in 0..3 {
                bench.reset_state(Some(seed)).unwrap();
                bench.observe(&mut obs).unwrap();
                let ev = &bench.vessels()[0].layers;
                assert!(ev.scratch.image.table_pixels > 0, "{kind:?} seed {seed}: {ev:?}");
            }
        }
        // The distillation bench's boil vessel too (the `chemgymrl` data: its reset does not
        // react before the first image).
        let mut bench = crate::DistillBench::new(&crate::DistillConfig::new(DataSet::ChemGymRL)).unwrap();
        let mut obs = vec![0.0; 3 * 130];
        for seed in 0..4 {
            bench.reset_state(Some(seed)).unwrap();
            bench.observe(&mut obs).unwrap();
            let bv = &bench.vessels()[0].layers;
            assert!(bv.scratch.image.table_pixels > 0, "DiT seed {seed}: {bv:?}");
        }
    }

    #[test]
    fn most_pixels_are_decided_in_the_log_domain() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut logged, mut drawn) = (0usize, 0usize);
        for case in 0..5_000u64 {
            let mut state = random_state(&mut rng);
            let mut draws = Counting(LegacyRng::new(case), 0);
            state.refresh_image_margin(&mut draws, DECISION_MARGIN);
            logged += state.scratch.image.log_decided;
            drawn += draws.1;
        }
        // Only draws below 2e−6 and decisions within 1e−8 of a threshold are left to the
        // other tiers.
        assert!(logged * 1000 > drawn * 995, "{logged} of {drawn}");
    }

    #[test]
    fn pixel_positions_match_the_original_f32_linspace() {
        assert_eq!(layer_x(0), -0.019f32);
        assert!((layer_x(99) - 0.981).abs() < 1e-6);
    }
}
