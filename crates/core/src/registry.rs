//! Environment ids to constructors: gomdp's `gym.make`, shared by the CLI and Python.

use serde_json::{Map, Value};

use crate::env::{Checked, Env};
use crate::error::{Error, Result};

/// Keyword options passed to an environment constructor (Gymnasium's `gym.make(id, **kwargs)`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnvOptions {
    values: Map<String, Value>,
}

impl EnvOptions {
    /// No options: every parameter takes its documented default.
    #[must_use]
    pub fn new() -> Self {
        EnvOptions::default()
    }

    /// Options from a JSON object; anything else is an error.
    pub fn from_json(value: Value) -> Result<Self> {
        match value {
            Value::Object(values) => Ok(EnvOptions { values }),
            Value::Null => Ok(EnvOptions::default()),
            other => Err(Error::InvalidOption { env: String::new(), message: format!("options must be an object, got {other}") }),
        }
    }

    /// Builder: sets `key` to `value`.
    #[must_use]
    pub fn with(mut self, key: &str, value: impl Into<Value>) -> Self {
        self.values.insert(key.to_owned(), value.into());
        self
    }

    /// The raw value of `key`.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.values.get(key)
    }

    /// `key` as a finite float, or `default` when absent.
    pub fn f64_or(&self, env: &str, key: &str, default: f64) -> Result<f64> {
        match self.values.get(key) {
            None => Ok(default),
            Some(v) => v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| Error::InvalidOption {
                env: env.into(),
                message: format!("`{key}` must be a finite number, got {v}"),
            }),
        }
    }

    /// `key` as a non-negative integer, or `default` when absent.
    pub fn u64_or(&self, env: &str, key: &str, default: u64) -> Result<u64> {
        match self.values.get(key) {
            None => Ok(default),
            Some(v) => v.as_u64().ok_or_else(|| Error::InvalidOption {
                env: env.into(),
                message: format!("`{key}` must be a non-negative integer, got {v}"),
            }),
        }
    }

    /// `key` as a boolean, or `default` when absent.
    pub fn bool_or(&self, env: &str, key: &str, default: bool) -> Result<bool> {
        match self.values.get(key) {
            None => Ok(default),
            Some(v) => v.as_bool().ok_or_else(|| Error::InvalidOption {
                env: env.into(),
                message: format!("`{key}` must be true or false, got {v}"),
            }),
        }
    }

    /// `key` as a string, or `default` when absent.
    pub fn str_or(&self, env: &str, key: &str, default: &str) -> Result<String> {
        match self.values.get(key) {
            None => Ok(default.to_owned()),
            Some(v) => v.as_str().map(str::to_owned).ok_or_else(|| Error::InvalidOption {
                env: env.into(),
                message: format!("`{key}` must be a string, got {v}"),
            }),
        }
    }

    /// Fails on any key not in `known`, so a misspelt option is never silently ignored.
    pub fn reject_unknown(&self, env: &str, known: &[&str]) -> Result<()> {
        for key in self.values.keys() {
            if !known.contains(&key.as_str()) {
                return Err(Error::InvalidOption {
                    env: env.into(),
                    message: format!("unknown option `{key}`; known options: {}", known.join(", ")),
                });
            }
        }
        Ok(())
    }
}

/// The namespace of gomdp's own ids, which lookups may leave out.
const NAMESPACE: &str = "gomdp/";

/// Constructor of a registered environment.
pub type EnvConstructor = fn(&EnvOptions) -> Result<Box<dyn Env>>;

/// A registered environment: its id, time limit and constructor.
#[derive(Clone)]
pub struct EnvSpec {
    /// `gomdp/<Name>-v<N>`.
    pub id: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Truncation limit applied by [`Checked`] (Gymnasium's `max_episode_steps`).
    pub max_episode_steps: Option<u64>,
    /// Builds the raw environment.
    pub constructor: EnvConstructor,
}

/// A name -> constructor table.
#[derive(Clone, Default)]
pub struct Registry {
    specs: Vec<EnvSpec>,
}

impl Registry {
    /// An empty registry.
    #[must_use]
    pub fn new() -> Self {
        Registry::default()
    }

    /// Adds `spec`, replacing an earlier spec of the same id.
    pub fn register(&mut self, spec: EnvSpec) {
        self.specs.retain(|s| s.id != spec.id);
        self.specs.push(spec);
    }

    /// All registered specs, in registration order.
    #[must_use]
    pub fn specs(&self) -> &[EnvSpec] {
        &self.specs
    }

    /// The spec of `id`, written with or without the `gomdp/` namespace (`GenWurtzReact-v2` names
    /// `gomdp/GenWurtzReact-v2`), so every command and binding accepts ids the same way.
    ///
    /// An exact match wins over a match through the namespace.
    pub fn spec(&self, id: &str) -> Result<&EnvSpec> {
        let exact = self.specs.iter().find(|s| s.id == id);
        let namespaced = || self.specs.iter().find(|s| s.id.strip_prefix(NAMESPACE).is_some_and(|bare| bare == id));
        exact.or_else(namespaced).ok_or_else(|| Error::UnknownEnv {
            id: id.to_owned(),
            known: self.specs.iter().map(|s| s.id).collect::<Vec<_>>().join(", "),
        })
    }

    /// Builds `id` with `options`, wrapped in [`Checked`] with the registered time limit.
    pub fn make(&self, id: &str, options: &EnvOptions) -> Result<Box<dyn Env>> {
        let spec = self.spec(id)?;
        let env = (spec.constructor)(options)?;
        Ok(Box::new(Checked::new(env, spec.max_episode_steps)))
    }
}
