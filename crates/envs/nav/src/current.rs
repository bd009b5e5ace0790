//! The sign maximiser of eq. 8.3: max over m in {0,1}^N of |sum_i (-1)^m_i v_i|, in O(N log N).
//!
//! For the maximiser S* = sum s_i v_i and u = S*/|S*|, every s_i equals sign<u, v_i> (flipping a
//! term with s_i <u, v_i> < 0 would raise <u, S> and hence |S|), and <u, v_i> != 0 for v_i != 0
//! (flipping such a term changes |S|^2 by 4|v_i|^2 > 0). So the optimum is a half-plane split: the
//! signs are constant while the direction u turns between two consecutive normals of the v_i.
//! Sorting the N normal angles on [0, pi) and flipping one sign per crossing visits every split.

use std::f64::consts::PI;

/// The signed sum of largest norm, sum_i s_i v_i with s_i in {-1, +1} (eq. 8.3), by a half-plane
/// sweep over the sorted normal angles: O(N log N) instead of 2^N.
#[must_use]
pub fn max_norm_signed_sum(vectors: &[[f64; 2]]) -> [f64; 2] {
    max_norm_signs(vectors).0
}

/// [`max_norm_signed_sum`] together with the signs s_i (+1 for zero vectors).
#[must_use]
pub fn max_norm_signs(vectors: &[[f64; 2]]) -> ([f64; 2], Vec<f64>) {
    let mut signs = vec![1.0; vectors.len()];
    // Breakpoints: the direction u(theta) = (cos, sin) is perpendicular to v_i at
    // theta = angle(v_i) + pi/2 (mod pi).
    let mut events: Vec<(f64, usize)> = vectors
        .iter()
        .enumerate()
        .filter(|(_, v)| v[0] != 0.0 || v[1] != 0.0)
        .map(|(i, v)| ((v[1].atan2(v[0]) + 0.5 * PI).rem_euclid(PI), i))
        .collect();
    if events.is_empty() {
        return ([0.0, 0.0], signs);
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Start strictly inside the arc from the last breakpoint to the first one (+ pi).
    let first = events[0].0;
    let last = events[events.len() - 1].0;
    let theta = if last - first < 1e-12 { first + 0.5 * PI } else { 0.5 * (last + first + PI) };
    let u = [theta.cos(), theta.sin()];
    let mut s = [0.0, 0.0];
    for &(_, i) in &events {
        let v = vectors[i];
        signs[i] = if u[0] * v[0] + u[1] * v[1] >= 0.0 { 1.0 } else { -1.0 };
        s[0] += signs[i] * v[0];
        s[1] += signs[i] * v[1];
    }
    let mut best = (s[0] * s[0] + s[1] * s[1], s, 0usize);
    // Crossing breakpoint k flips s_k; after all N crossings the state is the negation of the start.
    for (step, &(_, i)) in events.iter().enumerate() {
        let v = vectors[i];
        s[0] -= 2.0 * signs[i] * v[0];
        s[1] -= 2.0 * signs[i] * v[1];
        signs[i] = -signs[i];
        let n2 = s[0] * s[0] + s[1] * s[1];
        if n2 > best.0 {
            best = (n2, s, step + 1);
        }
    }
    // Replay the sign flips up to the best state (signs now hold the negated start).
    for s in signs.iter_mut() {
        *s = -*s;
    }
    for &(_, i) in events.iter().take(best.2) {
        signs[i] = -signs[i];
    }
    (best.1, signs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Enumerates all 2^N sign vectors.
    fn brute_force(v: &[[f64; 2]]) -> f64 {
        let mut best: f64 = 0.0;
        for mask in 0u32..(1 << v.len()) {
            let mut s = [0.0, 0.0];
            for (i, vi) in v.iter().enumerate() {
                let sign = if mask & (1 << i) != 0 { -1.0 } else { 1.0 };
                s[0] += sign * vi[0];
                s[1] += sign * vi[1];
            }
            best = best.max(s[0].hypot(s[1]));
        }
        best
    }

    #[test]
    fn half_plane_sweep_equals_brute_force_up_to_twelve_vectors() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for trial in 0..600 {
            let n = trial % 13;
            let mut v: Vec<[f64; 2]> =
                (0..n).map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect();
            // Degenerate cases: collinear pairs, zero vectors, exact opposites.
            if n >= 3 && trial % 5 == 0 {
                v[1] = [2.0 * v[0][0], 2.0 * v[0][1]];
                v[2] = [0.0, 0.0];
            }
            if n >= 4 && trial % 7 == 0 {
                v[3] = [-v[0][0], -v[0][1]];
            }
            let (s, signs) = max_norm_signs(&v);
            let bf = brute_force(&v);
            assert!((s[0].hypot(s[1]) - bf).abs() < 1e-12 * (1.0 + bf), "n={n}: {s:?} vs {bf}");
            // The returned signs reproduce the returned sum.
            let mut check = [0.0, 0.0];
            for (vi, si) in v.iter().zip(&signs) {
                check[0] += si * vi[0];
                check[1] += si * vi[1];
            }
            assert!((check[0] - s[0]).abs() < 1e-12 && (check[1] - s[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn simple_cases() {
        assert_eq!(max_norm_signed_sum(&[]), [0.0, 0.0]);
        let s = max_norm_signed_sum(&[[1.0, 0.0], [-1.0, 0.0]]);
        assert!((s[0].hypot(s[1]) - 2.0).abs() < 1e-12);
        // Orthogonal unit vectors: the best is the diagonal, norm sqrt(2).
        let s = max_norm_signed_sum(&[[1.0, 0.0], [0.0, 1.0]]);
        assert!((s[0].hypot(s[1]) - 2f64.sqrt()).abs() < 1e-12);
    }
}
