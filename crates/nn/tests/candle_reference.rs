//! The hand-written backprop of `Mlp` against candle 0.11's autodiff on random inputs, for both
//! activations: the same parameters, the same loss `L = sum(Y * G)`, gradients equal to 1e-5
//! relative (candle runs single-threaded here, one matrix product at a time).

use candle_core::{Device, Tensor, Var};
use gomdp_nn::{Activation, Mlp, Tape};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn check(sizes: &[usize], activation: Activation, batch: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut net = Mlp::new(sizes, activation).unwrap();
    net.init_default(&mut rng);
    let n_in = sizes[0];
    let n_out = *sizes.last().unwrap();
    let x: Vec<f32> = (0..batch * n_in).map(|_| rng.random_range(-2.0f32..2.0)).collect();
    let g: Vec<f32> = (0..batch * n_out).map(|_| rng.random_range(-1.0f32..1.0)).collect();

    let mut tape = Tape::new();
    let y = net.forward(&x, batch, &mut tape).unwrap().to_vec();
    let mut grads = vec![0.0; net.n_params()];
    let mut grad_x = vec![0.0; batch * n_in];
    net.backward(&mut tape, &g, &mut grads, Some(&mut grad_x)).unwrap();

    let dev = Device::Cpu;
    let xv = Var::from_tensor(&Tensor::from_slice(&x, (batch, n_in), &dev).unwrap()).unwrap();
    let mut vars = Vec::new();
    let mut h = xv.as_tensor().clone();
    for l in 0..net.n_layers() {
        let (w, b) = net.layer(l);
        let w = Var::from_tensor(&Tensor::from_slice(w, (sizes[l + 1], sizes[l]), &dev).unwrap()).unwrap();
        let b = Var::from_tensor(&Tensor::from_slice(b, sizes[l + 1], &dev).unwrap()).unwrap();
        h = h.matmul(&w.as_tensor().t().unwrap()).unwrap().broadcast_add(b.as_tensor()).unwrap();
        if l + 1 < net.n_layers() {
            h = match activation {
                Activation::Tanh => h.tanh().unwrap(),
                Activation::Relu => h.relu().unwrap(),
            };
        }
        vars.push((w, b));
    }
    let gt = Tensor::from_slice(&g, (batch, n_out), &dev).unwrap();
    let loss = (&h * &gt).unwrap().sum_all().unwrap();
    let store = loss.backward().unwrap();

    let close = |what: &str, ours: &[f32], theirs: &[f32]| {
        assert_eq!(ours.len(), theirs.len());
        let scale = theirs.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-3);
        for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
            assert!((a - b).abs() <= 1e-5 * scale.max(b.abs()), "{activation:?} {sizes:?} {what}[{k}]: ours {a}, candle {b}");
        }
    };
    close("output", &y, &h.flatten_all().unwrap().to_vec1::<f32>().unwrap());
    let mut offset = 0;
    for (l, (w, b)) in vars.iter().enumerate() {
        let n_w = sizes[l] * sizes[l + 1];
        let gw = store.get(w.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let gb = store.get(b.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        close(&format!("layer {l} weight grad"), &grads[offset..offset + n_w], &gw);
        close(&format!("layer {l} bias grad"), &grads[offset + n_w..offset + n_w + sizes[l + 1]], &gb);
        offset += n_w + sizes[l + 1];
    }
    let gx = store.get(xv.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
    close("input grad", &grad_x, &gx);
}

#[test]
fn gradients_equal_candle_autodiff() {
    // SAFETY: this integration test binary runs this one test; no other thread reads the
    // environment when it is set, and candle reads it when its first matrix product starts.
    #[allow(unsafe_code)]
    unsafe {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
    for (i, activation) in [Activation::Tanh, Activation::Relu].into_iter().enumerate() {
        check(&[4, 64, 64, 2], activation, 128, 10 + i as u64);
        check(&[210, 64, 64, 6], activation, 33, 20 + i as u64);
        check(&[3, 7, 1], activation, 1, 30 + i as u64);
    }
}
