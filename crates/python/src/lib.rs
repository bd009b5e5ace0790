//! Brief overview
//!
//! `gomdp._core`, the Rust half of the Python package `gomdp`: every environment of
//! [`gomdp_registry::registry`] behind two Python classes.
//!
//! - `RustEnv(id, options_json, max_episode_steps)` is one environment: `reset(seed)` and
//!   `step(action)` return fresh numpy arrays and release the GIL while Rust steps.
//! - `RustVecEnv(id, options_json, num_envs, max_episode_steps, same_step)` is
//!   [`gomdp_core::VecEnv`]: all sub-environments step in Rust (rayon) and write into numpy
//!   buffers the caller preallocated.
//! - `registry_ids()` and `spec(id)` describe the registry; spaces are exported as plain data
//!   (`{"kind": "box", "low": ..., "high": ...}`) and built into `gymnasium.spaces` in Python.
//!
//! Errors: a bad action or option is `ValueError` (or `TypeError` for a wrong type), stepping
//! before `reset` or after the episode ended is `gomdp._core.ResetNeeded` (a `RuntimeError`), and
//! a Rust panic is caught at this boundary and raised as `gomdp._core.PanicError` (a
//! `RuntimeError`) after which the environment needs a `reset`; nothing aborts the interpreter.
//! Only this crate knows pyo3.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Mutex, MutexGuard};

use gomdp_core::{Action, AutoresetMode, Checked, Env, EnvOptions, Error, Info, InfoValue, Space, VecEnv};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyUntypedArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

create_exception!(_core, ResetNeeded, PyRuntimeError, "Step called before reset or after the episode ended.");
create_exception!(_core, PanicError, PyRuntimeError, "A bug inside gomdp's Rust code, caught at the Python boundary.");

/// The Python module `gomdp._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RustEnv>()?;
    m.add_class::<RustVecEnv>()?;
    m.add_function(wrap_pyfunction!(registry_ids, m)?)?;
    m.add_function(wrap_pyfunction!(spec, m)?)?;
    m.add("ResetNeeded", m.py().get_type::<ResetNeeded>())?;
    m.add("PanicError", m.py().get_type::<PanicError>())?;
    Ok(())
}

/// Every registered id, in registration order.
#[pyfunction]
fn registry_ids() -> Vec<&'static str> {
    gomdp_registry::registry().specs().iter().map(|s| s.id).collect()
}

/// `{"id", "description", "max_episode_steps", "options"}` of `id` (with or without `gomdp/`).
///
/// `options` lists the constructor options the environment accepts, read from its own rejection
/// of an unknown option, so it never drifts from the constructor.
#[pyfunction]
fn spec<'py>(py: Python<'py>, id: &str) -> PyResult<Bound<'py, PyDict>> {
    let reg = gomdp_registry::registry();
    let spec = reg.spec(id).map_err(to_py_err)?;
    let dict = PyDict::new(py);
    dict.set_item("id", spec.id)?;
    dict.set_item("description", spec.description)?;
    dict.set_item("max_episode_steps", spec.max_episode_steps)?;
    let probe = EnvOptions::new().with(PROBE_OPTION, serde_json::Value::Null);
    let options: Vec<String> = match guarded(|| (spec.constructor)(&probe).map(|_| ())) {
        Err(message) => message.split_once("known options: ").map(|(_, list)| list.split(", ").map(str::to_owned).collect()).unwrap_or_default(),
        Ok(()) => Vec::new(),
    };
    dict.set_item("options", options)?;
    Ok(dict)
}

/// An option name no environment has, used to ask a constructor for its known options.
const PROBE_OPTION: &str = "__gomdp_probe__";

/// Runs `f`, turning an error or a panic into its message.
fn guarded<T>(f: impl FnOnce() -> gomdp_core::Result<T>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(err)) => Err(err.to_string()),
        Err(payload) => Err(panic_message(payload.as_ref())),
    }
}

/// One environment, wrapped in gomdp's order checks ([`Checked`]).
#[pyclass(module = "gomdp._core")]
struct RustEnv {
    id: &'static str,
    state: Mutex<EnvState>,
    observation_space: Space,
    action_space: Space,
}

struct EnvState {
    env: Box<dyn Env>,
    /// A panic left the environment in an unknown state: only `reset` may follow.
    broken: bool,
}

#[pymethods]
impl RustEnv {
    /// Builds `id` with the JSON object `options_json`, truncating after `max_episode_steps`
    /// steps when given (Gymnasium's `TimeLimit` does it instead when the env comes from
    /// `gymnasium.make`).
    #[new]
    #[pyo3(signature = (id, options_json = "{}", max_episode_steps = None))]
    fn new(id: &str, options_json: &str, max_episode_steps: Option<u64>) -> PyResult<Self> {
        let (full_id, env) = build(id, options_json, max_episode_steps)?;
        let observation_space = env.observation_space().clone();
        let action_space = env.action_space().clone();
        Ok(RustEnv { id: full_id, state: Mutex::new(EnvState { env, broken: false }), observation_space, action_space })
    }

    /// The registered id.
    #[getter]
    fn id(&self) -> &'static str {
        self.id
    }

    /// The observation space as plain data.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_to_py(py, &self.observation_space)
    }

    /// The action space as plain data.
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_to_py(py, &self.action_space)
    }

    /// Starts an episode: `(observation, info)`; `seed=None` continues the random stream.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let id = self.id;
        let (obs, info) = py.detach(|| {
            let mut state = lock(&self.state);
            let res = run_guarded(id, "reset", || state.env.reset(seed));
            state.broken = matches!(res, Err(Failure::Panic(_)));
            res
        })?;
        Ok((obs.into_pyarray(py), info_to_py(py, &info)?))
    }

    /// Applies `action`: `(observation, reward, terminated, truncated, info)`.
    ///
    /// `action` is an int for a discrete space, a 1-D int64 array for a multi-discrete one and a
    /// 1-D float32 array for a box (the Python layer converts and checks types first).
    fn step<'py>(&self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<StepOut<'py>> {
        let action = action_from_py(action, &self.action_space)?;
        let id = self.id;
        let (obs, reward, terminated, truncated, info) = py.detach(|| {
            let mut state = lock(&self.state);
            if state.broken {
                return Err(Failure::Broken(id));
            }
            let res = run_guarded(id, "step", || state.env.step(&action));
            state.broken = matches!(res, Err(Failure::Panic(_)));
            res
        })?;
        Ok((obs.into_pyarray(py), reward, terminated, truncated, info_to_py(py, &info)?))
    }
}

type StepOut<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>);

/// N environments of one id stepped together in Rust ([`VecEnv`]).
#[pyclass(module = "gomdp._core")]
struct RustVecEnv {
    id: &'static str,
    num_envs: usize,
    obs_dim: usize,
    state: Mutex<VecState>,
    observation_space: Space,
    action_space: Space,
}

struct VecState {
    venv: VecEnv,
    broken: bool,
}

#[pymethods]
impl RustVecEnv {
    /// `num_envs` copies of `id` with `options_json`, next-step autoreset unless `same_step`.
    ///
    /// `min_envs_per_task` is the fewest sub-environments one rayon task steps (1: each may run
    /// on its own thread; `num_envs`: all on the calling thread, best for microsecond steps).
    #[new]
    #[pyo3(signature = (id, options_json = "{}", num_envs = 1, max_episode_steps = None, same_step = false, min_envs_per_task = 1))]
    fn new(id: &str, options_json: &str, num_envs: usize, max_episode_steps: Option<u64>, same_step: bool, min_envs_per_task: usize) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1, got 0"));
        }
        let mut envs = Vec::with_capacity(num_envs);
        let mut full_id = "";
        for _ in 0..num_envs {
            let (id, env) = build(id, options_json, max_episode_steps)?;
            full_id = id;
            envs.push(env);
        }
        let mode = if same_step { AutoresetMode::SameStep } else { AutoresetMode::NextStep };
        let venv = VecEnv::new(envs, mode).map_err(to_py_err)?.with_min_envs_per_task(min_envs_per_task);
        let observation_space = venv.single_observation_space().clone();
        let action_space = venv.single_action_space().clone();
        let obs_dim = observation_space.flat_dim();
        Ok(RustVecEnv { id: full_id, num_envs, obs_dim, state: Mutex::new(VecState { venv, broken: false }), observation_space, action_space })
    }

    /// The registered id.
    #[getter]
    fn id(&self) -> &'static str {
        self.id
    }

    /// Number of sub-environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// The observation space of one sub-environment as plain data.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_to_py(py, &self.observation_space)
    }

    /// The action space of one sub-environment as plain data.
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_to_py(py, &self.action_space)
    }

    /// Resets sub-environment `i` with `seeds[i]` (`None` continues its stream) and writes the
    /// observations into `obs_out` (`num_envs x obs_dim`, float32); returns the infos as a list
    /// of `(index, dict)` for the sub-environments whose info is not empty.
    #[pyo3(signature = (seeds, obs_out, merged = false))]
    fn reset<'py>(&self, py: Python<'py>, seeds: Vec<Option<u64>>, mut obs_out: PyReadwriteArray2<'py, f32>, merged: bool) -> PyResult<Bound<'py, PyAny>> {
        self.check_rows("obs_out", obs_out.shape(), self.obs_dim)?;
        let obs_out = obs_out.as_slice_mut().map_err(|_| PyValueError::new_err("obs_out must be C-contiguous"))?;
        let id = self.id;
        let state = &self.state;
        let infos = py.detach(|| {
            let mut state = lock(state);
            let res = run_guarded(id, "reset", || {
                let obs = state.venv.reset_with_seeds(&seeds)?;
                obs_out.copy_from_slice(obs);
                Ok(state.venv.infos().to_vec())
            });
            state.broken = matches!(res, Err(Failure::Panic(_)));
            res
        })?;
        infos_out(py, &infos, merged)
    }

    /// Steps every sub-environment with its row of `actions` and writes observations, rewards
    /// and flags into the given buffers; returns the non-empty infos as `(index, dict)` pairs,
    /// and in same-step mode also writes the ended episodes' last observations into `final_out`.
    ///
    /// `actions`: int64 `(num_envs,)` for a discrete space, int64 `(num_envs, k)` for a
    /// multi-discrete one, float32 `(num_envs, d)` for a box.
    #[pyo3(signature = (actions, obs_out, rewards_out, terminated_out, truncated_out, final_out = None, merged = false))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        mut obs_out: PyReadwriteArray2<'py, f32>,
        mut rewards_out: PyReadwriteArray1<'py, f64>,
        mut terminated_out: PyReadwriteArray1<'py, bool>,
        mut truncated_out: PyReadwriteArray1<'py, bool>,
        final_out: Option<PyReadwriteArray2<'py, f32>>,
        merged: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let actions = batch_actions_from_py(actions, &self.action_space, self.num_envs)?;
        self.check_rows("obs_out", obs_out.shape(), self.obs_dim)?;
        for (name, shape) in [("rewards_out", rewards_out.shape()), ("terminated_out", terminated_out.shape()), ("truncated_out", truncated_out.shape())] {
            if shape != [self.num_envs] {
                return Err(PyValueError::new_err(format!("{name} must have shape ({},), got {shape:?}", self.num_envs)));
            }
        }
        let contiguous = |name: &str| PyValueError::new_err(format!("{name} must be C-contiguous"));
        let obs_out = obs_out.as_slice_mut().map_err(|_| contiguous("obs_out"))?;
        let rewards_out = rewards_out.as_slice_mut().map_err(|_| contiguous("rewards_out"))?;
        let terminated_out = terminated_out.as_slice_mut().map_err(|_| contiguous("terminated_out"))?;
        let truncated_out = truncated_out.as_slice_mut().map_err(|_| contiguous("truncated_out"))?;
        let mut final_out = final_out;
        let final_slice = match &mut final_out {
            None => None,
            Some(arr) => {
                self.check_rows("final_out", arr.shape(), self.obs_dim)?;
                Some(arr.as_slice_mut().map_err(|_| contiguous("final_out"))?)
            }
        };
        let id = self.id;
        let state = &self.state;
        let infos = py.detach(|| {
            let mut state = lock(state);
            if state.broken {
                return Err(Failure::Broken(id));
            }
            let res = run_guarded(id, "step", || {
                state.venv.step(&actions)?;
                let venv = &state.venv;
                obs_out.copy_from_slice(venv.observations());
                rewards_out.copy_from_slice(venv.rewards());
                terminated_out.copy_from_slice(venv.terminated());
                truncated_out.copy_from_slice(venv.truncated());
                if let Some(final_slice) = final_slice {
                    final_slice.copy_from_slice(venv.final_observations());
                }
                Ok(venv.infos().to_vec())
            });
            state.broken = matches!(res, Err(Failure::Panic(_)));
            res
        })?;
        infos_out(py, &infos, merged)
    }
}

impl RustVecEnv {
    fn check_rows(&self, name: &str, shape: &[usize], dim: usize) -> PyResult<()> {
        if shape != [self.num_envs, dim] {
            return Err(PyValueError::new_err(format!("{name} must have shape ({}, {dim}), got {shape:?}", self.num_envs)));
        }
        Ok(())
    }
}

/// Builds `id` from the registry: the raw constructor wrapped in [`Checked`] with
/// `max_episode_steps`, and the registered id.
fn build(id: &str, options_json: &str, max_episode_steps: Option<u64>) -> PyResult<(&'static str, Box<dyn Env>)> {
    let reg = gomdp_registry::registry();
    let spec = reg.spec(id).map_err(to_py_err)?;
    let value: serde_json::Value =
        serde_json::from_str(options_json).map_err(|e| PyValueError::new_err(format!("options of {} are not valid JSON: {e}", spec.id)))?;
    let options = EnvOptions::from_json(value).map_err(to_py_err)?;
    let constructor = spec.constructor;
    let full_id = spec.id;
    let env = match catch_unwind(AssertUnwindSafe(|| constructor(&options))) {
        Ok(Ok(env)) => env,
        // The options are the constructor's only input: whatever it rejects is a bad value.
        Ok(Err(Error::Env(message))) => return Err(PyValueError::new_err(format!("{full_id}: {message}"))),
        Ok(Err(err)) => return Err(to_py_err(err)),
        Err(payload) => return Err(PanicError::new_err(format!("building {full_id} panicked: {}", panic_message(payload.as_ref())))),
    };
    let env: Box<dyn Env> = Box::new(Checked::new(env, max_episode_steps));
    Ok((full_id, env))
}

/// Why a call into Rust failed.
enum Failure {
    Error(Error),
    Panic(String),
    /// An earlier call panicked and no reset has followed.
    Broken(&'static str),
}

impl From<Failure> for PyErr {
    fn from(failure: Failure) -> PyErr {
        match failure {
            Failure::Error(err) => to_py_err(err),
            Failure::Panic(message) => PanicError::new_err(message),
            Failure::Broken(id) => ResetNeeded::new_err(format!("{id}: an earlier call panicked inside gomdp; call reset before stepping again")),
        }
    }
}

/// Runs `f` (an env call), catching a panic so it never unwinds into Python.
fn run_guarded<T>(id: &str, what: &str, f: impl FnOnce() -> gomdp_core::Result<T>) -> Result<T, Failure> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(res) => res.map_err(Failure::Error),
        Err(payload) => Err(Failure::Panic(format!(
            "{id}: {what} panicked inside gomdp ({}); call reset before stepping again",
            panic_message(payload.as_ref())
        ))),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_owned()
    }
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic is caught inside the lock, so the mutex is never poisoned by one; recover anyway.
    mutex.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Maps a gomdp error to the Python exception a Gymnasium user expects.
fn to_py_err(err: Error) -> PyErr {
    match err {
        Error::StepBeforeReset | Error::StepAfterEnd => ResetNeeded::new_err(err.to_string()),
        Error::ActionOutOfSpace { .. }
        | Error::NonFiniteAction { .. }
        | Error::BatchLength { .. }
        | Error::InvalidOption { .. }
        | Error::UnknownEnv { .. }
        | Error::InvalidSpace(_)
        | Error::BufferLength { .. }
        | Error::MismatchedSpaces { .. } => PyValueError::new_err(err.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

fn space_to_py<'py>(py: Python<'py>, space: &Space) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    match space {
        Space::Discrete { n } => {
            dict.set_item("kind", "discrete")?;
            dict.set_item("n", *n)?;
        }
        Space::MultiDiscrete { nvec } => {
            dict.set_item("kind", "multi_discrete")?;
            dict.set_item("nvec", nvec.clone())?;
        }
        Space::Box { low, high } => {
            dict.set_item("kind", "box")?;
            dict.set_item("low", low.clone().into_pyarray(py))?;
            dict.set_item("high", high.clone().into_pyarray(py))?;
        }
    }
    Ok(dict)
}

fn info_to_py<'py>(py: Python<'py>, info: &Info) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (key, value) in info.iter() {
        match value {
            InfoValue::Bool(b) => dict.set_item(key, *b)?,
            InfoValue::Int(i) => dict.set_item(key, *i)?,
            InfoValue::Float(x) => dict.set_item(key, *x)?,
            InfoValue::Text(s) => dict.set_item(key, s)?,
            InfoValue::Vector(v) => dict.set_item(key, v.clone().into_pyarray(py))?,
        }
    }
    Ok(dict)
}

/// The infos of a batch merged as Gymnasium's `VectorEnv._add_info` merges them: each key maps to
/// an array over the environments (bool, int64, float64, an object array of strings, or a
/// float64 matrix for vectors; typed by the first environment that reports the key) and `_key`
/// to the mask of the environments that reported it.
fn merge_infos<'py>(py: Python<'py>, infos: &[Info]) -> PyResult<Bound<'py, PyDict>> {
    let n = infos.len();
    let dict = PyDict::new(py);
    let mut keys: Vec<&'static str> = Vec::new();
    for info in infos {
        for (key, _) in info.iter() {
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    for key in keys {
        let mask: Vec<bool> = infos.iter().map(|info| info.get(key).is_some()).collect();
        let values = infos.iter().enumerate().filter_map(|(i, info)| info.get(key).map(|v| (i, v)));
        let mismatch = |value: &InfoValue| PyValueError::new_err(format!("info `{key}` mixes types across environments: {value:?}"));
        let Some((_, first)) = infos.iter().enumerate().find_map(|(i, info)| info.get(key).map(|v| (i, v))) else { continue };
        let array: Bound<'py, PyAny> = match first {
            InfoValue::Bool(_) | InfoValue::Int(_) | InfoValue::Float(_) => {
                let mut column = vec![0.0f64; n];
                for (i, value) in values {
                    column[i] = match value {
                        InfoValue::Bool(b) => f64::from(u8::from(*b)),
                        InfoValue::Int(x) => *x as f64,
                        InfoValue::Float(x) => *x,
                        other => return Err(mismatch(other)),
                    };
                }
                match first {
                    InfoValue::Bool(_) => column.iter().map(|x| *x != 0.0).collect::<Vec<bool>>().into_pyarray(py).into_any(),
                    InfoValue::Int(_) => {
                        let ints: Vec<i64> = infos.iter().map(|info| match info.get(key) {
                            Some(InfoValue::Int(x)) => *x,
                            Some(InfoValue::Bool(b)) => i64::from(*b),
                            Some(InfoValue::Float(x)) => *x as i64,
                            _ => 0,
                        }).collect();
                        ints.into_pyarray(py).into_any()
                    }
                    _ => column.into_pyarray(py).into_any(),
                }
            }
            InfoValue::Text(_) => {
                let column = PyList::empty(py);
                for info in infos {
                    match info.get(key) {
                        None => column.append(py.None())?,
                        Some(InfoValue::Text(s)) => column.append(s)?,
                        Some(other) => return Err(mismatch(other)),
                    }
                }
                let numpy = py.import("numpy")?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("dtype", numpy.getattr("object_")?)?;
                numpy.getattr("array")?.call((column,), Some(&kwargs))?
            }
            InfoValue::Vector(v) => {
                let dim = v.len();
                let mut matrix = vec![0.0f64; n * dim];
                for (i, value) in values {
                    match value {
                        InfoValue::Vector(row) if row.len() == dim => matrix[i * dim..(i + 1) * dim].copy_from_slice(row),
                        other => return Err(mismatch(other)),
                    }
                }
                matrix.into_pyarray(py).reshape([n, dim])?.into_any()
            }
        };
        dict.set_item(key, array)?;
        dict.set_item(format!("_{key}"), mask.into_pyarray(py))?;
    }
    Ok(dict)
}

/// The infos as `(index, dict)` pairs of the non-empty ones, or merged as Gymnasium does.
fn infos_out<'py>(py: Python<'py>, infos: &[Info], merged: bool) -> PyResult<Bound<'py, PyAny>> {
    if merged { Ok(merge_infos(py, infos)?.into_any()) } else { Ok(infos_to_py(py, infos)?.into_any()) }
}

fn infos_to_py<'py>(py: Python<'py>, infos: &[Info]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for (index, info) in infos.iter().enumerate() {
        if !info.is_empty() {
            list.append((index, info_to_py(py, info)?))?;
        }
    }
    Ok(list)
}

fn non_negative(value: i64, what: &str) -> PyResult<usize> {
    usize::try_from(value).map_err(|_| PyValueError::new_err(format!("{what} must be non-negative, got {value}")))
}

fn action_from_py(action: &Bound<'_, PyAny>, space: &Space) -> PyResult<Action> {
    match space {
        Space::Discrete { .. } => {
            let value: i64 = action.extract().map_err(|_| PyTypeError::new_err(format!("a {space} action must be an integer, got {}", type_name(action))))?;
            Ok(Action::Discrete(non_negative(value, "a discrete action")?))
        }
        Space::MultiDiscrete { .. } => {
            let array: PyReadonlyArray1<'_, i64> =
                action.extract().map_err(|_| PyTypeError::new_err(format!("a {space} action must be a 1-D int64 array, got {}", type_name(action))))?;
            let values = array.as_slice().map_err(|_| PyValueError::new_err("the action array must be contiguous"))?;
            Ok(Action::MultiDiscrete(values.iter().map(|v| non_negative(*v, "a multi-discrete action component")).collect::<PyResult<_>>()?))
        }
        Space::Box { .. } => {
            let array: PyReadonlyArray1<'_, f32> =
                action.extract().map_err(|_| PyTypeError::new_err(format!("a {space} action must be a 1-D float32 array, got {}", type_name(action))))?;
            let values = array.as_slice().map_err(|_| PyValueError::new_err("the action array must be contiguous"))?;
            Ok(Action::Continuous(values.to_vec()))
        }
    }
}

fn batch_actions_from_py(actions: &Bound<'_, PyAny>, space: &Space, num_envs: usize) -> PyResult<Vec<Action>> {
    let shape_error = |shape: &[usize], want: String| PyValueError::new_err(format!("actions must have shape {want} for {num_envs} environments of {space}, got {shape:?}"));
    match space {
        Space::Discrete { .. } => {
            let array: PyReadonlyArray1<'_, i64> =
                actions.extract().map_err(|_| PyTypeError::new_err(format!("actions of {space} must be a 1-D int64 array, got {}", type_name(actions))))?;
            if array.shape() != [num_envs] {
                return Err(shape_error(array.shape(), format!("({num_envs},)")));
            }
            let values = array.as_slice().map_err(|_| PyValueError::new_err("the actions array must be contiguous"))?;
            values.iter().map(|v| Ok(Action::Discrete(non_negative(*v, "a discrete action")?))).collect()
        }
        Space::MultiDiscrete { nvec } => {
            let array: PyReadonlyArray2<'_, i64> =
                actions.extract().map_err(|_| PyTypeError::new_err(format!("actions of {space} must be a 2-D int64 array, got {}", type_name(actions))))?;
            if array.shape() != [num_envs, nvec.len()] {
                return Err(shape_error(array.shape(), format!("({num_envs}, {})", nvec.len())));
            }
            let values = array.as_slice().map_err(|_| PyValueError::new_err("the actions array must be contiguous"))?;
            values
                .chunks(nvec.len().max(1))
                .map(|row| Ok(Action::MultiDiscrete(row.iter().map(|v| non_negative(*v, "a multi-discrete action component")).collect::<PyResult<_>>()?)))
                .collect()
        }
        Space::Box { low, .. } => {
            let array: PyReadonlyArray2<'_, f32> =
                actions.extract().map_err(|_| PyTypeError::new_err(format!("actions of {space} must be a 2-D float32 array, got {}", type_name(actions))))?;
            if array.shape() != [num_envs, low.len()] {
                return Err(shape_error(array.shape(), format!("({num_envs}, {})", low.len())));
            }
            let values = array.as_slice().map_err(|_| PyValueError::new_err("the actions array must be contiguous"))?;
            Ok(values.chunks(low.len().max(1)).map(|row| Action::Continuous(row.to_vec())).collect())
        }
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an unknown type".to_owned())
}
