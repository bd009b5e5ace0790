//! Numerically stable softmax, categorical and diagonal-Gaussian log-probabilities and
//! entropies, with their gradients with respect to the network outputs.
//!
//! With logits z and p = softmax(z): `log p_a = z_a - logsumexp(z)`,
//! `d log p_a / d z = onehot(a) - p`, `H = -sum p log p` and `dH / dz_j = -p_j (log p_j + H)`.
//! For a diagonal Gaussian with mean mu and log standard deviation s:
//! `log N(x) = sum_i -((x_i - mu_i) / e^{s_i})^2 / 2 - s_i - ln(2 pi) / 2`,
//! `H = sum_i s_i + (1 + ln(2 pi)) / 2`.

/// `ln(2 pi) / 2`.
const HALF_LN_2PI: f32 = 0.918_938_5;

/// `out = log_softmax(logits)` for one row, shifted by the maximum so nothing overflows.
pub fn log_softmax(logits: &[f32], out: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|z| (z - max).exp()).sum();
    let log_norm = max + sum.ln();
    for (o, z) in out.iter_mut().zip(logits) {
        *o = z - log_norm;
    }
}

/// `out = softmax(logits)` for one row.
pub fn softmax(logits: &[f32], out: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for (o, z) in out.iter_mut().zip(logits) {
        *o = (z - max).exp();
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
}

/// [`log_softmax`] of every row of a `rows x n_cols` matrix.
pub fn log_softmax_rows(logits: &[f32], n_cols: usize, out: &mut [f32]) {
    for (row, o) in logits.chunks_exact(n_cols).zip(out.chunks_exact_mut(n_cols)) {
        log_softmax(row, o);
    }
}

/// [`softmax`] of every row of a `rows x n_cols` matrix.
pub fn softmax_rows(logits: &[f32], n_cols: usize, out: &mut [f32]) {
    for (row, o) in logits.chunks_exact(n_cols).zip(out.chunks_exact_mut(n_cols)) {
        softmax(row, o);
    }
}

/// `log p_action` of the categorical distribution with `logits`.
#[must_use]
pub fn categorical_log_prob(logits: &[f32], action: usize) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|z| (z - max).exp()).sum();
    logits[action] - max - sum.ln()
}

/// Entropy `-sum p log p` of the categorical distribution with `logits`.
#[must_use]
pub fn categorical_entropy(logits: &[f32]) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|z| (z - max).exp()).sum();
    let log_norm = max + sum.ln();
    -logits
        .iter()
        .map(|z| {
            let log_p = z - log_norm;
            log_p.exp() * log_p
        })
        .sum::<f32>()
}

/// Adds `scale * d log p_action / d logits = scale (onehot(action) - p)` to `grad`.
pub fn categorical_log_prob_grad(logits: &[f32], action: usize, scale: f32, grad: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|z| (z - max).exp()).sum();
    for (j, (g, z)) in grad.iter_mut().zip(logits).enumerate() {
        let p = (z - max).exp() / sum;
        *g += scale * (if j == action { 1.0 } else { 0.0 } - p);
    }
}

/// Adds `scale * dH / d logits = -scale p_j (log p_j + H)` to `grad`.
pub fn categorical_entropy_grad(logits: &[f32], scale: f32, grad: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|z| (z - max).exp()).sum();
    let log_norm = max + sum.ln();
    let entropy = categorical_entropy(logits);
    for (g, z) in grad.iter_mut().zip(logits) {
        let log_p = z - log_norm;
        *g -= scale * log_p.exp() * (log_p + entropy);
    }
}

/// `log N(x; mean, diag(exp(log_std))^2)`, summed over the components.
#[must_use]
pub fn gaussian_log_prob(mean: &[f32], log_std: &[f32], x: &[f32]) -> f32 {
    mean.iter()
        .zip(log_std)
        .zip(x)
        .map(|((m, s), x)| {
            let z = (x - m) / s.exp();
            -0.5 * z * z - s - HALF_LN_2PI
        })
        .sum()
}

/// Entropy of a diagonal Gaussian with `log_std`: `sum s_i + (1 + ln 2 pi) / 2` per component.
#[must_use]
pub fn gaussian_entropy(log_std: &[f32]) -> f32 {
    log_std.iter().map(|s| s + 0.5 + HALF_LN_2PI).sum()
}

/// Adds `scale` times the gradients of [`gaussian_log_prob`] to `grad_mean`
/// (`(x - mu) / sigma^2`) and `grad_log_std` (`((x - mu) / sigma)^2 - 1`).
pub fn gaussian_log_prob_grad(
    mean: &[f32],
    log_std: &[f32],
    x: &[f32],
    scale: f32,
    grad_mean: &mut [f32],
    grad_log_std: &mut [f32],
) {
    for i in 0..mean.len() {
        let sigma = log_std[i].exp();
        let z = (x[i] - mean[i]) / sigma;
        grad_mean[i] += scale * z / sigma;
        grad_log_std[i] += scale * (z * z - 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-12)
    }

    #[test]
    fn categorical_matches_closed_forms() {
        // logits (1, 2, 3): p = e^k / (e + e^2 + e^3).
        let z = [1.0f32, 2.0, 3.0];
        let norm = (1f64.exp() + 2f64.exp() + 3f64.exp()).ln();
        let p: Vec<f64> = (1..=3).map(|k| (f64::from(k) - norm).exp()).collect();
        assert!(rel(f64::from(categorical_log_prob(&z, 0)), 1.0 - norm) < 1e-6);
        let h: f64 = -p.iter().map(|q| q * q.ln()).sum::<f64>();
        assert!(rel(f64::from(categorical_entropy(&z)), h) < 1e-6);
        let mut out = [0.0; 3];
        softmax(&z, &mut out);
        for (o, q) in out.iter().zip(&p) {
            assert!(rel(f64::from(*o), *q) < 1e-6);
        }
        // Huge logits do not overflow.
        assert!(categorical_log_prob(&[1000.0, 0.0], 0).abs() < 1e-6);
        assert!(categorical_entropy(&[1000.0, 0.0]).abs() < 1e-6);
    }

    #[test]
    fn categorical_gradients_match_finite_differences() {
        let z = [0.3f32, -1.2, 0.8, 2.0];
        let mut g_lp = [0.0; 4];
        let mut g_h = [0.0; 4];
        categorical_log_prob_grad(&z, 2, 1.0, &mut g_lp);
        categorical_entropy_grad(&z, 1.0, &mut g_h);
        let f64_log_prob = |z: &[f64], a: usize| {
            let norm = z.iter().map(|v| v.exp()).sum::<f64>().ln();
            z[a] - norm
        };
        let f64_entropy = |z: &[f64]| {
            let norm = z.iter().map(|v| v.exp()).sum::<f64>().ln();
            -z.iter().map(|v| (v - norm).exp() * (v - norm)).sum::<f64>()
        };
        let h = 1e-6;
        for j in 0..4 {
            let mut plus: Vec<f64> = z.iter().map(|&v| f64::from(v)).collect();
            let mut minus = plus.clone();
            plus[j] += h;
            minus[j] -= h;
            let d_lp = (f64_log_prob(&plus, 2) - f64_log_prob(&minus, 2)) / (2.0 * h);
            let d_h = (f64_entropy(&plus) - f64_entropy(&minus)) / (2.0 * h);
            assert!((f64::from(g_lp[j]) - d_lp).abs() < 1e-5, "log-prob grad {j}");
            assert!((f64::from(g_h[j]) - d_h).abs() < 1e-5, "entropy grad {j}");
        }
    }

    #[test]
    fn gaussian_matches_closed_forms_and_gradients() {
        let (m, s, x) = ([0.5f32, -1.0], [0.2f32, -0.7], [1.1f32, -0.4]);
        let expected: f64 = (0..2)
            .map(|i| {
                let sigma = f64::from(s[i]).exp();
                let z = (f64::from(x[i]) - f64::from(m[i])) / sigma;
                -0.5 * z * z - sigma.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
            })
            .sum();
        assert!(rel(f64::from(gaussian_log_prob(&m, &s, &x)), expected) < 1e-6);
        let h_expected: f64 = s.iter().map(|v| f64::from(*v) + 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln()).sum();
        assert!(rel(f64::from(gaussian_entropy(&s)), h_expected) < 1e-6);
        let (mut gm, mut gs) = ([0.0f32; 2], [0.0f32; 2]);
        gaussian_log_prob_grad(&m, &s, &x, 1.0, &mut gm, &mut gs);
        let h = 1e-3f32;
        for i in 0..2 {
            let (mut mp, mut mm) = (m, m);
            mp[i] += h;
            mm[i] -= h;
            let d = (gaussian_log_prob(&mp, &s, &x) - gaussian_log_prob(&mm, &s, &x)) / (2.0 * h);
            assert!((gm[i] - d).abs() < 1e-3, "mean grad {i}");
            let (mut sp, mut sm) = (s, s);
            sp[i] += h;
            sm[i] -= h;
            let d = (gaussian_log_prob(&m, &sp, &x) - gaussian_log_prob(&m, &sm, &x)) / (2.0 * h);
            assert!((gs[i] - d).abs() < 1e-3, "log-std grad {i}");
        }
    }
}
