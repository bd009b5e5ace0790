//! Speed of the hand-written MLP against candle 0.11 (single-threaded) at reinforcement-learning
//! sizes: `mlp/forward_one` (allocation-free plain loops) against `mlp/forward_batch-1` (the
//! sgemm path at batch 1) decides what [`gomdp_nn::Mlp::forward_one`] uses, and
//! `mlp/train_step` (forward, backward, Adam) is compared with the same step in candle.
//!
//! Run with `cargo bench -p gomdp-nn --bench mlp`; candle is pinned to one thread by
//! `RAYON_NUM_THREADS=1`, which this bench sets before candle starts.

use candle_core::{DType, Device, Tensor, Var};
use criterion::{Criterion, criterion_group, criterion_main};
use gomdp_nn::{Activation, Adam, AdamConfig, Mlp, Tape};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// (label, sizes): a CartPole policy and a GenWurtzReact-v2 policy, both 2x64 tanh.
const SHAPES: [(&str, [usize; 4]); 2] = [("4-64x64-2-tanh", [4, 64, 64, 2]), ("210-64x64-6-tanh", [210, 64, 64, 6])];

fn network(sizes: &[usize]) -> Mlp {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut net = Mlp::new(sizes, Activation::Tanh).expect("valid sizes");
    net.init_orthogonal(2f32.sqrt(), 0.01, &mut rng);
    net
}

fn inputs(n: usize) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect()
}

fn bench_forward(c: &mut Criterion) {
    let mut group = c.benchmark_group("mlp");
    for (label, sizes) in SHAPES {
        let net = network(&sizes);
        let x = inputs(sizes[0]);
        let mut out = vec![0.0; net.n_outputs()];
        let mut scratch = vec![0.0; net.scratch_len()];
        group.bench_function(format!("forward_one/{label}"), |b| {
            b.iter(|| {
                net.forward_one(std::hint::black_box(&x), &mut out, &mut scratch).expect("sizes match");
                out[0]
            })
        });
        let mut tape = Tape::new();
        group.bench_function(format!("forward_batch-1/{label}"), |b| {
            b.iter(|| net.forward(std::hint::black_box(&x), 1, &mut tape).expect("sizes match")[0])
        });
        let candle_net = CandleMlp::new(&net);
        let xt = Tensor::from_slice(&x, (1, sizes[0]), &Device::Cpu).expect("tensor");
        group.bench_function(format!("candle_forward_one/{label}"), |b| {
            b.iter(|| candle_net.forward(std::hint::black_box(&xt)).expect("forward"))
        });
    }
    group.finish();
}

fn bench_train_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("mlp");
    let batch = 128;
    for (label, sizes) in SHAPES {
        let mut net = network(&sizes);
        let x = inputs(batch * sizes[0]);
        let target = inputs(batch * net.n_outputs());
        let mut adam = Adam::new(AdamConfig { eps: 1e-5, ..AdamConfig::torch(3e-4) }, net.n_params()).expect("config");
        let mut tape = Tape::new();
        let mut grads = vec![0.0; net.n_params()];
        let mut grad_out = vec![0.0; batch * net.n_outputs()];
        group.bench_function(format!("train_step/batch-{batch}/{label}"), |b| {
            b.iter(|| {
                let y = net.forward(&x, batch, &mut tape).expect("sizes match");
                for ((g, y), t) in grad_out.iter_mut().zip(y).zip(&target) {
                    *g = 2.0 * (y - t) / batch as f32;
                }
                grads.fill(0.0);
                net.backward(&mut tape, &grad_out, &mut grads, None).expect("sizes match");
                adam.step(net.params_mut(), &grads).expect("sizes match");
            })
        });
        let candle_net = CandleMlp::new(&net);
        let xt = Tensor::from_slice(&x, (batch, sizes[0]), &Device::Cpu).expect("tensor");
        let tt = Tensor::from_slice(&target, (batch, net.n_outputs()), &Device::Cpu).expect("tensor");
        group.bench_function(format!("candle_train_step/batch-{batch}/{label}"), |b| {
            b.iter(|| candle_net.train_step(&xt, &tt, 3e-4).expect("step"))
        });
    }
    group.finish();
}

/// The same network as candle `Var`s, trained by plain gradient descent (candle-core has no
/// optimizers; the update is a small share of the step).
struct CandleMlp {
    layers: Vec<(Var, Var)>,
}

impl CandleMlp {
    fn new(net: &Mlp) -> Self {
        let sizes = net.sizes();
        let layers = (0..net.n_layers())
            .map(|l| {
                let (w, b) = net.layer(l);
                let w = Tensor::from_slice(w, (sizes[l + 1], sizes[l]), &Device::Cpu).expect("tensor");
                let b = Tensor::from_slice(b, sizes[l + 1], &Device::Cpu).expect("tensor");
                (Var::from_tensor(&w).expect("var"), Var::from_tensor(&b).expect("var"))
            })
            .collect();
        CandleMlp { layers }
    }

    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let mut h = x.clone();
        for (l, (w, b)) in self.layers.iter().enumerate() {
            h = h.matmul(&w.as_tensor().t()?)?.broadcast_add(b.as_tensor())?;
            if l + 1 < self.layers.len() {
                h = h.tanh()?;
            }
        }
        Ok(h)
    }

    fn train_step(&self, x: &Tensor, target: &Tensor, lr: f64) -> candle_core::Result<()> {
        let diff = (self.forward(x)? - target)?;
        let loss = (diff.sqr()?.sum_all()? / x.dim(0)? as f64)?;
        let grads = loss.backward()?;
        for (w, b) in &self.layers {
            for v in [w, b] {
                let g = grads.get(v.as_tensor()).expect("gradient");
                v.set(&(v.as_tensor() - (g * lr)?)?.to_dtype(DType::F32)?)?;
            }
        }
        Ok(())
    }
}

fn single_threaded() -> Criterion {
    // SAFETY: set_var is unsound only while another thread reads the environment; criterion
    // builds its config before any bench (and so before candle's thread pool) runs.
    #[allow(unsafe_code)]
    unsafe {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
    Criterion::default()
}

criterion_group! {
    name = benches;
    config = single_threaded();
    targets = bench_forward, bench_train_step
}
criterion_main!(benches);
