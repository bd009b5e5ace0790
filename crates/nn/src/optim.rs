//! Adam and RMSprop with PyTorch's update rules, and global gradient-norm clipping.
//!
//! Hyper-parameters are f64 (PyTorch keeps them as Python floats) and the per-element updates
//! run in f32, as `torch.optim`'s single-tensor CPU path does.

use serde::{Deserialize, Serialize};

use crate::checkpoint::Checkpoint;
use crate::error::{Error, Result, check_len};

/// Adam's hyper-parameters (Kingma and Ba), with `torch.optim.Adam`'s meaning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// Decay of the first-moment estimate (PyTorch 0.9).
    pub beta1: f64,
    /// Decay of the second-moment estimate (PyTorch 0.999).
    pub beta2: f64,
    /// Added to the bias-corrected root of the second moment (PyTorch 1e-8; PPO uses 1e-5).
    pub eps: f64,
}

impl AdamConfig {
    /// PyTorch's defaults (betas 0.9, 0.999, eps 1e-8) with learning rate `lr`.
    #[must_use]
    pub fn torch(lr: f64) -> Self {
        AdamConfig { lr, beta1: 0.9, beta2: 0.999, eps: 1e-8 }
    }

    fn check(&self) -> Result<()> {
        check_finite_nonneg("lr", self.lr)?;
        check_unit("beta1", self.beta1)?;
        check_unit("beta2", self.beta2)?;
        check_finite_nonneg("eps", self.eps)
    }
}

/// The Adam optimizer over one flat parameter vector.
///
/// With g the gradient and t the step count (from 1):
/// `m = m + (1 - b1) (g - m)`, `v = b2 v + (1 - b2) g^2`,
/// `p -= (lr / (1 - b1^t)) m / (sqrt(v) / sqrt(1 - b2^t) + eps)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    config: AdamConfig,
    n_steps: u64,
    exp_avg: Vec<f32>,
    exp_avg_sq: Vec<f32>,
}

impl Adam {
    /// An optimizer for `n_params` parameters with zero moments.
    pub fn new(config: AdamConfig, n_params: usize) -> Result<Self> {
        config.check()?;
        Ok(Adam { config, n_steps: 0, exp_avg: vec![0.0; n_params], exp_avg_sq: vec![0.0; n_params] })
    }

    /// The hyper-parameters.
    #[must_use]
    pub fn config(&self) -> &AdamConfig {
        &self.config
    }

    /// The current learning rate.
    #[must_use]
    pub fn lr(&self) -> f64 {
        self.config.lr
    }

    /// Sets the learning rate (for annealing).
    pub fn set_lr(&mut self, lr: f64) -> Result<()> {
        check_finite_nonneg("lr", lr)?;
        self.config.lr = lr;
        Ok(())
    }

    /// Steps taken so far.
    #[must_use]
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    /// One update of `params` from `grads`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) -> Result<()> {
        check_len("parameters", self.exp_avg.len(), params.len())?;
        check_len("gradients", self.exp_avg.len(), grads.len())?;
        self.n_steps += 1;
        let AdamConfig { lr, beta1, beta2, eps } = self.config;
        let t = self.n_steps as f64;
        let bias_correction1 = 1.0 - beta1.powf(t);
        let bias_correction2 = 1.0 - beta2.powf(t);
        let step_size = (lr / bias_correction1) as f32;
        let bias_correction2_sqrt = bias_correction2.sqrt() as f32;
        let (one_minus_b1, b2, one_minus_b2, eps) = ((1.0 - beta1) as f32, beta2 as f32, (1.0 - beta2) as f32, eps as f32);
        for (((p, g), m), v) in params.iter_mut().zip(grads).zip(&mut self.exp_avg).zip(&mut self.exp_avg_sq) {
            *m += one_minus_b1 * (g - *m);
            *v = *v * b2 + one_minus_b2 * g * g;
            let denom = v.sqrt() / bias_correction2_sqrt + eps;
            *p -= step_size * (*m / denom);
        }
        Ok(())
    }

    /// Stores the moments as `{prefix}.exp_avg` and `{prefix}.exp_avg_sq`, and the step count and
    /// hyper-parameters as metadata `{prefix}.n_steps` and `{prefix}.config`.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> Result<()> {
        let n = self.exp_avg.len();
        checkpoint.insert_tensor(&format!("{prefix}.exp_avg"), &[n], &self.exp_avg)?;
        checkpoint.insert_tensor(&format!("{prefix}.exp_avg_sq"), &[n], &self.exp_avg_sq)?;
        checkpoint.set_metadata(&format!("{prefix}.n_steps"), &self.n_steps.to_string());
        checkpoint.set_metadata_json(&format!("{prefix}.config"), &self.config)
    }

    /// Restores what [`Adam::save_into`] stored, checking shapes first.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> Result<()> {
        let n = self.exp_avg.len();
        let exp_avg = checkpoint.tensor(&format!("{prefix}.exp_avg"), &[n])?.to_vec();
        let exp_avg_sq = checkpoint.tensor(&format!("{prefix}.exp_avg_sq"), &[n])?.to_vec();
        let n_steps = checkpoint.metadata_parse::<u64>(&format!("{prefix}.n_steps"))?;
        let config: AdamConfig = checkpoint.metadata_json(&format!("{prefix}.config"))?;
        config.check()?;
        *self = Adam { config, n_steps, exp_avg, exp_avg_sq };
        Ok(())
    }
}

/// RMSprop's hyper-parameters, with `torch.optim.RMSprop`'s meaning (no momentum, not centered).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RmsPropConfig {
    /// Learning rate.
    pub lr: f64,
    /// Decay of the squared-gradient average (PyTorch and SB3's A2C: 0.99).
    pub alpha: f64,
    /// Added to the root of the average (PyTorch 1e-8; SB3's A2C uses 1e-5).
    pub eps: f64,
}

impl RmsPropConfig {
    /// SB3's A2C setting: alpha 0.99, eps 1e-5, learning rate `lr`.
    #[must_use]
    pub fn sb3_a2c(lr: f64) -> Self {
        RmsPropConfig { lr, alpha: 0.99, eps: 1e-5 }
    }

    fn check(&self) -> Result<()> {
        check_finite_nonneg("lr", self.lr)?;
        check_unit("alpha", self.alpha)?;
        check_finite_nonneg("eps", self.eps)
    }
}

/// RMSprop over one flat parameter vector: `v = a v + (1 - a) g^2`, `p -= lr g / (sqrt(v) + eps)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RmsProp {
    config: RmsPropConfig,
    n_steps: u64,
    square_avg: Vec<f32>,
}

impl RmsProp {
    /// An optimizer for `n_params` parameters with a zero average.
    pub fn new(config: RmsPropConfig, n_params: usize) -> Result<Self> {
        config.check()?;
        Ok(RmsProp { config, n_steps: 0, square_avg: vec![0.0; n_params] })
    }

    /// The hyper-parameters.
    #[must_use]
    pub fn config(&self) -> &RmsPropConfig {
        &self.config
    }

    /// The current learning rate.
    #[must_use]
    pub fn lr(&self) -> f64 {
        self.config.lr
    }

    /// Sets the learning rate (for annealing).
    pub fn set_lr(&mut self, lr: f64) -> Result<()> {
        check_finite_nonneg("lr", lr)?;
        self.config.lr = lr;
        Ok(())
    }

    /// Steps taken so far.
    #[must_use]
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    /// One update of `params` from `grads`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) -> Result<()> {
        check_len("parameters", self.square_avg.len(), params.len())?;
        check_len("gradients", self.square_avg.len(), grads.len())?;
        self.n_steps += 1;
        let (lr, alpha, one_minus_alpha, eps) =
            (self.config.lr as f32, self.config.alpha as f32, (1.0 - self.config.alpha) as f32, self.config.eps as f32);
        for ((p, g), v) in params.iter_mut().zip(grads).zip(&mut self.square_avg) {
            *v = *v * alpha + one_minus_alpha * g * g;
            let avg = v.sqrt() + eps;
            *p -= lr * (g / avg);
        }
        Ok(())
    }

    /// Stores the average as `{prefix}.square_avg` and the step count and hyper-parameters as
    /// metadata `{prefix}.n_steps` and `{prefix}.config`.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> Result<()> {
        checkpoint.insert_tensor(&format!("{prefix}.square_avg"), &[self.square_avg.len()], &self.square_avg)?;
        checkpoint.set_metadata(&format!("{prefix}.n_steps"), &self.n_steps.to_string());
        checkpoint.set_metadata_json(&format!("{prefix}.config"), &self.config)
    }

    /// Restores what [`RmsProp::save_into`] stored, checking shapes first.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> Result<()> {
        let square_avg = checkpoint.tensor(&format!("{prefix}.square_avg"), &[self.square_avg.len()])?.to_vec();
        let n_steps = checkpoint.metadata_parse::<u64>(&format!("{prefix}.n_steps"))?;
        let config: RmsPropConfig = checkpoint.metadata_json(&format!("{prefix}.config"))?;
        config.check()?;
        *self = RmsProp { config, n_steps, square_avg };
        Ok(())
    }
}

/// Scales `grads` so their global L2 norm is at most `max_norm`; returns the norm before
/// clipping, as `torch.nn.utils.clip_grad_norm_` (which scales by `max_norm / (norm + 1e-6)`).
pub fn clip_grad_norm(grads: &mut [f32], max_norm: f32) -> f32 {
    clip_grad_norm_multi(&mut [grads], max_norm)
}

/// [`clip_grad_norm`] over several gradient slices that share one global norm.
pub fn clip_grad_norm_multi(grads: &mut [&mut [f32]], max_norm: f32) -> f32 {
    let sum_sq: f64 = grads.iter().flat_map(|g| g.iter()).map(|&x| f64::from(x) * f64::from(x)).sum();
    let norm = sum_sq.sqrt() as f32;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for g in grads.iter_mut() {
            for x in g.iter_mut() {
                *x *= coef;
            }
        }
    }
    norm
}

fn check_finite_nonneg(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidHyperParameter { name, value, reason: "must be finite and at least 0" })
    }
}

fn check_unit(name: &'static str, value: f64) -> Result<()> {
    if (0.0..1.0).contains(&value) {
        Ok(())
    } else {
        Err(Error::InvalidHyperParameter { name, value, reason: "must lie in [0, 1)" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adam_first_step_is_lr_times_sign() {
        // Step 1: m_hat = g and v_hat = g^2, so p -= lr g / (|g| + eps).
        let mut adam = Adam::new(AdamConfig::torch(0.1), 2).unwrap();
        let mut p = [1.0f32, -2.0];
        adam.step(&mut p, &[0.5, -0.1]).unwrap();
        let expected = [1.0 - 0.1 * 0.5 / (0.5 + 1e-8), -2.0 + 0.1 * 0.1 / (0.1 + 1e-8)];
        for (got, want) in p.iter().zip(expected) {
            assert!((f64::from(*got) - want).abs() <= 1e-5 * want.abs(), "{got} vs {want}");
        }
    }

    #[test]
    fn adam_two_steps_match_the_textbook_equations() {
        let config = AdamConfig { lr: 0.01, beta1: 0.8, beta2: 0.9, eps: 1e-5 };
        let mut adam = Adam::new(config, 3).unwrap();
        let mut p = [0.3f32, -0.7, 1.5];
        let steps = [[0.2f32, -0.4, 0.05], [-0.1, 0.3, 0.6]];
        // Written from Kingma and Ba's Algorithm 1 in f64: m_hat = m / (1 - b1^t), v_hat likewise.
        let (mut m, mut v, mut q) = ([0.0f64; 3], [0.0f64; 3], [0.3f64, -0.7, 1.5]);
        for (t, g) in steps.iter().enumerate() {
            adam.step(&mut p, g).unwrap();
            let t = (t + 1) as f64;
            for i in 0..3 {
                let g = f64::from(g[i]);
                m[i] = 0.8 * m[i] + 0.2 * g;
                v[i] = 0.9 * v[i] + 0.1 * g * g;
                let m_hat = m[i] / (1.0 - 0.8f64.powf(t));
                let v_hat = v[i] / (1.0 - 0.9f64.powf(t));
                q[i] -= 0.01 * m_hat / (v_hat.sqrt() + 1e-5);
            }
        }
        for (got, want) in p.iter().zip(q) {
            assert!((f64::from(*got) - want).abs() <= 1e-5 * want.abs(), "{got} vs {want}");
        }
        assert_eq!(adam.n_steps(), 2);
    }

    #[test]
    fn rmsprop_step_matches_hand_computation() {
        // v = 0.01 g^2 = 0.0025; p = 1 - 0.01 * 0.5 / (0.05 + 1e-5) = 0.900019996...
        let mut opt = RmsProp::new(RmsPropConfig::sb3_a2c(0.01), 1).unwrap();
        let mut p = [1.0f32];
        opt.step(&mut p, &[0.5]).unwrap();
        let want = 1.0 - 0.01 * 0.5 / (0.05 + 1e-5);
        assert!((f64::from(p[0]) - want).abs() <= 1e-6, "{} vs {want}", p[0]);
        // Step 2 with g = -0.2: v = 0.99 * 0.0025 + 0.01 * 0.04 = 0.002875.
        opt.step(&mut p, &[-0.2]).unwrap();
        let want = want + 0.01 * 0.2 / (0.002875f64.sqrt() + 1e-5);
        assert!((f64::from(p[0]) - want).abs() <= 1e-6, "{} vs {want}", p[0]);
    }

    #[test]
    fn clip_grad_norm_scales_to_max_norm_and_returns_the_old_norm() {
        let mut g = [3.0f32, 4.0];
        let norm = clip_grad_norm(&mut g, 1.0);
        assert!((norm - 5.0).abs() < 1e-6);
        assert!((g[0] - 0.6).abs() < 1e-6 && (g[1] - 0.8).abs() < 1e-6);
        let mut small = [0.1f32, 0.0];
        assert!((clip_grad_norm(&mut small, 1.0) - 0.1).abs() < 1e-7);
        assert_eq!(small, [0.1, 0.0]);
        let (mut a, mut b) = ([2.0f32], [0.0f32, 2.0]);
        let norm = clip_grad_norm_multi(&mut [&mut a, &mut b], 2f32.sqrt());
        assert!((norm - 8f32.sqrt()).abs() < 1e-6);
        assert!((a[0] - 1.0).abs() < 1e-5 && (b[1] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn invalid_settings_are_errors() {
        assert!(Adam::new(AdamConfig { beta1: 1.0, ..AdamConfig::torch(1e-3) }, 1).is_err());
        assert!(RmsProp::new(RmsPropConfig { lr: -1.0, alpha: 0.99, eps: 1e-5 }, 1).is_err());
        let mut adam = Adam::new(AdamConfig::torch(1e-3), 2).unwrap();
        assert!(adam.step(&mut [0.0; 3], &[0.0; 3]).is_err());
        assert!(adam.set_lr(f64::NAN).is_err());
    }
}
