//! Named f32 tensors with shapes and string metadata, stored as one `.safetensors` file.
//!
//! The metadata lives in the safetensors header's `__metadata__` map (string to string); agents
//! put their config, counters and random-generator state there, as JSON where it is structured.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// A set of named tensors and metadata entries, saved and loaded as a safetensors file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Checkpoint {
    tensors: BTreeMap<String, (Vec<usize>, Vec<f32>)>,
    metadata: BTreeMap<String, String>,
}

impl Checkpoint {
    /// An empty checkpoint.
    #[must_use]
    pub fn new() -> Self {
        Checkpoint::default()
    }

    /// Adds (or replaces) tensor `name` of `shape`; `data` must hold the product of the shape.
    pub fn insert_tensor(&mut self, name: &str, shape: &[usize], data: &[f32]) -> Result<()> {
        let n: usize = shape.iter().product();
        if n != data.len() {
            return Err(Error::BufferLength { what: "tensor data", expected: n, got: data.len() });
        }
        self.tensors.insert(name.to_owned(), (shape.to_vec(), data.to_vec()));
        Ok(())
    }

    /// Tensor `name`, which must have shape `shape`.
    pub fn tensor(&self, name: &str, shape: &[usize]) -> Result<&[f32]> {
        let (stored, data) =
            self.tensors.get(name).ok_or_else(|| Error::MissingTensor { name: name.to_owned() })?;
        if stored != shape {
            return Err(Error::TensorShape { name: name.to_owned(), expected: shape.to_vec(), got: stored.clone() });
        }
        Ok(data)
    }

    /// The names of all tensors, sorted.
    pub fn tensor_names(&self) -> impl Iterator<Item = &str> {
        self.tensors.keys().map(String::as_str)
    }

    /// Sets metadata entry `key`.
    pub fn set_metadata(&mut self, key: &str, value: &str) {
        self.metadata.insert(key.to_owned(), value.to_owned());
    }

    /// Sets metadata entry `key` to `value` as JSON.
    pub fn set_metadata_json<T: Serialize>(&mut self, key: &str, value: &T) -> Result<()> {
        let text = serde_json::to_string(value)
            .map_err(|e| Error::InvalidMetadata { key: key.to_owned(), reason: e.to_string() })?;
        self.set_metadata(key, &text);
        Ok(())
    }

    /// Metadata entry `key`.
    pub fn metadata(&self, key: &str) -> Result<&str> {
        self.metadata.get(key).map(String::as_str).ok_or_else(|| Error::MissingMetadata { key: key.to_owned() })
    }

    /// Metadata entry `key` parsed with `FromStr` (numbers, counters).
    pub fn metadata_parse<T: std::str::FromStr>(&self, key: &str) -> Result<T>
    where
        T::Err: std::fmt::Display,
    {
        self.metadata(key)?
            .parse()
            .map_err(|e: T::Err| Error::InvalidMetadata { key: key.to_owned(), reason: e.to_string() })
    }

    /// Metadata entry `key` read as JSON.
    pub fn metadata_json<T: DeserializeOwned>(&self, key: &str) -> Result<T> {
        serde_json::from_str(self.metadata(key)?)
            .map_err(|e| Error::InvalidMetadata { key: key.to_owned(), reason: e.to_string() })
    }

    /// All metadata entries, sorted by key.
    pub fn metadata_entries(&self) -> impl Iterator<Item = (&str, &str)> {
        self.metadata.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// Writes the checkpoint to `path` (the safetensors crate writes a temporary file and renames it).
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes: Vec<(&str, Vec<usize>, Vec<u8>)> = self
            .tensors
            .iter()
            .map(|(name, (shape, data))| {
                (name.as_str(), shape.clone(), data.iter().flat_map(|x| x.to_le_bytes()).collect())
            })
            .collect();
        let safetensors_error = |e: safetensors::SafeTensorError| Error::Safetensors { path: path.to_owned(), reason: e.to_string() };
        let mut views = Vec::with_capacity(bytes.len());
        for (name, shape, data) in &bytes {
            views.push((*name, TensorView::new(Dtype::F32, shape.clone(), data).map_err(safetensors_error)?));
        }
        let metadata: HashMap<String, String> = self.metadata.clone().into_iter().collect();
        let metadata = if metadata.is_empty() { None } else { Some(metadata) };
        safetensors::serialize_to_file(views, metadata, path).map_err(|e| match e {
            safetensors::SafeTensorError::IoError(source) => Error::Io { path: path.to_owned(), source },
            other => safetensors_error(other),
        })
    }

    /// Reads a checkpoint that [`Checkpoint::save`] (or any safetensors writer of f32 tensors) wrote.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_owned(), source })?;
        let safetensors_error = |e: safetensors::SafeTensorError| Error::Safetensors { path: path.to_owned(), reason: e.to_string() };
        let (_, header) = SafeTensors::read_metadata(&bytes).map_err(safetensors_error)?;
        let file = SafeTensors::deserialize(&bytes).map_err(safetensors_error)?;
        let mut checkpoint = Checkpoint::new();
        for (name, view) in file.tensors() {
            if view.dtype() != Dtype::F32 {
                return Err(Error::TensorDtype { name, dtype: format!("{:?}", view.dtype()) });
            }
            let data: Vec<f32> =
                view.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            checkpoint.tensors.insert(name, (view.shape().to_vec(), data));
        }
        if let Some(metadata) = header.metadata() {
            checkpoint.metadata = metadata.clone().into_iter().collect();
        }
        Ok(checkpoint)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::{Activation, Adam, AdamConfig, Mlp};

    #[test]
    fn round_trip_keeps_weights_optimizer_and_metadata() {
        let dir = std::env::temp_dir().join(format!("gomdp-nn-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("net.safetensors");
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut net = Mlp::new(&[3, 5, 2], Activation::Tanh).unwrap();
        net.init_orthogonal(2f32.sqrt(), 0.01, &mut rng);
        let mut adam = Adam::new(AdamConfig::torch(3e-4), net.n_params()).unwrap();
        let grads: Vec<f32> = (0..net.n_params()).map(|i| i as f32 * 0.01).collect();
        adam.step(net.params_mut(), &grads).unwrap();
        let mut ckpt = Checkpoint::new();
        net.save_into("pi", &mut ckpt).unwrap();
        adam.save_into("pi_opt", &mut ckpt).unwrap();
        ckpt.set_metadata("global_step", "1234");
        ckpt.save(&path).unwrap();

        let loaded = Checkpoint::load(&path).unwrap();
        assert_eq!(loaded, ckpt);
        let mut net2 = Mlp::new(&[3, 5, 2], Activation::Tanh).unwrap();
        net2.load_from("pi", &loaded).unwrap();
        assert_eq!(net2, net);
        let mut adam2 = Adam::new(AdamConfig::torch(1.0), net.n_params()).unwrap();
        adam2.load_from("pi_opt", &loaded).unwrap();
        assert_eq!(adam2, adam);
        assert_eq!(loaded.metadata_parse::<u64>("global_step").unwrap(), 1234);
        assert_eq!(loaded.tensor_names().next(), Some("pi.0.bias"));

        // A network of another shape is refused with the tensor named.
        let mut wide = Mlp::new(&[3, 6, 2], Activation::Tanh).unwrap();
        let err = wide.load_from("pi", &loaded).unwrap_err().to_string();
        assert_eq!(err, "checkpoint tensor \"pi.0.weight\" has shape [5, 3], expected [6, 3]");
        assert!(matches!(net2.load_from("vf", &loaded), Err(Error::MissingTensor { .. })));
        assert!(matches!(loaded.metadata("rng"), Err(Error::MissingMetadata { .. })));
        std::fs::write(&path, b"not a safetensors file").unwrap();
        assert!(matches!(Checkpoint::load(&path), Err(Error::Safetensors { .. })));
        assert!(matches!(Checkpoint::load(&dir.join("missing")), Err(Error::Io { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
