//! Running observation and reward normalisation, as SB3's `VecNormalize` and CleanRL's
//! `NormalizeObservation`/`NormalizeReward` wrappers: statistics by the parallel (Chan et al.)
//! update, normalised values clipped to a band (10 by default).

use gomdp_nn::{Checkpoint, Result as NnResult};

/// Running mean and (population) variance of a vector quantity, SB3's `RunningMeanStd`.
///
/// The count starts at `1e-4` (an epsilon prior with mean 0 and variance 1), as SB3 and
/// Gymnasium do.
#[derive(Debug, Clone, PartialEq)]
pub struct RunningMeanStd {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
}

impl RunningMeanStd {
    /// Statistics of a `dim`-vector with mean 0, variance 1 and count 1e-4.
    #[must_use]
    pub fn new(dim: usize) -> Self {
        RunningMeanStd { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4 }
    }

    /// The running mean.
    #[must_use]
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The running variance.
    #[must_use]
    pub fn var(&self) -> &[f64] {
        &self.var
    }

    /// Folds in a batch of `rows` vectors (`rows x dim` row-major).
    pub fn update(&mut self, batch: &[f32], rows: usize) {
        let dim = self.mean.len();
        if rows == 0 || dim == 0 {
            return;
        }
        let n = rows as f64;
        for j in 0..dim {
            let column = (0..rows).map(|r| f64::from(batch[r * dim + j]));
            let batch_mean = column.clone().sum::<f64>() / n;
            let batch_var = column.map(|x| (x - batch_mean) * (x - batch_mean)).sum::<f64>() / n;
            let delta = batch_mean - self.mean[j];
            let total = self.count + n;
            let m2 = self.var[j] * self.count + batch_var * n + delta * delta * self.count * n / total;
            self.mean[j] += delta * n / total;
            self.var[j] = m2 / total;
        }
        self.count += n;
    }

    /// Writes `clip((x - mean) / sqrt(var + 1e-8), -clip, clip)` for each row of `x` into `out`.
    pub fn normalize(&self, x: &[f32], out: &mut [f32], clip: f32) {
        let dim = self.mean.len().max(1);
        for (row_in, row_out) in x.chunks_exact(dim).zip(out.chunks_exact_mut(dim)) {
            for j in 0..row_in.len() {
                let z = (f64::from(row_in[j]) - self.mean[j]) / (self.var[j] + 1e-8).sqrt();
                row_out[j] = (z as f32).clamp(-clip, clip);
            }
        }
    }

    /// Stores the statistics as tensors `{prefix}.mean`, `{prefix}.var` and metadata `{prefix}.count`.
    ///
    /// Each f64 is stored as the bit patterns of its high and low halves in two f32 tensors, so a
    /// resumed run continues from bit-identical numbers.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> NnResult<()> {
        for (name, values) in [("mean", &self.mean), ("var", &self.var)] {
            let (hi, lo) = split_f64(values);
            checkpoint.insert_tensor(&format!("{prefix}.{name}"), &[values.len()], &hi)?;
            checkpoint.insert_tensor(&format!("{prefix}.{name}_low_bits"), &[values.len()], &lo)?;
        }
        checkpoint.set_metadata(&format!("{prefix}.count"), &format!("{:?}", self.count));
        Ok(())
    }

    /// Restores what [`RunningMeanStd::save_into`] stored.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> NnResult<()> {
        let dim = self.mean.len();
        let join = |name: &str| -> NnResult<Vec<f64>> {
            let hi = checkpoint.tensor(&format!("{prefix}.{name}"), &[dim])?;
            let lo = checkpoint.tensor(&format!("{prefix}.{name}_low_bits"), &[dim])?;
            Ok(join_f64(hi, lo))
        };
        let mean = join("mean")?;
        let var = join("var")?;
        let count = checkpoint.metadata_parse::<f64>(&format!("{prefix}.count"))?;
        *self = RunningMeanStd { mean, var, count };
        Ok(())
    }
}

/// Stores each f64 exactly as two f32 bit patterns: its high and low 32 bits.
fn split_f64(values: &[f64]) -> (Vec<f32>, Vec<f32>) {
    values
        .iter()
        .map(|v| {
            let bits = v.to_bits();
            (f32::from_bits((bits >> 32) as u32), f32::from_bits(bits as u32))
        })
        .unzip()
}

fn join_f64(hi: &[f32], lo: &[f32]) -> Vec<f64> {
    hi.iter().zip(lo).map(|(h, l)| f64::from_bits((u64::from(h.to_bits()) << 32) | u64::from(l.to_bits()))).collect()
}

/// SB3's reward normalisation: each reward is divided by the running standard deviation of the
/// discounted return `R = gamma R + r` (reset at episode ends), then clipped.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardNormalizer {
    returns: Vec<f64>,
    stats: RunningMeanStd,
    gamma: f64,
    clip: f32,
}

impl RewardNormalizer {
    /// A normaliser for `num_envs` environments.
    #[must_use]
    pub fn new(num_envs: usize, gamma: f64, clip: f32) -> Self {
        RewardNormalizer { returns: vec![0.0; num_envs], stats: RunningMeanStd::new(1), gamma, clip }
    }

    /// Normalises one step's rewards in place; `dones[i]` resets environment `i`'s return after use.
    pub fn normalize(&mut self, rewards: &mut [f32], dones: &[bool]) {
        for (ret, r) in self.returns.iter_mut().zip(rewards.iter()) {
            *ret = *ret * self.gamma + f64::from(*r);
        }
        let batch: Vec<f32> = self.returns.iter().map(|&r| r as f32).collect();
        self.stats.update(&batch, batch.len());
        let std = (self.stats.var()[0] + 1e-8).sqrt();
        for (r, ret_done) in rewards.iter_mut().zip(self.returns.iter_mut().zip(dones)) {
            *r = ((f64::from(*r) / std) as f32).clamp(-self.clip, self.clip);
            if *ret_done.1 {
                *ret_done.0 = 0.0;
            }
        }
    }

    /// Forgets the running returns (after the environments were reset from outside).
    pub fn reset_returns(&mut self) {
        self.returns.fill(0.0);
    }

    /// Stores the return statistics and running returns under `prefix`.
    pub fn save_into(&self, prefix: &str, checkpoint: &mut Checkpoint) -> NnResult<()> {
        self.stats.save_into(&format!("{prefix}.return_rms"), checkpoint)
    }

    /// Restores what [`RewardNormalizer::save_into`] stored; running returns start at 0.
    pub fn load_from(&mut self, prefix: &str, checkpoint: &Checkpoint) -> NnResult<()> {
        self.returns.fill(0.0);
        self.stats.load_from(&format!("{prefix}.return_rms"), checkpoint)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_statistics_equal_the_batch_formulas() {
        let mut rms = RunningMeanStd::new(2);
        let data = [1.0f32, 10.0, 2.0, 20.0, 4.0, 40.0, 8.0, 80.0, 16.0, 160.0];
        rms.update(&data[..4], 2);
        rms.update(&data[4..], 3);
        // With the 1e-4 prior (mean 0, var 1) folded in, as one batch of 5 plus the prior.
        for j in 0..2 {
            let xs: Vec<f64> = (0..5).map(|r| f64::from(data[r * 2 + j])).collect();
            let n = 5.0;
            let mean = xs.iter().sum::<f64>() / n;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
            let total = 1e-4 + n;
            let want_mean = mean * n / total;
            let want_var = (1e-4 + var * n + mean * mean * 1e-4 * n / total) / total;
            assert!((rms.mean()[j] - want_mean).abs() < 1e-9 * want_mean.abs());
            assert!((rms.var()[j] - want_var).abs() < 1e-9 * want_var.abs());
        }
        let mut out = [0.0f32; 2];
        rms.normalize(&[1000.0, 31.0], &mut out, 10.0);
        assert_eq!(out[0], 10.0);
        let z = ((31.0 - rms.mean()[1]) / (rms.var()[1] + 1e-8).sqrt()) as f32;
        assert!((out[1] - z).abs() < 1e-6);
    }

    #[test]
    fn statistics_survive_a_checkpoint_bit_for_bit() {
        let mut rms = RunningMeanStd::new(3);
        rms.update(&[0.1, 0.2, 0.3, -1.0, 5.0, 7.5], 2);
        let mut ckpt = Checkpoint::new();
        rms.save_into("obs_rms", &mut ckpt).unwrap();
        let mut back = RunningMeanStd::new(3);
        back.load_from("obs_rms", &ckpt).unwrap();
        assert_eq!(back, rms);
    }
}
