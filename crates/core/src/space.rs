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
    /// The discrete space `{0, ..., n-1}`, checking that it has at least one element.
    pub fn discrete(n: u64) -> Result<Space> {
        let space = Space::Discrete { n };
        space.validate()?;
        Ok(space)
    }

    /// The product of discrete spaces with `nvec[i]` elements each, checking every `nvec[i] >= 1`.
    pub fn multi_discrete(nvec: Vec<u64>) -> Result<Space> {
        let space = Space::MultiDiscrete { nvec };
        space.validate()?;
        Ok(space)
    }

    /// A box space, checking that `low` and `high` have one length and `low <= high`.
    pub fn boxed(low: Vec<f64>, high: Vec<f64>) -> Result<Space> {
        let space = Space::Box { low, high };
        space.validate()?;
        Ok(space)
    }

    /// Checks that this space is a non-empty set, naming the first broken rule.
    ///
    /// The variants' fields are public, so a space built by hand may be empty: `Discrete { n: 0 }`,
    /// a `MultiDiscrete` component of 0, or a box with bounds of different lengths, a NaN bound,
    /// `low > high`, `low = +inf` or `high = -inf`. The constructors ([`Space::discrete`],
    /// [`Space::multi_discrete`], [`Space::boxed`]) call this; [`crate::Checked`], [`crate::VecEnv`]
    /// and [`crate::Registry::make`] refuse an environment whose spaces fail it.
    pub fn validate(&self) -> Result<()> {
        match self {
            Space::Discrete { n } => {
                if *n == 0 {
                    return Err(Error::InvalidSpace("Discrete(0) has no elements (n must be at least 1)".into()));
                }
                if usize::try_from(*n).is_err() {
                    return Err(Error::InvalidSpace(format!("Discrete({n}) has more elements than usize::MAX = {}", usize::MAX)));
                }
            }
            Space::MultiDiscrete { nvec } => {
                if let Some(i) = nvec.iter().position(|n| *n == 0) {
                    return Err(Error::InvalidSpace(format!("MultiDiscrete({nvec:?}): component {i} has no elements (each must be at least 1)")));
                }
                if let Some(n) = nvec.iter().find(|n| usize::try_from(**n).is_err()) {
                    return Err(Error::InvalidSpace(format!("MultiDiscrete component {n} is above usize::MAX = {}", usize::MAX)));
                }
            }
            Space::Box { low, high } => {
                if low.len() != high.len() {
                    return Err(Error::InvalidSpace(format!("low has {} components, high has {}", low.len(), high.len())));
                }
                for (i, (l, h)) in low.iter().zip(high).enumerate() {
                    if l.is_nan() || h.is_nan() || l > h {
                        return Err(Error::InvalidSpace(format!("component {i}: low {l} > high {h}")));
                    }
                    if *l == f64::INFINITY || *h == f64::NEG_INFINITY {
                        return Err(Error::InvalidSpace(format!("component {i}: [{l}, {h}] contains no real number")));
                    }
                }
            }
        }
        Ok(())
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
    ///
    /// Never panics: on a space that fails [`Space::validate`] it returns an action that the space
    /// does not contain (0 for an empty discrete component, the lower bound, else the upper bound,
    /// else 0 for a broken box component; a box's extra bounds are ignored), which
    /// [`Space::check`] then rejects.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Action {
        let index = |rng: &mut R, n: u64| if n == 0 { 0 } else { rng.random_range(0..n) as usize };
        match self {
            Space::Discrete { n } => Action::Discrete(index(rng, *n)),
            Space::MultiDiscrete { nvec } => Action::MultiDiscrete(nvec.iter().map(|n| index(rng, *n)).collect()),
            Space::Box { low, high } => Action::Continuous(
                low.iter()
                    .zip(high)
                    .map(|(l, h)| {
                        if l.is_nan() || h.is_nan() || l > h {
                            return [*l, *h].into_iter().find(|b| !b.is_nan()).unwrap_or(0.0) as f32;
                        }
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
        assert!(Space::boxed(vec![f64::INFINITY], vec![f64::INFINITY]).is_err());
        assert!(Space::boxed(vec![f64::NEG_INFINITY], vec![f64::NEG_INFINITY]).is_err());
        assert!(Space::boxed(vec![f64::NEG_INFINITY], vec![f64::INFINITY]).is_ok());
    }

    /// Spaces built by hand through the public fields may be empty: they fail `validate` with a
    /// message naming the value, and `sample` returns a non-element instead of panicking.
    #[test]
    fn hand_built_empty_spaces_fail_validation_and_sample_without_panicking() {
        let broken = [
            (Space::Discrete { n: 0 }, "Discrete(0) has no elements"),
            (Space::MultiDiscrete { nvec: vec![3, 0] }, "component 1 has no elements"),
            (Space::Box { low: vec![0.0, 2.0], high: vec![1.0, 1.0] }, "component 1: low 2 > high 1"),
            (Space::Box { low: vec![f64::NAN], high: vec![1.0] }, "component 0: low NaN > high 1"),
            (Space::Box { low: vec![0.0], high: vec![] }, "low has 1 components, high has 0"),
            (Space::Box { low: vec![f64::INFINITY], high: vec![f64::INFINITY] }, "[inf, inf] contains no real number"),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (space, message) in &broken {
            let err = space.validate().unwrap_err().to_string();
            assert!(err.contains(message), "{space:?}: {err}");
            let a = space.sample(&mut rng);
            assert!(!space.contains(&a), "{space:?} contains its sample {a:?}");
        }
        assert_eq!(Space::discrete(0).unwrap_err().to_string(), "invalid space: Discrete(0) has no elements (n must be at least 1)");
        assert!(Space::multi_discrete(vec![0]).is_err());
        assert_eq!(Space::discrete(4).unwrap(), Space::Discrete { n: 4 });
        assert_eq!(Space::multi_discrete(vec![2, 5]).unwrap(), Space::MultiDiscrete { nvec: vec![2, 5] });
    }

    #[test]
    fn contains_flat_observations() {
        let b = Space::uniform_box(2, 0.0, 1.0).unwrap();
        assert!(b.contains_flat(&[0.0, 1.0]));
        assert!(!b.contains_flat(&[0.0, f32::NAN]));
        assert!(!b.contains_flat(&[0.0, 1.1]));
    }
}
