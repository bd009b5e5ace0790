//! Brief overview
//!
//! `gomdp-nn` holds the small f32 neural networks the deep RL agents share, with hand-written
//! backprop (a framework costs more than the arithmetic at these sizes):
//!
//! - [`Mlp`]: a fully connected network with all parameters in one flat vector; a batched
//!   [`Mlp::forward`] that records a [`Tape`], [`Mlp::backward`] that accumulates parameter
//!   gradients (and, optionally, input gradients for actor-critic chains), an allocation-free
//!   [`Mlp::forward_one`] for inference, orthogonal and PyTorch-default initialisation;
//! - [`Adam`] and [`RmsProp`] with PyTorch's update rules and settable learning rates;
//! - [`clip_grad_norm`], the global L2 gradient clipping of `torch.nn.utils.clip_grad_norm_`;
//! - [`Checkpoint`]: named f32 tensors and metadata in a `.safetensors` file;
//! - numerically stable softmax, categorical and Gaussian log-probabilities and entropies.
//!
//! ```
//! use gomdp_nn::{Activation, Adam, AdamConfig, Mlp, Tape};
//! use rand::SeedableRng;
//!
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
//! let mut net = Mlp::new(&[2, 16, 1], Activation::Tanh).unwrap();
//! net.init_orthogonal(2f32.sqrt(), 1.0, &mut rng);
//! let mut adam = Adam::new(AdamConfig::torch(1e-2), net.n_params()).unwrap();
//! let (x, target) = ([0.5f32, -1.0, 1.0, 0.25], [1.0f32, -1.0]);
//! let mut tape = Tape::new();
//! let loss_at = |net: &Mlp, tape: &mut Tape| -> f32 {
//!     let y = net.forward(&x, 2, tape).unwrap();
//!     y.iter().zip(&target).map(|(y, t)| (y - t) * (y - t)).sum()
//! };
//! let first = loss_at(&net, &mut tape);
//! for _ in 0..100 {
//!     let y = net.forward(&x, 2, &mut tape).unwrap().to_vec();
//!     let grad_out: Vec<f32> = y.iter().zip(&target).map(|(y, t)| 2.0 * (y - t)).collect();
//!     let mut grads = vec![0.0; net.n_params()];
//!     net.backward(&mut tape, &grad_out, &mut grads, None).unwrap();
//!     adam.step(net.params_mut(), &grads).unwrap();
//! }
//! assert!(loss_at(&net, &mut tape) < 0.01 * first);
//! ```
#![deny(missing_docs)]

mod checkpoint;
mod dist;
mod error;
mod gemm;
mod mlp;
mod optim;

pub use checkpoint::Checkpoint;
pub use dist::{
    categorical_entropy, categorical_entropy_grad, categorical_log_prob, categorical_log_prob_grad, gaussian_entropy,
    gaussian_log_prob, gaussian_log_prob_grad, log_softmax, log_softmax_rows, softmax, softmax_rows,
};
pub use error::{Error, Result};
pub use mlp::{Activation, Mlp, Tape};
pub use optim::{Adam, AdamConfig, RmsProp, RmsPropConfig, clip_grad_norm, clip_grad_norm_multi};
