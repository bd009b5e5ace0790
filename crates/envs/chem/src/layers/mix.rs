//! The layer model's `mix` (the original's `separate.mix`, docs/chemgymrl-reference.md §5a; thesis appendix 8.5.2,
//! eqs. 8.9-8.12): layer variances and centres after shaking or settling, and the solutes'
//! partition between the solvents. [`LayerState::mix_reference`] is the original's code as first
//! written; [`LayerState::mix`] computes the same bits with less work and is tested against it.

use super::{AIR_COLOR, AIR_DENSITY, Kernels, LayerState, MAXVAR, MINVAR, f32r};
use crate::error::{Error, Result};
use crate::vessel::Vessel;

impl LayerState {
    /// Shakes (`t < 0`) or lets the vessel settle for `t` (`t > 0`): the original's `mix` event,
    /// `separate.mix` (docs/chemgymrl-reference.md §5a, thesis eqs. 8.9-8.12).
    ///
    /// Layer variances move between the settled value v/3.5 and the mixed value V/3 along
    /// C = s_f + (s_i − s_f)·exp(−2(T/V)²) with a time-like T that advances with t scaled by the
    /// layer's density contrast; pours into a layer mix it in proportion to the volume added.
    /// Each solute row moves towards the partition St = S·A/ΣA·(α + (1−α)·w) whose weights w
    /// favour solvents of close polarity (eq. 8.12), α = exp(25(t_mix − τ)).
    ///
    /// Deviation: a solute whose polarity equals every solvent's (the original divides 0 by 0 and
    /// gets NaN) keeps an even partition.
    ///
    /// Precision: each operation has the type numba gives the original's (float32 arrays and
    /// constants, float32 `mixing`): f32 where both operands are f32 (sums, contrasts, variances,
    /// layer volumes, the solute cells' sums and norms), f64 where a float64 or integer operand
    /// enters (`/ 2`, `1 − x`, `−2·x`, the 1e-6 tests, α, β, the partition targets and the cosine),
    /// inside fused array expressions too; `ln` of a float32 is `logf`. Both data sets use it.
    ///
    /// Same bits as [`LayerState::mix_reference`] in every output (tested on random vessels and
    /// along episodes): the same floating-point operations in the same order, with the
    /// per-call bookkeeping taken out. The work arrays are fixed-size and allocated once per
    /// layer state (vessels with more than 8 solvents, 16 solute rows or 23 solvents and
    /// portions together take the reference); name lookups compare lengths first and bytes
    /// without a `memcmp` call; each layer's density is looked up once; the density order and
    /// contrasts are kept while the densities are bit for bit unchanged; `ln` runs only for the
    /// layers whose T is used (misc layers take the air's); `exp` of arguments below −1000 is 0
    /// without a call; the settling factor (25·5·t)^1.5 is computed once per call instead of
    /// once per solute; a change of solvents remaps the arrays without allocating.
    pub fn mix(&mut self, vessel: &mut Vessel, t: f64) -> Result<()> {
        if vessel.ignore_layout {
            return Ok(());
        }
        self.keep_pending_layers();
        if !t.is_finite() {
            return Err(Error::InvalidArgument { what: "mixing time", value: t.to_string() });
        }
        if !same_names(vessel.solvents(), &self.solvents) {
            self.sync_solvents_in_place(vessel);
        }
        let fits = vessel.solvents().len() <= MAX_SOLVENTS
            && vessel.solvents().len() + vessel.portions().len() < MAX_LAYERS
            && vessel.solute_table().len() <= MAX_ROWS
            && self.variances.len() <= MAX_LAYERS;
        if !fits {
            return self.mix_reference(vessel, t);
        }
        // The reference's precisions (the original's numba types; see `mix_reference`).
        let mixing = t as f32;
        let (tmix, tseparate, tol, e3, scaling) = (-1.612_085_713_764_617_8f64 as f32, -1.47f64 as f32, 1e-12f64 as f32, 1e-3f64 as f32, 1e-2f64 as f32);
        let (minvar, maxvar) = (MINVAR as f32, MAXVAR as f32);
        let t_scale = 25.0;
        if self.scratch.mix.fast.is_none() {
            self.scratch.mix.fast = Some(Box::default());
        }
        let Some(arrays) = self.scratch.mix.fast.as_deref_mut() else { return self.mix_reference(vessel, t) };
        let FastArrays { idx, name_lens, solvent_mols, v, dens, lpol, rows, s_amt, s, sf, time, dt, g, weights, st, st0, v_layer, positions, density } = arrays;

        // Layer materials: solvents, then misc (undissolved non-solvents), then air.
        let portions = vessel.portions();
        let solvents = vessel.solvents();
        // Lookups by name (the first portion of that name, as `Vessel::portion`) scan the name
        // lengths first.
        for (len, p) in name_lens.iter_mut().zip(portions) {
            *len = p.material.name.len();
        }
        let name_lens = &name_lens[..portions.len()];
        let find = |name: &str| (0..name_lens.len()).find(|&i| name_lens[i] == name.len() && same_bytes(portions[i].material.name.as_bytes(), name.as_bytes()));
        let mut n = 0;
        for (k, name) in solvents.iter().enumerate() {
            solvent_mols[k] = 0.0;
            if let Some(i) = find(name) {
                solvent_mols[k] = portions[i].mol;
                idx[n] = i;
                n += 1;
            }
        }
        let solvent_mol: f64 = solvent_mols[..solvents.len()].iter().sum();
        let no_solvent = solvent_mol <= 1e-12;
        for (i, p) in portions.iter().enumerate() {
            if !p.material.solvent && (no_solvent || !p.material.solute) {
                idx[n] = i;
                n += 1;
            }
        }
        let idx = &idx[..n];
        let n_layers = n + 1;
        let last = n;
        let mut filled = 0.0f64;
        for j in 0..n {
            // `Portion::litres` (1e-3·n·M/ρ) with ρ looked up once.
            let (mol, m) = (portions[idx[j]].mol, &portions[idx[j]].material);
            let rho = m.current_density();
            let litres = 1e-3 * mol * m.molar_mass / rho;
            filled += litres;
            v[j] = litres as f32;
            dens[j] = (rho * 1000.0) as f32;
        }
        v[last] = (vessel.volume - filled) as f32;
        let v = &v[..n_layers];
        dens[last] = AIR_DENSITY as f32;
        let dens = &dens[..n_layers];
        self.colors.clear();
        self.colors.extend(idx.iter().map(|&i| portions[i].material.color as f32));
        self.colors.push(AIR_COLOR);
        if self.materials.len() != n || self.materials.iter().zip(idx).any(|(m, &i)| !same_name(m, &portions[i].material.name)) {
            self.materials.clear();
            self.materials.extend(idx.iter().map(|&i| portions[i].material.name.clone()));
        }
        let n_solv = solvents.len().min(n);
        for (l, &i) in lpol.iter_mut().zip(&idx[..n_solv]) {
            *l = portions[i].material.polarity as f32;
        }
        let lpol = &lpol[..n_solv];
        // Solutes, in the solute table's order; their partition is `s_amt` (row-major, n_solv).
        let mut n_rows = 0;
        for (r, (name, cells)) in vessel.solute_table().iter().enumerate() {
            if let Some(i) = find(name) {
                let m = &portions[i].material;
                rows[n_rows] = (r, m.polarity as f32, m.litres(1.0) as f32);
                let (row, kept) = (&mut s_amt[n_rows * n_solv..(n_rows + 1) * n_solv], cells.len().min(n_solv));
                for j in 0..kept {
                    row[j] = cells[j] as f32;
                }
                row[kept..].iter_mut().for_each(|x| *x = 0.0);
                n_rows += 1;
            }
        }
        let rows = &rows[..n_rows];
        let s_amt = &mut s_amt[..n_rows * n_solv];

        // The previous variances, as long as they were (the solvent loop may lengthen them).
        let mut s_len = self.variances.len();
        for (sv, x) in s.iter_mut().zip(&self.variances) {
            *sv = *x as f32;
        }
        let x = &self.positions;
        let vtot: f32 = v.iter().fold(0.0, |acc, x| acc + x);
        let (order, diff) = density.order_and_contrast(dens, e3);
        let max_var = vtot / maxvar;
        let mut solute_mixing: f64 = 0.0;
        for i in 0..n_solv {
            let vi = v[i];
            let dv = vi - self.prev_volumes.get(i).map_or(0.0, |p| *p as f32);
            if s_len <= i {
                s[s_len..=i].iter_mut().for_each(|sv| *sv = 0.0);
                s_len = i + 1;
            }
            let cur = s[i].max(vi / minvar);
            if f64::from(dv) > 1e-6 {
                let xi = x.get(i).map_or(0.0, |p| *p as f32);
                let mut new_var = (dv / ((vi - dv).abs() + tol)) * ((vtot - xi) / maxvar);
                new_var = max_var.min(cur.max(new_var));
                if i < n_layers - 1 {
                    let end = (n_layers - 1).min(s_len);
                    let add = f64::from(dv / maxvar) + f64::from(new_var - cur) / 2.0;
                    s[..end].iter_mut().for_each(|sv| *sv = (f64::from(*sv) + add) as f32);
                }
                s[i] = new_var;
                let ratio = (new_var - cur) / ((max_var - cur).abs() + tol);
                solute_mixing = solute_mixing.min(f64::from((tmix - tseparate) * ratio));
            } else {
                s[i] = max_var.min(s[i] + dv / minvar);
            }
        }
        if s_len != n_layers {
            // Rebuild: settled variances, the solvent entries kept (n_solv < n_layers <= s's
            // capacity, and the loop above made s at least n_solv long).
            for j in n_solv..n_layers {
                s[j] = v[j] / minvar;
            }
        }
        let s = &s[..n_layers];
        for (f, vj) in sf.iter_mut().zip(v.iter()) {
            *f = vj / minvar;
        }
        let sf = &sf[..n_layers];
        let si = vtot / maxvar;
        // T of the solvents and the air; misc layers take the air's, scaled by their contrast.
        let time_of = |j: usize| {
            let sj = s[j].max(sf[j] + tol).min(si - tol);
            let ratio = ((si - sf[j]) / (sj - sf[j])).max(1.0);
            ((f64::from(ratio.ln()) / 2.0).sqrt() * f64::from(vtot)) as f32
        };
        for (j, tj) in time[..n_solv].iter_mut().enumerate() {
            *tj = time_of(j);
        }
        let air = time_of(last) / diff[last];
        for j in n_solv..n_layers {
            time[j] = air * diff[j];
        }
        let top = (1.0 - f64::from(e3)) as f32;
        for j in 0..n_layers {
            let ratio = (v[j] / vtot).clamp(0.0, top);
            dt[j] = (f64::from(mixing * diff[j]) / (1.0 - f64::from(ratio)).powi(2) * f64::from(scaling)) as f32;
        }
        if f64::from(mixing) < -1e-4 {
            let dt_min = dt[..n_layers].iter().copied().fold(f32::INFINITY, f32::min);
            for j in 0..n_layers {
                time[j] = time[j].clamp(0.0, 3.278);
                let t_max = 3.278f32 * dt[j] / dt_min;
                if time[j] > t_max {
                    time[j] = t_max;
                }
            }
        }
        for j in 0..n_layers {
            let q = (time[j] + dt[j]).max(0.0) / vtot;
            g[j] = exp_or_zero(-2.0 * f64::from(q.powi(2))) as f32;
        }
        let g = &g[..n_layers];

        // Solutes (eq. 8.12).
        let a = &v[..n_solv];
        let mut tau = (-(self.solute_variance * (2.0 * std::f64::consts::PI).sqrt()).ln()) as f32;
        if mixing < 0.0 || solute_mixing < 0.0 {
            tau = tau.min(tseparate);
        }
        let mut mixing = f64::from(mixing) + solute_mixing;
        if f64::from(tau) + mixing < f64::from(tmix) {
            mixing = f64::from(tmix - tau);
        }
        let tau = f64::from(tau) + mixing;
        let a_sum: f32 = a.iter().fold(0.0, |acc, x| acc + x);
        let a_max = a.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        if !(a.len() < 2 || f64::from(a_sum - a_max) < 1e-12 || mixing.abs() < 1e-12) {
            let tmix = f64::from(tmix);
            let alpha = exp_or_zero(t_scale * (tmix - tau));
            let beta = exp_or_zero(t_scale * (tmix - (tau - mixing)));
            // The reference's per-row (25·5·t)^1.5, once.
            let settle_factor = if mixing < 0.0 { 0.0 } else { (mixing * t_scale * 5.0).powf(1.5) };
            for (k, &(_, spol, _)) in rows.iter().enumerate() {
                let row = &mut s_amt[k * n_solv..(k + 1) * n_solv];
                let ssum: f32 = row.iter().fold(0.0, |acc, x| acc + x);
                if f64::from(ssum) < 1e-6 {
                    continue;
                }
                let ldif: f32 = lpol.iter().fold(0.0, |acc, l| acc + (spol - l).abs());
                let ldif0: f32 = lpol.iter().zip(a).fold(0.0, |acc, (l, aj)| acc + aj * (spol - l).abs());
                if ldif > 0.0 {
                    let den = 1.0 - f64::from(ldif0 / (a_sum * ldif));
                    for (w, l) in weights.iter_mut().zip(lpol) {
                        *w = (1.0 - f64::from((spol - l).abs() / ldif)) / den;
                    }
                } else {
                    weights[..n_solv].iter_mut().for_each(|w| *w = 1.0);
                }
                for j in 0..n_solv {
                    let share = f64::from(ssum * a[j] / a_sum);
                    st[j] = share * (alpha + (1.0 - alpha) * weights[j]);
                    st0[j] = share * (beta + (1.0 - beta) * weights[j]);
                }
                let (st, st0) = (&st[..n_solv], &st0[..n_solv]);
                if (tau - mixing - tmix).abs() > 1e-9 {
                    let dot: f64 = st0.iter().zip(row.iter()).map(|(p, q)| p * f64::from(*q)).sum();
                    let n1: f32 = row.iter().fold(0.0, |acc, q| acc + q * q);
                    let n2: f64 = st.iter().map(|q| q * q).sum();
                    let mut cosine = dot / (f64::from(n1) * n2).sqrt();
                    if mixing < 0.0 {
                        cosine = cosine.max(1.0 - cosine);
                    } else {
                        cosine = (cosine.powf(1.5) * settle_factor).clamp(1e-2, 1.0);
                    }
                    for j in 0..n_solv {
                        row[j] = (f64::from(row[j]) * (1.0 - cosine) + st[j] * cosine) as f32;
                    }
                } else {
                    for j in 0..n_solv {
                        row[j] = st[j] as f32;
                    }
                }
            }
        }
        self.solute_variance = f32r(exp_or_zero(-tau) / (2.0 * std::f64::consts::PI).sqrt());

        // Layer volumes including dissolved solutes, then positions stacked by density.
        v_layer[..n_layers].copy_from_slice(v);
        for (k, &(_, _, vsol)) in rows.iter().enumerate() {
            for j in 0..n_solv {
                let vol = s_amt[k * n_solv + j] * vsol;
                v_layer[j] += vol;
                v_layer[last] -= vol;
            }
        }
        let v_layer = &v_layer[..n_layers];
        // The settled centres ("means") first, then moved towards the middle.
        let mut cum = 0.0f32;
        for &i in order {
            positions[i] = f32r(f64::from(cum) + f64::from(v_layer[i]) / 2.0);
            cum += v_layer[i];
        }
        let positions = &mut positions[..n_layers];
        for (pos, gj) in positions.iter_mut().zip(g) {
            *pos = f32r(*pos + (f64::from(cum) / 2.0 - *pos) * f64::from(*gj));
        }
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        self.draw_variances.clear();
        self.draw_variances.extend((0..n_layers).map(|j| {
            let sf2 = v_layer[j] / minvar;
            f64::from(sf2 + (si - sf2) * g[j])
        }));
        self.variances.clear();
        self.variances.extend((0..n_layers).map(|j| f64::from(sf[j] + (si - sf[j]) * g[j])));
        self.layer_volumes.clear();
        self.layer_volumes.extend(v_layer.iter().map(|x| f64::from(*x)));
        self.prev_volumes.clear();
        self.prev_volumes.extend(v.iter().map(|x| f64::from(*x)));
        self.n_solvents = n_solv;
        // Write the new partition back.
        let table = vessel.solute_table_mut();
        for (k, &(r, _, _)) in rows.iter().enumerate() {
            let cells = &mut table[r].1;
            let kept = cells.len().min(n_solv);
            for (dst, src) in cells[..kept].iter_mut().zip(&s_amt[k * n_solv..k * n_solv + kept]) {
                *dst = f64::from(*src);
            }
        }
        Ok(())
    }

    /// `sync_solvents` without allocating (the same arrays: per-solvent variances and
    /// previous volumes follow their solvent by name, new solvents start at 0, the last entry is
    /// kept, and positions restart at 0 unless the set of solvents is unchanged).
    fn sync_solvents_in_place(&mut self, vessel: &Vessel) {
        let current = vessel.solvents();
        if current.len() > MAX_SOLVENTS {
            self.sync_solvents(vessel);
            return;
        }
        let old = &self.solvents;
        let same_set = current.len() == old.len() && current.iter().all(|s| old.iter().any(|n| same_name(n, s)));
        let n = current.len();
        let (mut variances, mut prev_volumes) = ([0.0f64; MAX_SOLVENTS + 1], [0.0f64; MAX_SOLVENTS + 1]);
        for (k, name) in current.iter().enumerate() {
            let at = old.iter().position(|o| same_name(o, name));
            variances[k] = at.and_then(|i| self.variances.get(i).copied()).unwrap_or(0.0);
            prev_volumes[k] = at.and_then(|i| self.prev_volumes.get(i).copied()).unwrap_or(0.0);
        }
        variances[n] = self.variances.last().copied().unwrap_or(0.0);
        prev_volumes[n] = self.prev_volumes.last().copied().unwrap_or(0.0);
        self.variances.clear();
        self.variances.extend_from_slice(&variances[..=n]);
        self.prev_volumes.clear();
        self.prev_volumes.extend_from_slice(&prev_volumes[..=n]);
        if !same_set {
            self.positions.clear();
            self.positions.resize(n + 1, 0.0);
        }
        current.clone_into(&mut self.solvents);
    }

    /// [`LayerState::mix`] with the implementation `kernels` picks: [`Kernels::Fast`] is
    /// [`LayerState::mix`], [`Kernels::Reference`] is [`LayerState::mix_reference`].
    pub fn mix_with(&mut self, vessel: &mut Vessel, t: f64, kernels: Kernels) -> Result<()> {
        match kernels {
            Kernels::Fast => self.mix(vessel, t),
            Kernels::Reference => self.mix_reference(vessel, t),
        }
    }

    /// The plain `separate.mix` as first written (docs/chemgymrl-reference.md §5a), in the original's precisions (see
    /// [`LayerState::mix`]): the reference [`LayerState::mix`] is tested against, every output bit
    /// for bit.
    pub fn mix_reference(&mut self, vessel: &mut Vessel, t: f64) -> Result<()> {
        if vessel.ignore_layout {
            return Ok(());
        }
        self.keep_pending_layers();
        if !t.is_finite() {
            return Err(Error::InvalidArgument { what: "mixing time", value: t.to_string() });
        }
        self.sync_solvents(vessel);
        // The original's precisions (numba): its arrays and named constants are float32, and an
        // operation is float32 when both operands are; a float64 or integer operand (1e-6, `/2`,
        // `1 - x`, `-2 * x`, `t_scale`) makes it float64.
        let mixing = t as f32;
        let (tmix, tseparate, tol, e3, scaling) = (-1.612_085_713_764_617_8f64 as f32, -1.47f64 as f32, 1e-12f64 as f32, 1e-3f64 as f32, 1e-2f64 as f32);
        let (minvar, maxvar) = (MINVAR as f32, MAXVAR as f32);
        let t_scale = 25.0;
        let MixScratch { layer_idx, v, dens, lpol, rows, s_amt, s, order, diff, sf, time, dt, g, weights, st, st0, v_layer, .. } = &mut self.scratch.mix;

        // Layer materials: solvents, then misc (undissolved non-solvents), then air.
        let portions = vessel.portions();
        let n_solv = vessel.solvents().len();
        let solvent_mol: f64 = vessel.solvents().iter().map(|s| vessel.mol(s)).sum();
        let no_solvent = solvent_mol <= 1e-12;
        layer_idx.clear();
        layer_idx.extend(vessel.solvents().iter().filter_map(|s| portions.iter().position(|p| p.material.name == *s)));
        for (i, p) in portions.iter().enumerate() {
            if !p.material.solvent && (no_solvent || !p.material.solute) {
                layer_idx.push(i);
            }
        }
        let filled: f64 = layer_idx.iter().map(|&i| portions[i].litres()).sum();
        v.clear();
        v.extend(layer_idx.iter().map(|&i| portions[i].litres() as f32));
        v.push((vessel.volume - filled) as f32);
        dens.clear();
        dens.extend(layer_idx.iter().map(|&i| (portions[i].material.current_density() * 1000.0) as f32));
        dens.push(AIR_DENSITY as f32);
        self.colors.clear();
        self.colors.extend(layer_idx.iter().map(|&i| portions[i].material.color as f32));
        self.colors.push(AIR_COLOR);
        if self.materials.len() != layer_idx.len() || self.materials.iter().zip(layer_idx.iter()).any(|(m, &i)| *m != portions[i].material.name) {
            self.materials.clear();
            self.materials.extend(layer_idx.iter().map(|&i| portions[i].material.name.clone()));
        }
        lpol.clear();
        lpol.extend(layer_idx[..n_solv.min(layer_idx.len())].iter().map(|&i| portions[i].material.polarity as f32));
        let n_solv = lpol.len();
        // Solutes, in the solute table's order; their partition is `s_amt` (row-major, n_solv).
        rows.clear();
        s_amt.clear();
        for (r, (name, cells)) in vessel.solute_table().iter().enumerate() {
            if let Some(p) = vessel.portion(name) {
                rows.push((r, p.material.polarity as f32, p.material.litres(1.0) as f32));
                s_amt.extend(cells.iter().take(n_solv).map(|x| *x as f32));
                s_amt.resize(rows.len() * n_solv, 0.0);
            }
        }
        let n_layers = v.len();

        s.clear();
        s.extend(self.variances.iter().map(|x| *x as f32));
        let x = &self.positions;
        let vtot: f32 = v.iter().fold(0.0, |acc, x| acc + x);
        // Densest first (a stable ascending sort, reversed, as the original's argsort()[::-1]).
        order.clear();
        order.extend(0..n_layers);
        order.sort_by(|a, b| dens[*a].total_cmp(&dens[*b]));
        order.reverse();
        diff.clear();
        diff.resize(n_layers, 0.0);
        contrasts(dens, diff, e3);
        let max_var = vtot / maxvar;
        let mut solute_mixing: f64 = 0.0;
        for i in 0..n_solv {
            let vi = v[i];
            let dv = vi - self.prev_volumes.get(i).map_or(0.0, |p| *p as f32);
            if s.len() <= i {
                s.resize(i + 1, 0.0);
            }
            let cur = s[i].max(vi / minvar);
            if f64::from(dv) > 1e-6 {
                let xi = x.get(i).map_or(0.0, |p| *p as f32);
                let mut new_var = (dv / ((vi - dv).abs() + tol)) * ((vtot - xi) / maxvar);
                new_var = max_var.min(cur.max(new_var));
                if i < n_layers - 1 {
                    let end = (n_layers - 1).min(s.len());
                    let add = f64::from(dv / maxvar) + f64::from(new_var - cur) / 2.0;
                    s[..end].iter_mut().for_each(|sv| *sv = (f64::from(*sv) + add) as f32);
                }
                s[i] = new_var;
                let ratio = (new_var - cur) / ((max_var - cur).abs() + tol);
                solute_mixing = solute_mixing.min(f64::from((tmix - tseparate) * ratio));
            } else {
                s[i] = max_var.min(s[i] + dv / minvar);
            }
        }
        if s.len() != n_layers {
            // Rebuild: settled variances, the solvent entries kept.
            s.resize(n_layers.max(n_solv), 0.0);
            for j in n_solv..n_layers {
                s[j] = v[j] / minvar;
            }
            s.truncate(n_layers);
        }
        sf.clear();
        sf.extend(v.iter().map(|vi| vi / minvar));
        let si = vtot / maxvar;
        time.clear();
        time.extend((0..n_layers).map(|j| {
            let sj = s[j].max(sf[j] + tol).min(si - tol);
            let ratio = ((si - sf[j]) / (sj - sf[j])).max(1.0);
            ((f64::from(ratio.ln()) / 2.0).sqrt() * f64::from(vtot)) as f32
        }));
        let last = n_layers - 1;
        let air = time[last] / diff[last];
        for j in n_solv..n_layers {
            time[j] = air * diff[j];
        }
        let top = (1.0 - f64::from(e3)) as f32;
        dt.clear();
        dt.extend((0..n_layers).map(|j| {
            let ratio = (v[j] / vtot).clamp(0.0, top);
            (f64::from(mixing * diff[j]) / (1.0 - f64::from(ratio)).powi(2) * f64::from(scaling)) as f32
        }));
        if f64::from(mixing) < -1e-4 {
            let dt_min = dt.iter().copied().fold(f32::INFINITY, f32::min);
            for j in 0..n_layers {
                time[j] = time[j].clamp(0.0, 3.278);
                let t_max = 3.278f32 * dt[j] / dt_min;
                if time[j] > t_max {
                    time[j] = t_max;
                }
            }
        }
        g.clear();
        g.extend((0..n_layers).map(|j| {
            let q = (time[j] + dt[j]).max(0.0) / vtot;
            (-2.0 * f64::from(q.powi(2))).exp() as f32
        }));

        // Solutes (eq. 8.12).
        let a = &v[..n_solv];
        let mut tau = (-(self.solute_variance * (2.0 * std::f64::consts::PI).sqrt()).ln()) as f32;
        if mixing < 0.0 || solute_mixing < 0.0 {
            tau = tau.min(tseparate);
        }
        let mut mixing = f64::from(mixing) + solute_mixing;
        if f64::from(tau) + mixing < f64::from(tmix) {
            mixing = f64::from(tmix - tau);
        }
        let tau = f64::from(tau) + mixing;
        let a_sum: f32 = a.iter().fold(0.0, |acc, x| acc + x);
        let a_max = a.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        if !(a.len() < 2 || f64::from(a_sum - a_max) < 1e-12 || mixing.abs() < 1e-12) {
            let tmix = f64::from(tmix);
            let alpha = (t_scale * (tmix - tau)).exp();
            let beta = (t_scale * (tmix - (tau - mixing))).exp();
            for (k, &(_, spol, _)) in rows.iter().enumerate() {
                let row = &mut s_amt[k * n_solv..(k + 1) * n_solv];
                let ssum: f32 = row.iter().fold(0.0, |acc, x| acc + x);
                if f64::from(ssum) < 1e-6 {
                    continue;
                }
                let ldif: f32 = lpol.iter().fold(0.0, |acc, l| acc + (spol - l).abs());
                let ldif0: f32 = lpol.iter().zip(a).fold(0.0, |acc, (l, aj)| acc + aj * (spol - l).abs());
                weights.clear();
                if ldif > 0.0 {
                    let den = 1.0 - f64::from(ldif0 / (a_sum * ldif));
                    weights.extend(lpol.iter().map(|l| (1.0 - f64::from((spol - l).abs() / ldif)) / den));
                } else {
                    weights.resize(n_solv, 1.0);
                }
                st.clear();
                st.extend((0..n_solv).map(|j| f64::from(ssum * a[j] / a_sum) * (alpha + (1.0 - alpha) * weights[j])));
                st0.clear();
                st0.extend((0..n_solv).map(|j| f64::from(ssum * a[j] / a_sum) * (beta + (1.0 - beta) * weights[j])));
                if (tau - mixing - tmix).abs() > 1e-9 {
                    let dot: f64 = st0.iter().zip(row.iter()).map(|(p, q)| p * f64::from(*q)).sum();
                    let n1: f32 = row.iter().fold(0.0, |acc, q| acc + q * q);
                    let n2: f64 = st.iter().map(|q| q * q).sum();
                    let mut cosine = dot / (f64::from(n1) * n2).sqrt();
                    if mixing < 0.0 {
                        cosine = cosine.max(1.0 - cosine);
                    } else {
                        cosine = (cosine.powf(1.5) * (mixing * t_scale * 5.0).powf(1.5)).clamp(1e-2, 1.0);
                    }
                    for j in 0..n_solv {
                        row[j] = (f64::from(row[j]) * (1.0 - cosine) + st[j] * cosine) as f32;
                    }
                } else {
                    for j in 0..n_solv {
                        row[j] = st[j] as f32;
                    }
                }
            }
        }
        self.solute_variance = f32r((-tau).exp() / (2.0 * std::f64::consts::PI).sqrt());

        // Layer volumes including dissolved solutes, then positions stacked by density.
        v_layer.clear();
        v_layer.extend_from_slice(v);
        for (k, &(_, _, vsol)) in rows.iter().enumerate() {
            for j in 0..n_solv {
                let vol = s_amt[k * n_solv + j] * vsol;
                v_layer[j] += vol;
                v_layer[last] -= vol;
            }
        }
        // The settled centres ("means") go into `positions` first, then move towards the middle.
        self.positions.clear();
        self.positions.resize(n_layers, 0.0);
        let mut cum = 0.0f32;
        for &i in order.iter() {
            self.positions[i] = f32r(f64::from(cum) + f64::from(v_layer[i]) / 2.0);
            cum += v_layer[i];
        }
        for (pos, gj) in self.positions.iter_mut().zip(g.iter()) {
            *pos = f32r(*pos + (f64::from(cum) / 2.0 - *pos) * f64::from(*gj));
        }
        self.draw_variances.clear();
        self.draw_variances.extend((0..n_layers).map(|j| {
            let sf2 = v_layer[j] / minvar;
            f64::from(sf2 + (si - sf2) * g[j])
        }));
        self.variances.clear();
        self.variances.extend((0..n_layers).map(|j| f64::from(sf[j] + (si - sf[j]) * g[j])));
        self.layer_volumes.clear();
        self.layer_volumes.extend(v_layer.iter().map(|x| f64::from(*x)));
        self.prev_volumes.clear();
        self.prev_volumes.extend(v.iter().map(|x| f64::from(*x)));
        self.n_solvents = n_solv;
        // Write the new partition back.
        let table = vessel.solute_table_mut();
        for (k, &(r, _, _)) in rows.iter().enumerate() {
            for (dst, src) in table[r].1.iter_mut().zip(&s_amt[k * n_solv..(k + 1) * n_solv]) {
                *dst = f64::from(*src);
            }
        }
        Ok(())
    }
}

/// Most layers (solvents, misc materials, air) of the fast `mix`'s stack arrays.
const MAX_LAYERS: usize = 24;
/// Most solvents of the fast `mix`.
const MAX_SOLVENTS: usize = 8;
/// Most solute-table rows of the fast `mix`.
const MAX_ROWS: usize = 16;

/// `exp(x)`, without the call where the result is 0: below −1000 the exact value is under
/// 1e−434, far below half the smallest subnormal (2^−1075 ≈ 2.5e−324), so every libm rounds it to
/// +0 (tested against `f64::exp`).
fn exp_or_zero(x: f64) -> f64 {
    if x < -1000.0 { 0.0 } else { x.exp() }
}

/// `a == b` for material names, comparing the usual short names in 8-byte words instead of
/// calling `memcmp`.
#[inline]
fn same_name(a: &str, b: &str) -> bool {
    a.len() == b.len() && same_bytes(a.as_bytes(), b.as_bytes())
}

/// `a == b` for byte strings.
fn same_bytes(a: &[u8], b: &[u8]) -> bool {
    let n = a.len();
    if n != b.len() {
        return false;
    }
    if n < 8 {
        return a.iter().zip(b).all(|(x, y)| x == y);
    }
    a[..8] == b[..8] && a[n - 8..] == b[n - 8..] && (n <= 16 || a[8..n - 8] == b[8..n - 8])
}

/// `a == b` for lists of names.
fn same_names(a: &[String], b: &[String]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_name(x, y))
}

/// Each layer's density contrast |Σ_i (D_j − D_i)| clipped at `e3`, in the original's float32
/// order: `diff[j] -= D[j] - D[i]` for i = 0, 1, … (i ≠ j) from 0.
fn contrasts(dens: &[f32], diff: &mut [f32], e3: f32) {
    let n = dens.len();
    diff.iter_mut().for_each(|d| *d = 0.0);
    for i in 0..n {
        for j in (0..n).filter(|&j| j != i) {
            diff[j] -= dens[j] - dens[i];
        }
    }
    diff.iter_mut().for_each(|d| *d = d.abs().max(e3));
}

/// The density order and contrasts of the last densities seen.
#[derive(Debug, Clone)]
struct DensityMemo {
    /// Densities the order and contrasts belong to (bits; `n_dens` of them).
    dens: [u32; MAX_LAYERS],
    n_dens: usize,
    order: [usize; MAX_LAYERS],
    diff: [f32; MAX_LAYERS],
}

impl DensityMemo {
    /// The layers densest first (a stable ascending sort, reversed, as the original's
    /// `argsort()[::-1]`) and each layer's contrast ([`contrasts`]), recomputed only when the
    /// densities changed.
    fn order_and_contrast(&mut self, dens: &[f32], e3: f32) -> (&[usize], &[f32]) {
        let n = dens.len();
        let same = self.n_dens == n && self.dens[..n].iter().zip(dens).all(|(a, b)| *a == b.to_bits());
        if !same {
            for (k, d) in dens.iter().enumerate() {
                self.dens[k] = d.to_bits();
            }
            self.n_dens = n;
            // Stable insertion sort: the permutation any stable sort gives.
            let order = &mut self.order[..n];
            for (k, o) in order.iter_mut().enumerate() {
                *o = k;
            }
            for k in 1..n {
                let key = order[k];
                let mut pos = k;
                while pos > 0 && dens[order[pos - 1]].total_cmp(&dens[key]) == std::cmp::Ordering::Greater {
                    order[pos] = order[pos - 1];
                    pos -= 1;
                }
                order[pos] = key;
            }
            order.reverse();
            contrasts(dens, &mut self.diff[..n], e3);
        }
        (&self.order[..n], &self.diff[..n])
    }
}

/// The fast `mix`'s work arrays and memos (on the heap, so that nothing is zeroed per call).
#[derive(Debug, Clone)]
pub(super) struct FastArrays {
    idx: [usize; MAX_LAYERS],
    name_lens: [usize; MAX_LAYERS],
    solvent_mols: [f64; MAX_SOLVENTS],
    v: [f32; MAX_LAYERS],
    dens: [f32; MAX_LAYERS],
    lpol: [f32; MAX_SOLVENTS],
    rows: [(usize, f32, f32); MAX_ROWS],
    s_amt: [f32; MAX_ROWS * MAX_SOLVENTS],
    s: [f32; MAX_LAYERS],
    sf: [f32; MAX_LAYERS],
    time: [f32; MAX_LAYERS],
    dt: [f32; MAX_LAYERS],
    g: [f32; MAX_LAYERS],
    weights: [f64; MAX_SOLVENTS],
    st: [f64; MAX_SOLVENTS],
    st0: [f64; MAX_SOLVENTS],
    v_layer: [f32; MAX_LAYERS],
    positions: [f64; MAX_LAYERS],
    density: DensityMemo,
}

impl Default for FastArrays {
    fn default() -> FastArrays {
        let (layers, layers64, solvents, solvents64) = ([0.0f32; MAX_LAYERS], [0.0f64; MAX_LAYERS], [0.0f32; MAX_SOLVENTS], [0.0f64; MAX_SOLVENTS]);
        FastArrays {
            idx: [0; MAX_LAYERS],
            name_lens: [0; MAX_LAYERS],
            solvent_mols: solvents64,
            v: layers,
            dens: layers,
            lpol: solvents,
            rows: [(0, 0.0, 0.0); MAX_ROWS],
            s_amt: [0.0; MAX_ROWS * MAX_SOLVENTS],
            s: layers,
            sf: layers,
            time: layers,
            dt: layers,
            g: layers,
            weights: solvents64,
            st: solvents64,
            st0: solvents64,
            v_layer: layers,
            positions: layers64,
            density: DensityMemo { dens: [0; MAX_LAYERS], n_dens: usize::MAX, order: [0; MAX_LAYERS], diff: [0.0; MAX_LAYERS] },
        }
    }
}

/// Work arrays of `mix`, kept between calls to avoid allocation (the reference's vectors, and
/// the fast kernel's arrays and memos once it has run).
#[derive(Debug, Clone, Default)]
pub(super) struct MixScratch {
    fast: Option<Box<FastArrays>>,
    layer_idx: Vec<usize>,
    v: Vec<f32>,
    dens: Vec<f32>,
    lpol: Vec<f32>,
    rows: Vec<(usize, f32, f32)>,
    s_amt: Vec<f32>,
    s: Vec<f32>,
    order: Vec<usize>,
    diff: Vec<f32>,
    sf: Vec<f32>,
    time: Vec<f32>,
    dt: Vec<f32>,
    g: Vec<f32>,
    weights: Vec<f64>,
    st: Vec<f64>,
    st0: Vec<f64>,
    v_layer: Vec<f32>,
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::catalog::{Catalog, DataSet};
    use crate::layers::LayeredVessel;
    use crate::legacy_rng::LegacyRng;
    use crate::material::{Material, Phase};

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// Every output of `mix`, as bits: the layer arrays, the solute variance, colours,
    /// materials and the vessel's solute table.
    /// Layer arrays, solute variance, colours, materials, solvent count, solvents, solute table.
    type Outputs = (Vec<Vec<u64>>, u64, Vec<u32>, Vec<String>, usize, Vec<String>, Vec<(String, Vec<u64>)>);

    fn outputs(lv: &LayeredVessel) -> Outputs {
        let l = &lv.layers;
        let arrays = vec![bits(&l.positions), bits(&l.variances), bits(&l.draw_variances), bits(&l.layer_volumes), bits(&l.prev_volumes)];
        let table = lv.vessel.solute_table().iter().map(|(name, row)| (name.clone(), bits(row))).collect();
        (arrays, l.solute_variance.to_bits(), l.colors.iter().map(|c| c.to_bits()).collect(), l.materials.clone(), l.n_solvents, l.solvents.clone(), table)
    }

    /// A dissolved instance of `name` (an ion gets the original's polarity 2.0 and a charge).
    fn dissolved(cat: &Catalog, name: &str) -> (Material, Arc<Material>) {
        let class = cat.material(name).unwrap().clone();
        let mut m = class.as_ref().dissolved();
        if name == "Na" || name == "Cl" {
            m.polarity = 2.0;
            m.charge = if name == "Na" { 1.0 } else { -1.0 };
        }
        m.phase = Phase::Liquid;
        (m, class)
    }

    fn amount(rng: &mut impl RngExt) -> f64 {
        match rng.random_range(0..8) {
            0 => 0.0,
            1 => 10f64.powf(rng.random_range(-15.0..-6.0)),
            2 => rng.random_range(10.0..1e4),
            _ => rng.random_range(0.0..6.0),
        }
    }

    /// A random vessel: up to four solvents (some empty, some overfilling), dissolved solutes
    /// (ions, alkanes), undissolved materials, or none of them.
    fn random_vessel(cat: &Catalog, rng: &mut impl RngExt) -> Vessel {
        let mut v = Vessel::new("mix", rng.random_range(0.05..3.0));
        let mut names = Vec::new();
        for name in ["H2O", "C6H14", "diethyl ether", "ethyl acetate"] {
            if rng.random_bool(0.45) {
                names.push((name, false));
            }
        }
        for name in ["Na", "Cl", "dodecane", "fict_A"] {
            if rng.random_bool(0.4) {
                names.push((name, true));
            }
        }
        for name in ["NaCl", "dodecane", "1-chlorohexane", "LiF"] {
            if rng.random_bool(0.25) {
                names.push((name, false));
            }
        }
        for k in (1..names.len()).rev() {
            names.swap(k, rng.random_range(0..=k));
        }
        for (name, solute) in names {
            let mol = amount(rng);
            if solute {
                let (m, class) = dissolved(cat, name);
                v.add_instance(m, class, mol).unwrap();
            } else {
                v.add(cat.material(name).unwrap(), mol).unwrap();
            }
        }
        // Random splits of the solutes between the solvents, as mixing leaves them.
        for (_, row) in v.solute_table_mut() {
            row.iter_mut().for_each(|x| *x *= rng.random_range(0.0..2.0));
        }
        v.validate_solutes();
        v
    }

    fn random_time(rng: &mut impl RngExt) -> f64 {
        match rng.random_range(0..12) {
            0 => 0.0,
            1 => -1000.0,
            2 => -rng.random_range(0.0..1.5),
            3 => -rng.random_range(0.0..2e-4),
            4 => rng.random_range(0.0..2e-4),
            5 => 0.16,
            6 => rng.random_range(0.0..20.0),
            7 => -1e-12,
            _ => 0.01,
        }
    }

    #[test]
    fn fast_mix_equals_the_reference_bit_for_bit_on_random_vessels() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(77);
        let catalogs = [Catalog::builtin(DataSet::ChemGymRL).unwrap(), Catalog::builtin(DataSet::Corrected).unwrap()];
        let mut fast = LayeredVessel::new(Vessel::new("fast", 1.0));
        let (mut n_mixes, mut n_shaken, mut n_pours, mut n_no_solvent, mut n_multi) = (0, 0, 0, 0, 0);
        for case in 0..3000 {
            let cat = &catalogs[case as usize % 2];
            let mut slow = LayeredVessel::new(random_vessel(cat, &mut rng));
            let mut other = random_vessel(cat, &mut rng);
            // `fast` keeps its work arrays (and memos) from the previous case: they must not
            // matter.
            fast.clone_from(&slow);
            let (mut rng_fast, mut rng_slow) = (LegacyRng::new(case), LegacyRng::new(case));
            for op in 0..rng.random_range(1..12) {
                match rng.random_range(0..10) {
                    0 => {
                        // Pour in from another vessel (new solvents, or more of the same).
                        let litres = rng.random_range(0.0..0.5);
                        let mut other2 = other.clone();
                        other.pour_by_volume(&mut slow.vessel, litres).unwrap();
                        other2.pour_by_volume(&mut fast.vessel, litres).unwrap();
                        n_pours += 1;
                    }
                    1 => {
                        // Pour out.
                        let litres = rng.random_range(0.0..0.5);
                        let (mut sink1, mut sink2) = (Vessel::new("sink", 10.0), Vessel::new("sink", 10.0));
                        slow.vessel.pour_by_volume(&mut sink1, litres).unwrap();
                        fast.vessel.pour_by_volume(&mut sink2, litres).unwrap();
                    }
                    2 => {
                        // Boil off (leaves 0-mol solvents listed).
                        let (mut r1, mut r2) = (Vessel::new("r", 10.0), Vessel::new("r", 10.0));
                        let (tf, ht) = (rng.random_range(300.0..900.0), rng.random_range(0.0..100.0));
                        slow.vessel.heat_contact(tf, ht, Some(&mut r1)).unwrap();
                        fast.vessel.heat_contact(tf, ht, Some(&mut r2)).unwrap();
                    }
                    3 => {
                        // Settle and draw (the same image kernel on both sides: the reference
                        // image is slow on overfull vessels).
                        slow.layers.mix_reference(&mut slow.vessel, 0.01).unwrap();
                        slow.layers.refresh_image(&mut rng_slow);
                        fast.settle_and_draw_with(0.01, &mut rng_fast, Kernels::Fast).unwrap();
                        n_mixes += 1;
                    }
                    _ => {
                        let t = random_time(&mut rng);
                        slow.layers.mix_reference(&mut slow.vessel, t).unwrap();
                        fast.layers.mix(&mut fast.vessel, t).unwrap();
                        n_mixes += 1;
                        n_shaken += usize::from(t < 0.0);
                    }
                }
                let solvent_mol: f64 = slow.vessel.solvents().iter().map(|s| slow.vessel.mol(s)).sum();
                n_no_solvent += usize::from(solvent_mol <= 1e-12 && !slow.vessel.portions().is_empty());
                n_multi += usize::from(slow.vessel.solvents().len() >= 2 && !slow.vessel.solute_table().is_empty());
                assert_eq!(outputs(&fast), outputs(&slow), "case {case} op {op}");
                assert_eq!(fast.vessel, slow.vessel, "case {case} op {op}");
                assert_eq!(fast.layers.pixel_layers(), slow.layers.pixel_layers(), "case {case} op {op}");
            }
        }
        assert!(n_mixes > 10_000 && n_shaken > 2000 && n_pours > 1000 && n_no_solvent > 1000 && n_multi > 3000, "{n_mixes} {n_shaken} {n_pours} {n_no_solvent} {n_multi}");
    }

    #[test]
    fn fast_mix_equals_the_reference_along_repeated_settling_and_shaking() {
        // Long runs of the same call (where the memos are reused) on the extraction vessel.
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let mut v = Vessel::new("ev", 1.0);
        v.add(cat.material("diethyl ether").unwrap(), 4.0).unwrap();
        v.add(cat.material("C6H14").unwrap(), 2.0).unwrap();
        for name in ["Na", "Cl", "dodecane"] {
            let (m, class) = dissolved(&cat, name);
            v.add_instance(m, class, 1.0).unwrap();
        }
        v.add(cat.material("NaCl").unwrap(), 0.3).unwrap();
        let mut slow = LayeredVessel::new(v);
        let mut fast = slow.clone();
        for (t, n) in [(-1000.0, 1), (0.01, 400), (0.0, 50), (-0.2, 3), (0.16, 200), (0.0, 5), (5.0, 50)] {
            for _ in 0..n {
                slow.layers.mix_reference(&mut slow.vessel, t).unwrap();
                fast.layers.mix(&mut fast.vessel, t).unwrap();
                assert_eq!(outputs(&fast), outputs(&slow), "t {t}");
            }
        }
    }

    #[test]
    fn vessels_too_large_for_the_stack_arrays_take_the_reference() {
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let mut v = Vessel::new("big", 1.0);
        for (k, class) in cat.materials().iter().enumerate().take(MAX_LAYERS) {
            v.add(class, 0.01 * (k + 1) as f64).unwrap();
        }
        assert!(v.solvents().len() + v.portions().len() >= MAX_LAYERS);
        let mut slow = LayeredVessel::new(v);
        let mut fast = slow.clone();
        for t in [-1.0, 0.01, 0.0, 0.16] {
            slow.layers.mix_reference(&mut slow.vessel, t).unwrap();
            fast.layers.mix(&mut fast.vessel, t).unwrap();
            assert_eq!(outputs(&fast), outputs(&slow));
        }
        assert!(fast.layers.layer_volumes.len() > MAX_LAYERS / 2, "{}", fast.layers.layer_volumes.len());
    }

    #[test]
    fn solvent_changes_remap_the_arrays_like_sync_solvents() {
        // Old and new solvent lists (subsets in any order, including the same set reordered; old
        // lists with a duplicate), with arrays of any length, remapped both ways.
        let cat = Catalog::builtin(DataSet::ChemGymRL).unwrap();
        let names = ["H2O", "C6H14", "diethyl ether", "ethyl acetate", "ethoxyethane"];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<String> {
            let mut list: Vec<String> = names.iter().filter(|_| rng.random_bool(0.5)).map(|s| (*s).to_owned()).collect();
            for k in (1..list.len()).rev() {
                list.swap(k, rng.random_range(0..=k));
            }
            if rng.random_bool(0.05) && !list.is_empty() {
                list.push(list[0].clone());
            }
            list
        };
        let mut n_same_set = 0;
        for case in 0..5000 {
            let (old, new) = (pick(&mut rng), pick(&mut rng));
            let mut state = LayerState::new(1.0);
            state.solvents = old;
            let values = |rng: &mut rand_chacha::ChaCha8Rng| (0..rng.random_range(0..7)).map(|_| rng.random_range(0.0..1.0)).collect::<Vec<f64>>();
            state.variances = values(&mut rng);
            state.prev_volumes = values(&mut rng);
            state.positions = values(&mut rng);
            let mut vessel = Vessel::new("sync", 1.0);
            for name in &new {
                vessel.add(cat.material(name).unwrap(), 1.0).unwrap();
            }
            let new: Vec<String> = vessel.solvents().to_vec();
            let mut slow = state.clone();
            slow.sync_solvents(&vessel);
            if same_names(&new, &state.solvents) {
                continue;
            }
            n_same_set += usize::from(new.len() == state.solvents.len() && new.iter().all(|s| state.solvents.contains(s)));
            let mut fast = state.clone();
            fast.sync_solvents_in_place(&vessel);
            assert_eq!((bits(&fast.variances), bits(&fast.prev_volumes), bits(&fast.positions), &fast.solvents), (bits(&slow.variances), bits(&slow.prev_volumes), bits(&slow.positions), &slow.solvents), "case {case}");
        }
        assert!(n_same_set > 30, "{n_same_set}");
    }

    #[test]
    fn exp_below_the_cut_is_zero_like_the_library() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for k in 0..100_000 {
            let x = match k % 3 {
                0 => -rng.random_range(700.0..1100.0),
                1 => -10f64.powf(rng.random_range(2.0..300.0)),
                _ => rng.random_range(-50.0..50.0),
            };
            assert_eq!(exp_or_zero(x).to_bits(), x.exp().to_bits(), "{x}");
        }
        for x in [-1000.0, -1000.0 - 1e-10, f64::NEG_INFINITY, -f64::MAX, f64::NAN, -0.0, 0.0] {
            assert_eq!(exp_or_zero(x).to_bits(), x.exp().to_bits(), "{x}");
        }
    }

    #[test]
    fn same_name_is_string_equality() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let alphabet = b"abAB,-5 \xc3";
        let mut n_equal = 0;
        for _ in 0..50_000 {
            let len = rng.random_range(0..40);
            let a: Vec<u8> = (0..len).map(|_| alphabet[rng.random_range(0..alphabet.len() - 1)]).collect();
            let mut b = a.clone();
            match rng.random_range(0..4) {
                0 if len > 0 => b[rng.random_range(0..len)] = b'z',
                1 => b.push(b'a'),
                2 if len > 0 => {
                    b.pop();
                }
                _ => {}
            }
            let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
            assert_eq!(same_name(&a, &b), a == b, "{a:?} {b:?}");
            n_equal += usize::from(a == b);
        }
        assert!(n_equal > 10_000, "{n_equal}");
        let (x, y) = (vec!["diethyl ether".to_owned(), "H2O".to_owned()], vec!["diethyl ether".to_owned(), "H2O".to_owned()]);
        assert!(same_names(&x, &y) && !same_names(&x, &y[..1]) && !same_names(&y[1..], &x[..1]));
    }
}
