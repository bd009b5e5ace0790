//! Observation and action spaces, after Gymnasium's `spaces`.

use std::fmt;

use rand::{Rng, RngExt};

use crate::env::Action;
use crate::error::{Error, Result};

/// A set of observations or actions.
///
/// Observations of every gomdp environment are flat `f32` vectors, so an observation space is
/// normally a [`Space::Box`]; actions may come from any variant.
#[derive(Debug, Clone, PartialEq)]
pub enum Space {
    /// `{0, 1, ..., n-1}`.
    Discrete {
        /// Number of elements; at least 1.
        n: u64,
    },
    /// The product of `Discrete { n: nvec[i] }`.
    MultiDiscrete {
        /// Number of elements of each component; each at least 1.
        nvec: Vec<u64>,
    },
    /// The box `low <= x <= high`, componentwise; bounds may be infinite.
    Box {
        /// Lower bounds.
        low: Vec<f64>,
        /// Upper bounds.
        high: Vec<f64>,
    },
}

impl Space {
    /// A box space, checking that `low` and `high` have one length and `low <= high`.
    pub fn boxed(low: Vec<f64>, high: Vec<f64>) -> Result<Space> {
        if low.len() != high.len() {
            return Err(Error::InvalidSpace(format!(
                "low has {} components, high has {}",
                low.len(),
                high.len()
            )));
        }
        for (i, (l, h)) in low.iter().zip(&high).enumerate() {
            if l.is_nan() || h.is_nan() || l > h {
                return Err(Error::InvalidSpace(format!("component {i}: low {l} > high {h}")));
            }
        }
        Ok(Space::Box { low, high })
    }

    /// A box of `dim` components, each in `[low, high]`.
    pub fn uniform_box(dim: usize, low: f64, high: f64) -> Result<Space> {
        Space::boxed(vec![low; dim], vec![high; dim])
    }

    /// Number of `f32` slots an element occupies in a flat buffer: 1 for discrete, one per
    /// component otherwise.
    #[must_use]
    pub fn flat_dim(&self) -> usize {
        match self {
            Space::Discrete { .. } => 1,
            Space::MultiDiscrete { nvec } => nvec.len(),
            Space::Box { low, .. } => low.len(),
        }
    }

    /// Whether `action` is an element of this space (NaN is never contained).
    #[must_use]
    pub fn contains(&self, action: &Action) -> bool {
        self.check(action).is_ok()
    }

    /// Whether the flat vector `x` lies in this space (used for observations).
    #[must_use]
    pub fn contains_flat(&self, x: &[f32]) -> bool {
        match self {
            Space::Discrete { n } => {
                x.len() == 1 && x[0] >= 0.0 && x[0].fract() == 0.0 && (x[0] as u64) < *n
            }
            Space::MultiDiscrete { nvec } => {
                x.len() == nvec.len()
                    && x.iter().zip(nvec).all(|(v, n)| *v >= 0.0 && v.fract() == 0.0 && (*v as u64) < *n)
            }
            Space::Box { low, high } => {
                x.len() == low.len()
                    && x.iter().zip(low.iter().zip(high)).all(|(v, (l, h))| {
                        let v = f64::from(*v);
                        // Compare in f32 precision: bounds are stored as f64 but observations are f32.
                        !v.is_nan() && v >= f64::from(*l as f32) && v <= f64::from(*h as f32)
                    })
            }
        }
    }

    /// Checks `action` against this space and names the problem if it is not an element.
    pub fn check(&self, action: &Action) -> Result<()> {
        let out = || Error::ActionOutOfSpace { action: format!("{action:?}"), space: self.to_string() };
        match (self, action) {
            (Space::Discrete { n }, Action::Discrete(a)) => {
                if (*a as u64) < *n {
                    Ok(())
                } else {
                    Err(out())
                }
            }
            (Space::MultiDiscrete { nvec }, Action::MultiDiscrete(a)) => {
                if a.len() == nvec.len() && a.iter().zip(nvec).all(|(v, n)| (*v as u64) < *n) {
                    Ok(())
                } else {
                    Err(out())
                }
            }
            (Space::Box { low, high }, Action::Continuous(a)) => {
                if a.len() != low.len() {
                    return Err(out());
                }
                for (index, v) in a.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(Error::NonFiniteAction { index, value: f64::from(*v) });
                    }
                }
                if a.iter().zip(low.iter().zip(high)).all(|(v, (l, h))| {
                    let v = f64::from(*v);
                    v >= f64::from(*l as f32) && v <= f64::from(*h as f32)
                }) {
                    Ok(())
                } else {
                    Err(out())
                }
            }
            _ => Err(out()),
        }
    }

    /// Checks that `action` is an element of a [`Space::Discrete`] and returns its index.
    pub fn check_discrete(&self, action: &Action) -> Result<usize> {
        self.check(action)?;
        match action {
            Action::Discrete(a) => Ok(*a),
            _ => Err(Error::ActionOutOfSpace { action: format!("{action:?}"), space: self.to_string() }),
        }
    }

    /// A uniformly random element. Unbounded box components are drawn from a standard normal
    /// shifted to the finite bound (or centred at 0 when both bounds are infinite), as Gymnasium does.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Action {
        match self {
            Space::Discrete { n } => Action::Discrete(rng.random_range(0..*n) as usize),
            Space::MultiDiscrete { nvec } => {
                Action::MultiDiscrete(nvec.iter().map(|n| rng.random_range(0..*n) as usize).collect())
            }
            Space::Box { low, high } => Action::Continuous(
                low.iter()
                    .zip(high)
                    .map(|(l, h)| {
                        let x = match (l.is_finite(), h.is_finite()) {
                            (true, true) => l + (h - l) * rng.random::<f64>(),
                            (true, false) => l + standard_exponential(rng),
                            (false, true) => h - standard_exponential(rng),
                            (false, false) => standard_normal(rng),
                        };
                        // Rounding to f32 must not step outside the bounds.
                        (x as f32).clamp(*l as f32, *h as f32)
                    })
                    .collect(),
            ),
        }
    }
}

fn standard_exponential<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    -(1.0 - rng.random::<f64>()).ln()
}

fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    // Box-Muller; one draw wasted, which keeps the stream simple.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl fmt::Display for Space {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Space::Discrete { n } => write!(f, "Discrete({n})"),
            Space::MultiDiscrete { nvec } => write!(f, "MultiDiscrete({nvec:?})"),
            Space::Box { low, .. } => write!(f, "Box(shape=({},))", low.len()),
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn samples_are_contained() {
        let spaces = [
            Space::Discrete { n: 5 },
            Space::MultiDiscrete { nvec: vec![2, 3, 7] },
            Space::boxed(vec![-1.0, 0.0, f64::NEG_INFINITY], vec![1.0, f64::INFINITY, 2.0]).unwrap(),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for space in &spaces {
            for _ in 0..1000 {
                let a = space.sample(&mut rng);
                assert!(space.contains(&a), "{space} does not contain its sample {a:?}");
            }
        }
    }

    #[test]
    fn rejects_nan_out_of_range_and_wrong_kind() {
        let b = Space::uniform_box(2, -1.0, 1.0).unwrap();
        assert!(matches!(b.check(&Action::Continuous(vec![0.0, f32::NAN])), Err(Error::NonFiniteAction { index: 1, .. })));
        assert!(!b.contains(&Action::Continuous(vec![0.0, 1.5])));
        assert!(!b.contains(&Action::Continuous(vec![0.0])));
        assert!(!b.contains(&Action::Discrete(0)));
        let d = Space::Discrete { n: 3 };
        assert!(d.contains(&Action::Discrete(2)));
        assert!(!d.contains(&Action::Discrete(3)));
        let msg = d.check(&Action::Discrete(3)).unwrap_err().to_string();
        assert_eq!(msg, "action Discrete(3) is not in the action space Discrete(3)");
    }

    #[test]
    fn invalid_box_is_an_error() {
        assert!(Space::boxed(vec![1.0], vec![0.0]).is_err());
        assert!(Space::boxed(vec![0.0, 0.0], vec![1.0]).is_err());
        assert!(Space::boxed(vec![f64::NAN], vec![1.0]).is_err());
    }

    #[test]
    fn contains_flat_observations() {
        let b = Space::uniform_box(2, 0.0, 1.0).unwrap();
        assert!(b.contains_flat(&[0.0, 1.0]));
        assert!(!b.contains_flat(&[0.0, f32::NAN]));
        assert!(!b.contains_flat(&[0.0, 1.1]));
    }
}
