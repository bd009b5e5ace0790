//! A fully connected network with all parameters in one flat vector and hand-written backprop.
//!
//! Layer `l` maps `sizes[l]` inputs to `sizes[l + 1]` outputs as `y = W x + b`; hidden layers
//! apply the activation, the output layer is the identity.
//! The parameters of layer `l` sit in the flat vector as the weight `[out x in]` row-major,
//! then the bias `[out]`, so optimizers, gradient clipping and checkpoints work on one slice.
//!
//! The batched pass runs on `matrixmultiply`'s sgemm with strides, so no transpose is ever
//! materialised: forward is `Y = X W^T`, backward is `dW += delta^T X` and `dX = delta W`.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::checkpoint::Checkpoint;
use crate::error::{Error, Result, check_len};
use crate::gemm::{Strides, sgemm};

/// The hidden-layer nonlinearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Activation {
    /// `tanh(z)`; its derivative is `1 - tanh(z)^2`.
    Tanh,
    /// `max(z, 0)`; its derivative is taken as 0 at `z = 0`, as PyTorch does.
    Relu,
}

impl Activation {
    #[inline]
    fn apply(self, z: f32) -> f32 {
        match self {
            Activation::Tanh => z.tanh(),
            Activation::Relu => z.max(0.0),
        }
    }

    /// The derivative expressed through the activation's output `y`.
    #[inline]
    fn derivative_from_output(self, y: f32) -> f32 {
        match self {
            Activation::Tanh => 1.0 - y * y,
            Activation::Relu => {
                if y > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// A multilayer perceptron `sizes[0] -> sizes[1] -> ... -> sizes[L]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    activation: Activation,
    params: Vec<f32>,
    /// Offset of layer `l`'s weight in `params`; its bias follows the weight.
    offsets: Vec<usize>,
}

/// The activations one batched [`Mlp::forward`] records for [`Mlp::backward`].
///
/// A tape is reusable: buffers grow to the largest batch seen and are never shrunk.
#[derive(Debug, Clone, Default)]
pub struct Tape {
    batch: usize,
    /// `acts[0]` is the input, `acts[l + 1]` the output of layer `l` (after its activation).
    acts: Vec<Vec<f32>>,
    delta: Vec<f32>,
    delta_prev: Vec<f32>,
    sizes: Vec<usize>,
}

impl Tape {
    /// An empty tape.
    #[must_use]
    pub fn new() -> Self {
        Tape::default()
    }

    /// The batch size of the recorded pass (0 before the first).
    #[must_use]
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The output of the recorded pass, `batch x out`.
    #[must_use]
    pub fn output(&self) -> &[f32] {
        match self.acts.len() {
            0 => &[],
            n => &self.acts[n - 1][..self.batch * self.sizes[n - 1]],
        }
    }
}

impl Mlp {
    /// A network with all parameters zero; call an `init_*` method before training.
    pub fn new(sizes: &[usize], activation: Activation) -> Result<Self> {
        if sizes.len() < 2 {
            return Err(Error::InvalidSizes { sizes: sizes.to_vec(), reason: "need at least an input and an output size" });
        }
        if sizes.contains(&0) {
            return Err(Error::InvalidSizes { sizes: sizes.to_vec(), reason: "every size must be at least 1" });
        }
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[0] * w[1] + w[1];
        }
        Ok(Mlp { sizes: sizes.to_vec(), activation, params: vec![0.0; n], offsets })
    }

    /// The layer sizes `[in, h1, ..., out]`.
    #[must_use]
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// The hidden activation.
    #[must_use]
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_inputs(&self) -> usize {
        self.sizes[0]
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// Number of layers (weight matrices).
    #[must_use]
    pub fn n_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Number of parameters, the length of [`Mlp::params`].
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// All parameters, layer by layer: weight `[out x in]` row-major, then bias.
    #[must_use]
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, mutably (for optimizers and loading).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Layer `l`'s weight `[out x in]` row-major and bias.
    #[must_use]
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
        let w0 = self.offsets[l];
        let b0 = w0 + n_in * n_out;
        (&self.params[w0..b0], &self.params[b0..b0 + n_out])
    }

    /// Orthogonal weights (QR of a Gaussian matrix, as `torch.nn.init.orthogonal_`) scaled by
    /// `hidden_gain` in the hidden layers and `output_gain` in the output layer; zero biases.
    ///
    /// CleanRL and SB3 use gain sqrt(2) for hidden layers, 0.01 for a policy head and 1.0 for a
    /// value head. A weight with `out <= in` gets orthonormal rows (`W W^T = gain^2 I`), otherwise
    /// orthonormal columns (`W^T W = gain^2 I`).
    pub fn init_orthogonal<R: Rng + ?Sized>(&mut self, hidden_gain: f32, output_gain: f32, rng: &mut R) {
        let n_layers = self.n_layers();
        for l in 0..n_layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let gain = if l + 1 == n_layers { output_gain } else { hidden_gain };
            let w = orthogonal_matrix(n_out, n_in, gain, rng);
            let w0 = self.offsets[l];
            self.params[w0..w0 + n_in * n_out].copy_from_slice(&w);
            self.params[w0 + n_in * n_out..w0 + n_in * n_out + n_out].fill(0.0);
        }
    }

    /// PyTorch's `nn.Linear` default: weights and biases uniform in `[-1/sqrt(in), 1/sqrt(in)]`.
    pub fn init_default<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        for l in 0..self.n_layers() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let bound = 1.0 / (n_in as f32).sqrt();
            let w0 = self.offsets[l];
            for p in &mut self.params[w0..w0 + n_in * n_out + n_out] {
                *p = rng.random_range(-bound..bound);
            }
        }
    }

    /// Length of the scratch buffer [`Mlp::forward_one`] needs: twice the widest hidden layer.
    #[must_use]
    pub fn scratch_len(&self) -> usize {
        2 * self.sizes[1..self.sizes.len() - 1].iter().copied().max().unwrap_or(0)
    }

    /// The output for one input, without allocating: `out` has `n_outputs` elements, `scratch`
    /// at least [`Mlp::scratch_len`].
    ///
    /// Plain dot products over the row-major weights: at batch 1 they beat sgemm's packing
    /// (measured in `cargo bench -p gomdp-nn --bench mlp`, `mlp/forward_one` against
    /// `mlp/forward_batch-1`).
    pub fn forward_one(&self, x: &[f32], out: &mut [f32], scratch: &mut [f32]) -> Result<()> {
        check_len("input", self.n_inputs(), x.len())?;
        check_len("output", self.n_outputs(), out.len())?;
        let need = self.scratch_len();
        if scratch.len() < need {
            return Err(Error::BufferLength { what: "scratch", expected: need, got: scratch.len() });
        }
        let n_layers = self.n_layers();
        let half = need / 2;
        let (mut current, mut next) = scratch[..need].split_at_mut(half);
        for l in 0..n_layers {
            let (w, b) = self.layer(l);
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let input: &[f32] = if l == 0 { x } else { &current[..n_in] };
            if l + 1 == n_layers {
                affine(w, b, input, out);
            } else {
                let target = &mut next[..n_out];
                affine(w, b, input, target);
                for y in target.iter_mut() {
                    *y = self.activation.apply(*y);
                }
                std::mem::swap(&mut current, &mut next);
            }
        }
        Ok(())
    }
}

impl Mlp {
    /// The outputs for `batch` inputs (`x` is `batch x n_inputs`, row-major), recording the
    /// activations in `tape` for [`Mlp::backward`]; returns `batch x n_outputs`.
    pub fn forward<'t>(&self, x: &[f32], batch: usize, tape: &'t mut Tape) -> Result<&'t [f32]> {
        check_len("input batch", batch * self.n_inputs(), x.len())?;
        let n_layers = self.n_layers();
        if tape.acts.len() != n_layers + 1 || tape.sizes != self.sizes {
            tape.acts = vec![Vec::new(); n_layers + 1];
            tape.sizes = self.sizes.clone();
        }
        tape.batch = batch;
        for (act, &size) in tape.acts.iter_mut().zip(&self.sizes) {
            if act.len() < batch * size {
                act.resize(batch * size, 0.0);
            }
        }
        tape.acts[0][..x.len()].copy_from_slice(x);
        for l in 0..n_layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            let (before, after) = tape.acts.split_at_mut(l + 1);
            let input = &before[l][..batch * n_in];
            let output = &mut after[0][..batch * n_out];
            for row in output.chunks_exact_mut(n_out) {
                row.copy_from_slice(b);
            }
            // Y (batch x out) += X (batch x in) W^T (in x out, the transpose of row-major W).
            sgemm(
                1.0,
                input,
                Strides::row_major(batch, n_in),
                w,
                Strides::transposed(n_in, n_out),
                1.0,
                output,
                Strides::row_major(batch, n_out),
            );
            if l + 1 < n_layers {
                for y in output.iter_mut() {
                    *y = self.activation.apply(*y);
                }
            }
        }
        Ok(tape.output())
    }

    /// Backpropagates `grad_out = dL/dY` (`batch x n_outputs`) through the pass recorded in
    /// `tape`, ADDING dL/dparams to `grads` (length [`Mlp::n_params`]) and, when given, writing
    /// dL/dX (`batch x n_inputs`) to `grad_input`.
    pub fn backward(
        &self,
        tape: &mut Tape,
        grad_out: &[f32],
        grads: &mut [f32],
        grad_input: Option<&mut [f32]>,
    ) -> Result<()> {
        if tape.sizes != self.sizes || tape.acts.len() != self.sizes.len() {
            return Err(Error::EmptyTape { sizes: self.sizes.clone() });
        }
        let batch = tape.batch;
        check_len("output gradient", batch * self.n_outputs(), grad_out.len())?;
        check_len("parameter gradient", self.n_params(), grads.len())?;
        if let Some(g) = &grad_input {
            check_len("input gradient", batch * self.n_inputs(), g.len())?;
        }
        let n_layers = self.n_layers();
        let widest = self.sizes.iter().copied().max().unwrap_or(0) * batch;
        for buf in [&mut tape.delta, &mut tape.delta_prev] {
            if buf.len() < widest {
                buf.resize(widest, 0.0);
            }
        }
        tape.delta[..grad_out.len()].copy_from_slice(grad_out);
        let mut grad_input = grad_input;
        for l in (0..n_layers).rev() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, _) = self.layer(l);
            let input = &tape.acts[l][..batch * n_in];
            let delta = &tape.delta[..batch * n_out];
            let w0 = self.offsets[l];
            let (grad_w, grad_b) = grads[w0..w0 + n_in * n_out + n_out].split_at_mut(n_in * n_out);
            // dW (out x in) += delta^T (out x batch) X (batch x in).
            sgemm(
                1.0,
                delta,
                Strides::transposed(n_out, batch),
                input,
                Strides::row_major(batch, n_in),
                1.0,
                grad_w,
                Strides::row_major(n_out, n_in),
            );
            for row in delta.chunks_exact(n_out) {
                for (g, d) in grad_b.iter_mut().zip(row) {
                    *g += d;
                }
            }
            if l == 0 && grad_input.is_none() {
                break;
            }
            // dX (batch x in) = delta (batch x out) W (out x in).
            let target: &mut [f32] = match (&mut grad_input, l) {
                (Some(g), 0) => g,
                _ => &mut tape.delta_prev[..batch * n_in],
            };
            sgemm(
                1.0,
                delta,
                Strides::row_major(batch, n_out),
                w,
                Strides::row_major(n_out, n_in),
                0.0,
                target,
                Strides::row_major(batch, n_in),
            );
            if l > 0 {
                let act = self.activation;
                for (d, y) in tape.delta_prev[..batch * n_in].iter_mut().zip(input) {
                    *d *= act.derivative_from_output(*y);
                }
                std::mem::swap(&mut tape.delta, &mut tape.delta_prev);
            }
        }
        Ok(())
    }

    /// Stores each layer as tensors `{prefix}.{l}.weight` `[out, in]` and `{prefix}.{l}.bias`
    /// `[out]`, the names and shapes of PyTorch's `nn.Linear` in a `Sequential`.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> Result<()> {
        for l in 0..self.n_layers() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            checkpoint.insert_tensor(&format!("{prefix}.{l}.weight"), &[n_out, n_in], w)?;
            checkpoint.insert_tensor(&format!("{prefix}.{l}.bias"), &[n_out], b)?;
        }
        Ok(())
    }

    /// Loads the tensors [`Mlp::save_into`] wrote, checking every name and shape first.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> Result<()> {
        let mut params = self.params.clone();
        for l in 0..self.n_layers() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let w0 = self.offsets[l];
            let w = checkpoint.tensor(&format!("{prefix}.{l}.weight"), &[n_out, n_in])?;
            params[w0..w0 + n_in * n_out].copy_from_slice(w);
            let b = checkpoint.tensor(&format!("{prefix}.{l}.bias"), &[n_out])?;
            params[w0 + n_in * n_out..w0 + n_in * n_out + n_out].copy_from_slice(b);
        }
        self.params = params;
        Ok(())
    }
}

/// `out = W x + b` for row-major `W` (`out.len() x x.len()`).
fn affine(w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) {
    let n_in = x.len();
    for ((y, row), bias) in out.iter_mut().zip(w.chunks_exact(n_in)).zip(b) {
        *y = bias + dot(row, x);
    }
}

/// A dot product with eight independent accumulators, so the compiler vectorises it.
#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks_a = a.chunks_exact(8);
    let chunks_b = b.chunks_exact(8);
    let (tail_a, tail_b) = (chunks_a.remainder(), chunks_b.remainder());
    for (ca, cb) in chunks_a.zip(chunks_b) {
        for k in 0..8 {
            acc[k] += ca[k] * cb[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in tail_a.iter().zip(tail_b) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// A `rows x cols` row-major matrix with orthonormal rows (`rows <= cols`) or columns, times `gain`.
///
/// Modified Gram-Schmidt (in f64) on the columns of a tall Gaussian matrix is its thin QR with
/// a positive diagonal of R, the sign convention `torch.nn.init.orthogonal_` applies.
pub(crate) fn orthogonal_matrix<R: Rng + ?Sized>(rows: usize, cols: usize, gain: f32, rng: &mut R) -> Vec<f32> {
    let (tall, narrow) = if rows < cols { (cols, rows) } else { (rows, cols) };
    // `q[j]` is column j of the tall matrix.
    let mut q: Vec<Vec<f64>> = (0..narrow).map(|_| (0..tall).map(|_| rng.sample::<f64, _>(StandardNormal)).collect()).collect();
    for j in 0..narrow {
        for i in 0..j {
            let (done, rest) = q.split_at_mut(j);
            let proj: f64 = done[i].iter().zip(&rest[0]).map(|(a, b)| a * b).sum();
            for (x, e) in rest[0].iter_mut().zip(&done[i]) {
                *x -= proj * e;
            }
        }
        let norm = q[j].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 0.0 {
            for x in &mut q[j] {
                *x /= norm;
            }
        }
    }
    let mut w = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            // Tall case: W = Q (rows x cols); wide case: W = Q^T.
            let v = if rows < cols { q[r][c] } else { q[c][r] };
            w[r * cols + c] = (f64::from(gain) * v) as f32;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The forward pass in f64 from the same parameters, written from the layer equations.
    fn reference_forward(sizes: &[usize], act: Activation, params: &[f64], x: &[f64], batch: usize) -> Vec<f64> {
        let mut h = x.to_vec();
        let mut offset = 0;
        for l in 0..sizes.len() - 1 {
            let (n_in, n_out) = (sizes[l], sizes[l + 1]);
            let w = &params[offset..offset + n_in * n_out];
            let b = &params[offset + n_in * n_out..offset + n_in * n_out + n_out];
            offset += n_in * n_out + n_out;
            let mut next = vec![0.0; batch * n_out];
            for r in 0..batch {
                for j in 0..n_out {
                    let z: f64 = b[j] + (0..n_in).map(|i| w[j * n_in + i] * h[r * n_in + i]).sum::<f64>();
                    next[r * n_out + j] = if l + 2 == sizes.len() {
                        z
                    } else {
                        match act {
                            Activation::Tanh => z.tanh(),
                            Activation::Relu => z.max(0.0),
                        }
                    };
                }
            }
            h = next;
        }
        h
    }

    fn random_vec(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
        (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect()
    }

    #[test]
    fn forward_matches_the_f64_reference_and_forward_one() {
        for act in [Activation::Tanh, Activation::Relu] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let sizes = [7, 13, 9, 4];
            let mut net = Mlp::new(&sizes, act).unwrap();
            net.init_default(&mut rng);
            let batch = 6;
            let x = random_vec(&mut rng, batch * 7);
            let mut tape = Tape::new();
            let y = net.forward(&x, batch, &mut tape).unwrap().to_vec();
            let params: Vec<f64> = net.params().iter().map(|&p| f64::from(p)).collect();
            let xs: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
            let reference = reference_forward(&sizes, act, &params, &xs, batch);
            let mut scratch = vec![0.0; net.scratch_len()];
            let mut out = vec![0.0; 4];
            for r in 0..batch {
                net.forward_one(&x[r * 7..(r + 1) * 7], &mut out, &mut scratch).unwrap();
                for j in 0..4 {
                    assert!((f64::from(y[r * 4 + j]) - reference[r * 4 + j]).abs() < 1e-5);
                    assert!((out[j] - y[r * 4 + j]).abs() < 1e-5);
                }
            }
        }
    }

    /// Parameter and input gradients of `L = sum(Y * G)` against central differences of the f64
    /// reference forward pass.
    #[test]
    fn backward_matches_finite_differences() {
        for act in [Activation::Tanh, Activation::Relu] {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let sizes = [5, 8, 6, 3];
            let mut net = Mlp::new(&sizes, act).unwrap();
            net.init_default(&mut rng);
            let batch = 4;
            let x = random_vec(&mut rng, batch * 5);
            let g_out = random_vec(&mut rng, batch * 3);
            let mut tape = Tape::new();
            net.forward(&x, batch, &mut tape).unwrap();
            // Accumulation: start from ones, so the test sees `+=`.
            let mut grads = vec![1.0; net.n_params()];
            let mut grad_x = vec![0.0; batch * 5];
            net.backward(&mut tape, &g_out, &mut grads, Some(&mut grad_x)).unwrap();
            let params: Vec<f64> = net.params().iter().map(|&p| f64::from(p)).collect();
            let xs: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
            let loss = |p: &[f64], x: &[f64]| -> f64 {
                reference_forward(&sizes, act, p, x, batch).iter().zip(&g_out).map(|(y, g)| y * f64::from(*g)).sum()
            };
            let h = 1e-6;
            for k in 0..params.len() {
                let (mut plus, mut minus) = (params.clone(), params.clone());
                plus[k] += h;
                minus[k] -= h;
                let fd = (loss(&plus, &xs) - loss(&minus, &xs)) / (2.0 * h);
                let got = f64::from(grads[k]) - 1.0;
                assert!((got - fd).abs() < 1e-4 * (1.0 + fd.abs()), "{act:?} param {k}: {got} vs {fd}");
            }
            for k in 0..xs.len() {
                let (mut plus, mut minus) = (xs.clone(), xs.clone());
                plus[k] += h;
                minus[k] -= h;
                let fd = (loss(&params, &plus) - loss(&params, &minus)) / (2.0 * h);
                let got = f64::from(grad_x[k]);
                assert!((got - fd).abs() < 1e-5 * (1.0 + fd.abs()), "{act:?} input {k}: {got} vs {fd}");
            }
        }
    }

    #[test]
    fn orthogonal_init_has_orthonormal_rows_or_columns() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let sizes = [5, 8, 8, 3];
        let mut net = Mlp::new(&sizes, Activation::Tanh).unwrap();
        let gain_hidden = 2f32.sqrt();
        net.init_orthogonal(gain_hidden, 0.01, &mut rng);
        for l in 0..3 {
            let (n_in, n_out) = (sizes[l], sizes[l + 1]);
            let gain = if l == 2 { 0.01 } else { gain_hidden };
            let (w, b) = net.layer(l);
            assert!(b.iter().all(|&v| v == 0.0));
            let g2 = f64::from(gain) * f64::from(gain);
            // Rows orthonormal when out <= in (W W^T), else columns (W^T W).
            let (n, m, at) = if n_out <= n_in {
                (n_out, n_in, Box::new(|i: usize, k: usize| w[i * n_in + k]) as Box<dyn Fn(usize, usize) -> f32>)
            } else {
                (n_in, n_out, Box::new(|i: usize, k: usize| w[k * n_in + i]) as Box<dyn Fn(usize, usize) -> f32>)
            };
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..m).map(|k| f64::from(at(i, k)) * f64::from(at(j, k))).sum();
                    let expected = if i == j { g2 } else { 0.0 };
                    assert!((s - expected).abs() < 1e-5 * g2.max(1.0), "layer {l} ({i},{j}): {s}");
                }
            }
        }
    }

    #[test]
    fn default_init_is_bounded_by_one_over_sqrt_fan_in() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut net = Mlp::new(&[16, 4], Activation::Relu).unwrap();
        net.init_default(&mut rng);
        assert!(net.params().iter().all(|p| p.abs() <= 0.25));
        assert!(net.params().iter().any(|p| p.abs() > 0.2));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert!(matches!(Mlp::new(&[3], Activation::Tanh), Err(Error::InvalidSizes { .. })));
        assert!(matches!(Mlp::new(&[3, 0, 2], Activation::Tanh), Err(Error::InvalidSizes { .. })));
        let net = Mlp::new(&[3, 4, 2], Activation::Tanh).unwrap();
        let mut tape = Tape::new();
        let err = net.forward(&[0.0; 5], 2, &mut tape).unwrap_err();
        assert_eq!(err.to_string(), "input batch has 5 elements, expected 6");
        let mut grads = vec![0.0; net.n_params()];
        assert!(matches!(net.backward(&mut tape, &[0.0; 4], &mut grads, None), Err(Error::EmptyTape { .. })));
        net.forward(&[0.0; 6], 2, &mut tape).unwrap();
        assert!(net.backward(&mut tape, &[0.0; 3], &mut grads, None).is_err());
        assert!(net.forward_one(&[0.0; 3], &mut [0.0; 2], &mut [0.0; 1]).is_err());
    }
}
