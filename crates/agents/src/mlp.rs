//! A small hand-written f32 multilayer perceptron: observation -> one tanh hidden layer -> one
//! output per action, forward pass only (thesis figure 4.1 b).
//!
//! At this size a framework costs about ten times the arithmetic (a batch-1 forward pass of a
//! 2x64 network takes under 1 us written out and about 8 us in candle; `cargo bench -p gomdp-nn
//! --bench mlp` measures both), so the forward pass is written out: the input layer runs
//! input-major so the hidden loop vectorises, tanh is a rational approximation that vectorises,
//! and the output dot products use eight accumulators.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// A network `n_inputs -> n_hidden (tanh) -> n_outputs` with all parameters in one vector.
///
/// Layout of `params`: input weights (input-major: `[i * n_hidden + j]`), hidden biases, output
/// weights (output-major: `[a * n_hidden + j]`), output biases.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    n_inputs: usize,
    n_hidden: usize,
    n_outputs: usize,
    params: Vec<f32>,
}

/// Reusable buffers of one forward pass, so the hot loop never allocates.
#[derive(Debug, Clone)]
pub struct MlpScratch {
    hidden: Vec<f32>,
    outputs: Vec<f32>,
}

impl Mlp {
    /// A network with every weight and bias zero.
    #[must_use]
    pub fn zeros(n_inputs: usize, n_hidden: usize, n_outputs: usize) -> Self {
        let n = n_inputs * n_hidden + n_hidden + n_hidden * n_outputs + n_outputs;
        Mlp {
            n_inputs,
            n_hidden,
            n_outputs,
            params: vec![0.0; n],
        }
    }

    /// A network with every weight and bias drawn from N(0, `std`^2).
    #[must_use]
    pub fn random_normal<R: Rng + ?Sized>(
        n_inputs: usize,
        n_hidden: usize,
        n_outputs: usize,
        std: f32,
        rng: &mut R,
    ) -> Self {
        let mut net = Mlp::zeros(n_inputs, n_hidden, n_outputs);
        for p in &mut net.params {
            let z: f32 = rng.sample(StandardNormal);
            *p = std * z;
        }
        net
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of hidden units.
    #[must_use]
    pub fn n_hidden(&self) -> usize {
        self.n_hidden
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// Every weight and bias, in the layout documented on [`Mlp`].
    #[must_use]
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Mutable access to every weight and bias.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Adds `std` N(0, 1) to every weight and bias (thesis §4.2: w -> w + ε δ).
    pub fn mutate<R: Rng + ?Sized>(&mut self, std: f32, rng: &mut R) {
        for p in &mut self.params {
            let z: f32 = rng.sample(StandardNormal);
            *p += std * z;
        }
    }

    /// Buffers for [`Mlp::forward`].
    #[must_use]
    pub fn scratch(&self) -> MlpScratch {
        MlpScratch {
            hidden: vec![0.0; self.n_hidden],
            outputs: vec![0.0; self.n_outputs],
        }
    }

    /// The outputs for input `x` (length `n_inputs`; extra components are ignored, missing ones
    /// count as zero).
    pub fn forward<'s>(&self, x: &[f32], scratch: &'s mut MlpScratch) -> &'s [f32] {
        let h = self.n_hidden;
        let (w_in, rest) = self.params.split_at(self.n_inputs * h);
        let (b_hidden, rest) = rest.split_at(h);
        let (w_out, b_out) = rest.split_at(h * self.n_outputs);
        scratch.hidden.resize(h, 0.0);
        scratch.outputs.resize(self.n_outputs, 0.0);
        let hidden = &mut scratch.hidden[..];
        hidden.copy_from_slice(b_hidden);
        for (row, &xi) in w_in.chunks_exact(h).zip(x) {
            axpy(hidden, row, xi);
        }
        tanh_in_place(hidden);
        for ((out, row), &b) in scratch
            .outputs
            .iter_mut()
            .zip(w_out.chunks_exact(h))
            .zip(b_out)
        {
            *out = b + dot(row, hidden);
        }
        &scratch.outputs
    }

    /// The index of the largest output for input `x` (first one on ties): the greedy action.
    pub fn argmax(&self, x: &[f32], scratch: &mut MlpScratch) -> usize {
        let out = self.forward(x, scratch);
        let mut best = 0;
        for (a, &v) in out.iter().enumerate().skip(1) {
            if v > out[best] {
                best = a;
            }
        }
        best
    }
}

/// tanh(x) as a rational function (Eigen's `ptanh_float` coefficients), max abs error ~1e-6 on
/// all of f32; branch-free so that loops over it vectorise.
#[must_use]
#[inline]
pub fn fast_tanh(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    const A1: f32 = 4.893_524_6e-3;
    const A3: f32 = 6.372_619_3e-4;
    const A5: f32 = 1.485_722_4e-5;
    const A7: f32 = 5.122_297e-8;
    const A9: f32 = -8.604_672e-11;
    const A11: f32 = 2.000_188e-13;
    const A13: f32 = -2.760_768_5e-16;
    const B0: f32 = 4.893_525e-3;
    const B2: f32 = 2.268_434_7e-3;
    const B4: f32 = 1.185_347e-4;
    const B6: f32 = 1.198_258_4e-6;
    // max/min rather than clamp: the same result, and it lowers to packed min/max.
    #[allow(clippy::manual_clamp)]
    let x = x.max(-CLAMP).min(CLAMP);
    let x2 = x * x;
    let p = x * (A1 + x2 * (A3 + x2 * (A5 + x2 * (A7 + x2 * (A9 + x2 * (A11 + x2 * A13))))));
    let q = B0 + x2 * (B2 + x2 * (B4 + x2 * B6));
    p / q
}

/// `y += a x`, eight lanes at a time.
#[inline]
#[allow(clippy::needless_range_loop)]
fn axpy(y: &mut [f32], x: &[f32], a: f32) {
    let mut ys = y.chunks_exact_mut(8);
    let mut xs = x.chunks_exact(8);
    for (yc, xc) in (&mut ys).zip(&mut xs) {
        let yc: &mut [f32; 8] = yc.try_into().unwrap_or_else(|_| unreachable!());
        let xc: &[f32; 8] = xc.try_into().unwrap_or_else(|_| unreachable!());
        for k in 0..8 {
            yc[k] += a * xc[k];
        }
    }
    for (yv, xv) in ys.into_remainder().iter_mut().zip(xs.remainder()) {
        *yv += a * xv;
    }
}

/// tanh of every element, eight lanes at a time.
#[inline]
#[allow(clippy::needless_range_loop)]
fn tanh_in_place(v: &mut [f32]) {
    let mut chunks = v.chunks_exact_mut(8);
    for c in &mut chunks {
        let c: &mut [f32; 8] = c.try_into().unwrap_or_else(|_| unreachable!());
        for k in 0..8 {
            c[k] = fast_tanh(c[k]);
        }
    }
    for x in chunks.into_remainder() {
        *x = fast_tanh(*x);
    }
}

/// Dot product with eight independent accumulators (vectorises without reassociation flags).
#[inline]
#[allow(clippy::needless_range_loop)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks_a = a.chunks_exact(8);
    let chunks_b = b.chunks_exact(8);
    let (rest_a, rest_b) = (chunks_a.remainder(), chunks_b.remainder());
    for (ca, cb) in chunks_a.zip(chunks_b) {
        let ca: &[f32; 8] = ca.try_into().unwrap_or_else(|_| unreachable!());
        let cb: &[f32; 8] = cb.try_into().unwrap_or_else(|_| unreachable!());
        for k in 0..8 {
            acc[k] += ca[k] * cb[k];
        }
    }
    let mut sum = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in rest_a.iter().zip(rest_b) {
        sum += x * y;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fast_tanh_is_accurate() {
        let mut worst = 0.0f64;
        for k in -200_000..=200_000 {
            let x = k as f32 * 1e-4;
            let err = (f64::from(fast_tanh(x)) - f64::from(x).tanh()).abs();
            worst = worst.max(err);
        }
        assert!(worst < 2e-6, "max error {worst}");
        assert_eq!(fast_tanh(1e30), 1.0f32.min(fast_tanh(1e30)));
        assert!((fast_tanh(100.0) - 1.0).abs() < 1e-6 && (fast_tanh(-100.0) + 1.0).abs() < 1e-6);
        assert_eq!(fast_tanh(0.0), 0.0);
    }

    /// The forward pass equals the textbook f64 computation.
    #[test]
    fn forward_matches_a_reference_implementation() {
        for (n_in, n_hidden, n_out) in [(2, 256, 8), (4, 256, 9), (3, 13, 2)] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let net = Mlp::random_normal(n_in, n_hidden, n_out, 0.5, &mut rng);
            let x: Vec<f32> = (0..n_in).map(|i| 0.3 * i as f32 - 0.2).collect();
            let p: Vec<f64> = net.params().iter().map(|&v| f64::from(v)).collect();
            let w_in = &p[..n_in * n_hidden];
            let b_h = &p[n_in * n_hidden..n_in * n_hidden + n_hidden];
            let w_out =
                &p[n_in * n_hidden + n_hidden..n_in * n_hidden + n_hidden + n_hidden * n_out];
            let b_out = &p[p.len() - n_out..];
            let hidden: Vec<f64> = (0..n_hidden)
                .map(|j| {
                    (b_h[j]
                        + (0..n_in)
                            .map(|i| w_in[i * n_hidden + j] * f64::from(x[i]))
                            .sum::<f64>())
                    .tanh()
                })
                .collect();
            let expect: Vec<f64> = (0..n_out)
                .map(|a| {
                    b_out[a]
                        + (0..n_hidden)
                            .map(|j| w_out[a * n_hidden + j] * hidden[j])
                            .sum::<f64>()
                })
                .collect();
            let mut scratch = net.scratch();
            let got = net.forward(&x, &mut scratch).to_vec();
            for (g, e) in got.iter().zip(&expect) {
                assert!(
                    (f64::from(*g) - e).abs() < 1e-4 * (1.0 + e.abs()),
                    "{g} vs {e}"
                );
            }
            let best = (0..n_out).fold(0, |b, a| if expect[a] > expect[b] { a } else { b });
            assert_eq!(net.argmax(&x, &mut scratch), best);
        }
    }

    #[test]
    fn mutation_adds_gaussian_noise_of_the_given_scale() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let parent = Mlp::zeros(2, 256, 8);
        let mut child = parent.clone();
        child.mutate(0.05, &mut rng);
        let n = child.params().len() as f64;
        let mean = child.params().iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = child
            .params()
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        assert_eq!(n as usize, 2 * 256 + 256 + 256 * 8 + 8);
        assert!(mean.abs() < 0.003, "mean {mean}");
        assert!((var.sqrt() - 0.05).abs() < 0.002, "std {}", var.sqrt());
    }
}
