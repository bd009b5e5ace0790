//! Layer separation in a vessel (thesis appendix 8.5.2, eqs. 8.9-8.12; docs/chemgymrl-reference.md §5a-5b): every
//! solvent (and undissolved "misc" material, and the air above them) is a Gaussian along the
//! vessel's height whose variance shrinks as the vessel settles and grows when it is shaken;
//! solutes partition between solvents by polarity; a stochastic 100-pixel image of the layers is
//! what agents observe and what drain-by-pixel reads.
//!
//! The state lives beside a [`Vessel`] in [`LayerState`] (the original keeps it inside the vessel
//! as `_layers_position`, `_layers_variance`, `_layer_volumes`, `_variance`, `_layers_volume`,
//! `_lvar`, `_layers`, `_hashed_layers`); [`LayeredVessel`] bundles the two so that a vessel
//! travels between benches with its layers unchanged.
//!
//! Arrays the original keeps in `float32` are rounded to `f32` where it stores them, and `mix`
//! computes in the precisions numba gives the original's code, so that the reference
//! trajectories of docs/chemgymrl-reference.md §9 are reproduced.

use crate::error::Result;
use crate::legacy_rng::LegacyRng;
use crate::vessel::{EventStatus, Vessel};

mod image;
mod mix;

use image::{DECISION_MARGIN, ImageScratch, PixelTable, Replay};
use mix::MixScratch;

/// Number of pixels of the layer image (pixel 0 = vessel bottom).
pub const LAYER_PIXELS: usize = 100;
/// Colour of air in the layer image.
pub const AIR_COLOR: f32 = 0.65;
/// Density of air in g/L.
pub const AIR_DENSITY: f64 = 1.225;

/// Settled variance divisor (the original's MINVAR): a settled layer of volume v has variance v/3.5.
const MINVAR: f64 = 3.5;
/// Mixed variance divisor (MAXVAR): a fully mixed vessel of volume V has variance V/3.
const MAXVAR: f64 = 3.0;
/// Cut-off of the clipped Gaussian below a layer's centre (MINP, linked to MINVAR).
const MINP: f64 = 0.216_265_166_83;

fn f32r(x: f64) -> f64 {
    f64::from(x as f32)
}

/// Which behaviour of the original the layer model reproduces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LayerMode {
    /// The original's behaviour, including its bugs (docs/chemgymrl-reference.md §10 item 6): a drained pixel counts as
    /// 0.01 L whatever the vessel's capacity, and non-solvent layers are never drained.
    #[default]
    ChemGymRL,
    /// Fixed: a pixel is capacity/100 litres, and undissolved non-solvent layers drain too.
    Corrected,
}

/// Which implementation of the benches' hot kernels runs: the same numbers either way (tested);
/// [`Kernels::Reference`] is the plain code the fast one is checked and benchmarked against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kernels {
    /// The layer image decides pixels from reciprocal-based Gaussians with an exact fallback
    /// near thresholds ([`LayerState::refresh_image`]); `mix` runs on stack arrays with memos
    /// ([`LayerState::mix`]); the distillation bench's Euler sub-steps run fused and unrolled.
    #[default]
    Fast,
    /// [`LayerState::refresh_image_reference`], [`LayerState::mix_reference`] and the plain
    /// [`crate::Reactor`].
    Reference,
}

/// The arrays an image is drawn from: volumes, centres, drawing variances, colours.
type ImageLayers = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f32>);

/// Layer state of one vessel (the original's per-vessel layer arrays).
#[derive(Debug)]
pub struct LayerState {
    /// Solvent names the solvent entries of `variances`/`prev_volumes` refer to.
    solvents: Vec<String>,
    /// Gaussian centres B of every layer (solvents, misc, air), in L from the bottom.
    positions: Vec<f64>,
    /// Per-layer variances C (solute-free volumes).
    variances: Vec<f64>,
    /// Layer volumes at the previous mix (detects pours).
    prev_volumes: Vec<f64>,
    /// Solute mixing variance C0.
    solute_variance: f64,
    /// Layer volumes including dissolved solutes (`_layers_volume`).
    layer_volumes: Vec<f64>,
    /// Variances used for drawing (`_lvar`).
    draw_variances: Vec<f64>,
    /// Colour of each layer (air last).
    colors: Vec<f32>,
    /// Material of each non-air layer.
    materials: Vec<String>,
    /// Number of solvent layers at the last mix.
    n_solvents: usize,
    /// Colour image, `None` until the first refresh.
    image: Option<Vec<f32>>,
    /// Layer index of each pixel (air = number of layers − 1).
    indices: Vec<usize>,
    /// The draws of an image whose picks are not computed yet (see [`LayerState::refresh_image`]);
    /// `image` and `indices` are stale while this is set.
    pending: Option<Vec<f64>>,
    /// The layer arrays that pending image was drawn from, once a mix has changed them:
    /// volumes, centres, drawing variances, colours.
    pending_layers: Option<Box<ImageLayers>>,
    /// The pending image computed for a `&self` accessor.
    lazy: std::cell::OnceCell<(Vec<f32>, Vec<usize>)>,
    /// The reference's pixel weights for one layer state, shared by the copies of a bench's
    /// starting vessels (a cache: used only while the state matches it, never compared).
    image_table: Option<std::sync::Arc<PixelTable>>,
    /// Reused work arrays.
    scratch: Scratch,
}

impl Clone for LayerState {
    fn clone(&self) -> LayerState {
        let mut out = LayerState::new(0.0);
        out.clone_from(self);
        debug_assert!(out == *self, "clone_from copies every field");
        out
    }

    /// Copies `source` into `self` reusing `self`'s allocations; the work arrays are not copied
    /// (they carry no state).
    fn clone_from(&mut self, source: &LayerState) {
        self.solvents.clone_from(&source.solvents);
        self.positions.clone_from(&source.positions);
        self.variances.clone_from(&source.variances);
        self.prev_volumes.clone_from(&source.prev_volumes);
        self.solute_variance = source.solute_variance;
        self.layer_volumes.clone_from(&source.layer_volumes);
        self.draw_variances.clone_from(&source.draw_variances);
        self.colors.clone_from(&source.colors);
        self.materials.clone_from(&source.materials);
        self.n_solvents = source.n_solvents;
        // Buffers the source lacks are parked in the work arrays, not freed: a reset copies
        // image-less templates over the last episode's vessels, which draw again at once.
        if source.image.is_none() {
            if let Some(old) = self.image.take() {
                self.scratch.image.spare_image = old;
            }
        } else {
            self.image.clone_from(&source.image);
        }
        self.indices.clone_from(&source.indices);
        if source.pending.is_none() {
            if let Some(old) = self.pending.take() {
                self.scratch.image.draws = old;
            }
        } else {
            self.pending.clone_from(&source.pending);
        }
        if source.pending_layers.is_none() {
            self.drop_pending_layers();
        } else {
            self.pending_layers.clone_from(&source.pending_layers);
        }
        self.lazy.clone_from(&source.lazy);
        match (&mut self.image_table, &source.image_table) {
            (Some(dst), Some(src)) => crate::vessel::share_arc(dst, src),
            (dst, src) => dst.clone_from(src),
        }
    }
}

impl PartialEq for LayerState {
    /// Equal layer arrays and equal images (a pending image compares by its pixels).
    fn eq(&self, other: &LayerState) -> bool {
        self.solvents == other.solvents
            && self.positions == other.positions
            && self.variances == other.variances
            && self.prev_volumes == other.prev_volumes
            && self.solute_variance == other.solute_variance
            && self.layer_volumes == other.layer_volumes
            && self.draw_variances == other.draw_variances
            && self.colors == other.colors
            && self.materials == other.materials
            && self.n_solvents == other.n_solvents
            && self.image() == other.image()
            && self.pixel_layers() == other.pixel_layers()
    }
}

impl LayerState {
    /// The state of a fresh vessel of `capacity` litres (the original's constructor values).
    #[must_use]
    pub fn new(capacity: f64) -> LayerState {
        LayerState {
            solvents: Vec::new(),
            positions: vec![0.0],
            variances: vec![f32r(capacity / 3.46)],
            prev_volumes: vec![f32r(capacity)],
            solute_variance: f32r(1e-5),
            layer_volumes: Vec::new(),
            draw_variances: Vec::new(),
            colors: Vec::new(),
            materials: Vec::new(),
            n_solvents: 0,
            image: None,
            indices: Vec::new(),
            pending: None,
            pending_layers: None,
            lazy: std::cell::OnceCell::new(),
            image_table: None,
            scratch: Scratch::default(),
        }
    }

    /// Gaussian centres of the layers at the last mix (air last), in L from the bottom.
    #[must_use]
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// Variances of the layers at the last mix (air last).
    #[must_use]
    pub fn variances(&self) -> &[f64] {
        &self.variances
    }

    /// Volumes of the layers at the last mix, dissolved solutes included (air last).
    #[must_use]
    pub fn layer_volumes(&self) -> &[f64] {
        &self.layer_volumes
    }

    /// Material names of the non-air layers at the last mix (solvents first).
    #[must_use]
    pub fn layer_materials(&self) -> &[String] {
        &self.materials
    }

    /// The last layer image (colours, pixel 0 = bottom), `None` before the first refresh.
    #[must_use]
    pub fn image(&self) -> Option<&[f32]> {
        match &self.pending {
            Some(draws) => Some(&self.lazy.get_or_init(|| self.computed(draws)).0),
            None => self.image.as_deref(),
        }
    }

    /// Layer index of each pixel of the last image (air = number of layers − 1).
    #[must_use]
    pub fn pixel_layers(&self) -> &[usize] {
        match &self.pending {
            Some(draws) => &self.lazy.get_or_init(|| self.computed(draws)).1,
            None => &self.indices,
        }
    }

    /// The pending image's colours and indices, computed from its stored draws and the layer
    /// arrays it was drawn from.
    fn computed(&self, draws: &[f64]) -> (Vec<f32>, Vec<usize>) {
        let mut copy = LayerState::new(0.0);
        match &self.pending_layers {
            Some(layers) => {
                let (a, b, c, colors) = &**layers;
                (copy.layer_volumes, copy.positions, copy.draw_variances, copy.colors) = (a.clone(), b.clone(), c.clone(), colors.clone());
            }
            None => {
                copy.layer_volumes.clone_from(&self.layer_volumes);
                copy.positions.clone_from(&self.positions);
                copy.draw_variances.clone_from(&self.draw_variances);
                copy.colors.clone_from(&self.colors);
            }
        }
        copy.refresh_image_margin(&mut Replay(draws.iter()), DECISION_MARGIN);
        (copy.image.unwrap_or_default(), copy.indices)
    }

    /// Computes a pending image into `image` and `indices` (before it is read through
    /// `&mut self`).
    fn force(&mut self) {
        if let Some(draws) = self.pending.take() {
            let (image, indices) = match self.lazy.take() {
                Some(done) => done,
                None => self.computed(&draws),
            };
            self.image = Some(image);
            self.indices = indices;
            self.drop_pending_layers();
            self.scratch.image.draws = draws;
        }
    }

    /// Keeps the layer arrays a pending image was drawn from before a mix changes them.
    fn keep_pending_layers(&mut self) {
        if self.pending.is_some() && self.pending_layers.is_none() {
            let mut kept = self.scratch.image.spare_layers.take().unwrap_or_default();
            kept.0.clone_from(&self.layer_volumes);
            kept.1.clone_from(&self.positions);
            kept.2.clone_from(&self.draw_variances);
            kept.3.clone_from(&self.colors);
            self.pending_layers = Some(kept);
        }
    }

    /// Forgets the pending image's layer arrays, keeping their allocation for the next one.
    fn drop_pending_layers(&mut self) {
        if let Some(kept) = self.pending_layers.take() {
            self.scratch.image.spare_layers = Some(kept);
        }
    }

    /// The original's `validate_solvents` for the layer arrays, applied lazily: when the vessel's
    /// solvents changed, per-solvent variances and previous volumes follow their solvent by
    /// name (new solvents start at 0, the last entry is kept) and positions restart at 0.
    fn sync_solvents(&mut self, vessel: &Vessel) {
        let current = vessel.solvents();
        if current == self.solvents.as_slice() {
            return;
        }
        let same_set = current.len() == self.solvents.len() && current.iter().all(|s| self.solvents.contains(s));
        let remap = |old: &[f64], names: &[String]| -> Vec<f64> {
            let mut out: Vec<f64> = current.iter().map(|s| names.iter().position(|n| n == s).and_then(|i| old.get(i).copied()).unwrap_or(0.0)).collect();
            out.push(old.last().copied().unwrap_or(0.0));
            out
        };
        self.variances = remap(&self.variances, &self.solvents);
        self.prev_volumes = remap(&self.prev_volumes, &self.solvents);
        if !same_set {
            self.positions = vec![0.0; current.len() + 1];
        }
        self.solvents = current.to_vec();
    }
}

/// Work arrays of the layer kernels; carry no state, so they never make two layer states differ.
#[derive(Debug, Default)]
struct Scratch {
    mix: MixScratch,
    image: ImageScratch,
}

impl Clone for Scratch {
    /// Fresh work arrays: they carry no state.
    fn clone(&self) -> Scratch {
        Scratch::default()
    }
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Scratch) -> bool {
        true
    }
}

fn argmin(values: impl Iterator<Item = f64>) -> usize {
    let mut best = 0;
    let mut best_v = f64::INFINITY;
    for (i, v) in values.enumerate() {
        if v < best_v {
            best_v = v;
            best = i;
        }
    }
    best
}

/// Moves `mol` of the material called `name` from `src` to `dst`, creating it in `dst` (from its
/// class when `revert_to_class`, the original's `ration()`), without bookkeeping in `dst`.
pub(crate) fn transfer(src: &mut Vessel, name: &str, dst: &mut Vessel, mol: f64) -> Result<()> {
    let Some(p) = src.portion(name) else { return Ok(()) };
    if dst.portion(name).is_none() {
        let material = if dst.quirks.pour_reverts_to_class { p.rationed().as_ref().clone() } else { p.material.as_ref().clone() };
        let class = p.class().clone();
        dst.add_instance(material, class, 0.0)?;
    }
    if let Some(q) = src.portions_mut().iter_mut().find(|q| q.material.name == name) {
        q.mol -= mol;
    }
    if let Some(q) = dst.portions_mut().iter_mut().find(|q| q.material.name == name) {
        q.mol += mol;
    }
    Ok(())
}

/// The original's end of a bench step: the event's source vessel `src` settles for `dt` and
/// redraws its image first, then every other working vessel (`vessels[..n_working]`) in order.
///
/// A solvent stock vessel (`src` ≥ `n_working`) settles but draws no image: the original builds
/// it with `make_solvent`, which never registers its solvent (`validate_solvents`), so its image
/// has the air layer alone, which `map_to_state` fills at pixel 0 before any draw. Drawing it
/// here would take 100 draws of the layer stream the original does not take (and no one reads
/// a stock vessel's image).
pub(crate) fn settle_working(vessels: &mut [LayeredVessel], src: usize, n_working: usize, dt: f64, rng: &mut LegacyRng, kernels: Kernels) -> Result<()> {
    if src < n_working {
        vessels[src].settle_and_draw_with(dt, rng, kernels)?;
    } else {
        vessels[src].mix_with(dt, kernels)?;
    }
    for (v, vessel) in vessels[..n_working].iter_mut().enumerate() {
        if v != src {
            vessel.settle_and_draw_with(dt, rng, kernels)?;
        }
    }
    Ok(())
}

/// Writes a layer image into an observation slice, clipped to [0, 1].
pub(crate) fn write_image(out: &mut [f32], image: &[f32]) {
    for (o, x) in out.iter_mut().zip(image) {
        *o = x.clamp(0.0, 1.0);
    }
}

/// A vessel together with its layer state: what benches hold and what the lab hands on.
#[derive(Debug, PartialEq)]
pub struct LayeredVessel {
    /// The contents.
    pub vessel: Vessel,
    /// The layer separation state.
    pub layers: LayerState,
}

impl Clone for LayeredVessel {
    fn clone(&self) -> LayeredVessel {
        LayeredVessel { vessel: self.vessel.clone(), layers: self.layers.clone() }
    }

    /// Reuses `self`'s allocations (benches reset by copying a template of their vessels).
    fn clone_from(&mut self, source: &LayeredVessel) {
        self.vessel.clone_from(&source.vessel);
        self.layers.clone_from(&source.layers);
    }
}

impl LayeredVessel {
    /// Wraps a vessel with a fresh layer state.
    #[must_use]
    pub fn new(vessel: Vessel) -> LayeredVessel {
        let layers = LayerState::new(vessel.volume);
        LayeredVessel { vessel, layers }
    }

    /// Shakes (`t < 0`) or settles (`t > 0`) for `t`, without redrawing the image.
    pub fn mix(&mut self, t: f64) -> Result<()> {
        self.layers.mix(&mut self.vessel, t)
    }

    /// [`LayeredVessel::mix`] with the implementation `kernels` picks (the same numbers either
    /// way).
    pub fn mix_with(&mut self, t: f64, kernels: Kernels) -> Result<()> {
        self.layers.mix_with(&mut self.vessel, t, kernels)
    }

    /// The original's end-of-queue update: `mix(t)` then a fresh layer image.
    pub fn settle_and_draw(&mut self, t: f64, rng: &mut LegacyRng) -> Result<()> {
        self.settle_and_draw_with(t, rng, Kernels::Fast)
    }

    /// [`LayeredVessel::settle_and_draw`] with the image drawn by `kernels`.
    pub fn settle_and_draw_with(&mut self, t: f64, rng: &mut LegacyRng, kernels: Kernels) -> Result<()> {
        if self.vessel.ignore_layout {
            return Ok(());
        }
        self.layers.mix_with(&mut self.vessel, t, kernels)?;
        match kernels {
            Kernels::Fast => self.layers.refresh_image(rng),
            Kernels::Reference => self.layers.refresh_image_reference(rng),
        }
        Ok(())
    }

    /// The layer image an agent observes; computes it (mix with t = 0) when none exists yet, as
    /// the original's `get_layers` does.
    pub fn observe(&mut self, rng: &mut LegacyRng) -> Result<&[f32]> {
        self.observe_with(rng, Kernels::Fast)
    }

    /// [`LayeredVessel::observe`] with a missing image drawn by `kernels`.
    pub fn observe_with(&mut self, rng: &mut LegacyRng, kernels: Kernels) -> Result<&[f32]> {
        self.layers.force();
        if self.layers.image.is_none() {
            self.settle_and_draw_with(0.0, rng, kernels)?;
        }
        Ok(self.layers.image.as_deref().unwrap_or(&[]))
    }

    /// Drains the bottom `n_pixel` pixels of the last image into `target` (the original's
    /// `drain by pixel`): for each solvent layer, the fraction of its pixels among the drained
    /// ones, divided by its layer volume, of the solvent and of every solute dissolved in it.
    ///
    /// In [`LayerMode::ChemGymRL`] a pixel is 0.01 L and only solvents drain (docs/chemgymrl-reference.md §10 item 6); in
    /// [`LayerMode::Corrected`] a pixel is capacity/100 L and undissolved layers drain too.
    /// The target's overflow decides the status.
    pub fn drain_by_pixel(&mut self, target: &mut Vessel, n_pixel: usize, mode: LayerMode) -> Result<EventStatus> {
        self.layers.force();
        if self.vessel.ignore_layout || self.layers.indices.is_empty() {
            return Ok(EventStatus::Done);
        }
        let n_pixel = n_pixel.min(LAYER_PIXELS);
        let drained = &self.layers.indices[..n_pixel];
        let pixel_litres = match mode {
            LayerMode::ChemGymRL => 1.0 / LAYER_PIXELS as f64,
            LayerMode::Corrected => self.layers.layer_volumes.iter().sum::<f64>() / LAYER_PIXELS as f64,
        };
        let solvents: Vec<String> = self.vessel.solvents().to_vec();
        for (i, key) in solvents.iter().enumerate() {
            let count = drained.iter().filter(|&&k| k == i).count() as f64;
            // The original's count/100 (count·0.01 can differ in the last bit).
            let volume = if mode == LayerMode::ChemGymRL { count / LAYER_PIXELS as f64 } else { count * pixel_litres };
            if volume <= 1e-12 {
                continue;
            }
            let layer = self.layers.layer_volumes.get(i).copied().unwrap_or(0.0);
            let fraction = if layer > 0.0 { (volume / layer).clamp(0.0, 1.0) } else { 1.0 };
            let mol = self.vessel.mol(key) * fraction;
            transfer(&mut self.vessel, key, target, mol)?;
            let n_rows = self.vessel.solute_table().len();
            for r in 0..n_rows {
                let (name, removed) = {
                    let row = &mut self.vessel.solute_table_mut()[r];
                    let Some(cell) = row.1.get_mut(i) else { continue };
                    let removed = fraction * *cell;
                    *cell -= removed;
                    (row.0.clone(), removed)
                };
                if removed <= 1e-12 {
                    continue;
                }
                // A solute new to the target arrives through the original's `ration(removed/mol)`,
                // which moves (removed/mol)·mol.
                let moved = if mode == LayerMode::ChemGymRL && target.portion(&name).is_none() {
                    let mol = self.vessel.mol(&name);
                    if mol > 0.0 { removed / mol * mol } else { removed }
                } else {
                    removed
                };
                transfer(&mut self.vessel, &name, target, moved)?;
            }
        }
        if mode == LayerMode::Corrected {
            let n_solv = self.layers.n_solvents;
            let n_layers = self.layers.layer_volumes.len();
            for j in n_solv..n_layers.saturating_sub(1) {
                let volume = drained.iter().filter(|&&k| k == j).count() as f64 * pixel_litres;
                if volume <= 1e-12 {
                    continue;
                }
                let name = self.layers.materials[j].clone();
                let layer = self.layers.layer_volumes[j];
                let fraction = if layer > 0.0 { (volume / layer).clamp(0.0, 1.0) } else { 1.0 };
                let mol = self.vessel.mol(&name) * fraction;
                transfer(&mut self.vessel, &name, target, mol)?;
            }
        }
        target.validate_solvents();
        target.validate_solutes();
        Ok(target.handle_overflow())
    }
}
