//! The PyO3 classes behind `photonav` (built only with the `python` feature). They take
//! and return NumPy arrays, release the GIL while Rust works, and turn every [`Error`] into
//! a Python exception carrying its message: `OSError` for a file that cannot be read,
//! `ValueError` for everything else. The Gymnasium classes themselves are Python
//! (`python/photonav/`), thin over these.

use crate::actor::act_batch;
use crate::error::{Error, invalid};
use crate::laser::Laser;
use crate::render;
use crate::source;
use crate::vec_env::{Autoreset, Info, ResetSpec, VecEnv, checked_action, reset_env};
use navsim::geometry::Vec2;
use navsim::{Env, Pose, Scenario};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use snn::SpikingActor;
use std::path::PathBuf;

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        if e.is_io() {
            PyOSError::new_err(e.to_string())
        } else {
            PyValueError::new_err(e.to_string())
        }
    }
}

fn shape_err(what: &str, msg: String) -> PyErr {
    PyValueError::new_err(format!("{what}: {msg}"))
}

/// Parses the Python side's `json.dumps(overrides)`.
fn overrides(json: &str) -> Result<toml::Table, Error> {
    serde_json::from_str::<toml::Table>(json).map_err(|e| {
        invalid(format!(
            "scenario overrides {json}: {e} (give tables of numbers, strings, booleans and lists)"
        ))
    })
}

fn load(scenario: &str, overrides_json: &str) -> Result<Scenario, Error> {
    source::load(scenario, &overrides(overrides_json)?)
}

/// Lower and upper bounds of an observation: sectors in `[range_min, range_max]`, goal
/// distance in `[0, arena diagonal + max_steps·dt·1 m/s]` (start and goal lie in the arena
/// and the robot moves at most 1 m/s), heading error in `[-π, π]`, v in `[0, 1]`,
/// ω in `[-1, 1]`.
fn obs_bounds(sc: &Scenario, history: usize) -> (Vec<f64>, Vec<f64>) {
    let l = &sc.spec.lidar;
    let (lo, hi) = sc.bounds;
    let reach = (hi - lo).norm() + sc.spec.episode.max_steps as f64 * sc.spec.robot.dt;
    let pi = std::f64::consts::PI;
    let mut low = vec![l.range_min; l.sectors];
    let mut high = vec![l.range_max; l.sectors];
    low.extend([0.0, -pi, 0.0, -1.0]);
    high.extend([reach, pi, 1.0, 1.0]);
    // Each earlier scan's sectors have the present ones' bounds.
    low.extend(std::iter::repeat_n(l.range_min, history * l.sectors));
    high.extend(std::iter::repeat_n(l.range_max, history * l.sectors));
    (low, high)
}

fn info_dict<'py>(py: Python<'py>, info: &Info) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pose", PyArray1::from_slice(py, &info.pose))?;
    d.set_item("goal", PyArray1::from_slice(py, &info.goal))?;
    d.set_item("min_reading", info.min_reading)?;
    d.set_item("reached", info.reached)?;
    d.set_item("collided", info.collided)?;
    d.set_item("steps", info.steps)?;
    Ok(d)
}

/// Infos of n worlds as arrays: `pose [n, 3]`, `goal [n, 2]`, `min_reading`, `reached`,
/// `collided`, `steps` `[n]`.
fn info_arrays<'py>(py: Python<'py>, infos: &[Info]) -> PyResult<Bound<'py, PyDict>> {
    let n = infos.len();
    let d = PyDict::new(py);
    let pose: Vec<f64> = infos.iter().flat_map(|i| i.pose).collect();
    let goal: Vec<f64> = infos.iter().flat_map(|i| i.goal).collect();
    d.set_item("pose", array2(py, pose, n, 3)?)?;
    d.set_item("goal", array2(py, goal, n, 2)?)?;
    let col = |f: fn(&Info) -> f64| infos.iter().map(f).collect::<Vec<f64>>();
    d.set_item(
        "min_reading",
        PyArray1::from_vec(py, col(|i| i.min_reading)),
    )?;
    let flag = |f: fn(&Info) -> bool| infos.iter().map(f).collect::<Vec<bool>>();
    d.set_item("reached", PyArray1::from_vec(py, flag(|i| i.reached)))?;
    d.set_item("collided", PyArray1::from_vec(py, flag(|i| i.collided)))?;
    let steps: Vec<i64> = infos.iter().map(|i| i.steps as i64).collect();
    d.set_item("steps", PyArray1::from_vec(py, steps))?;
    Ok(d)
}

fn array2<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    Array2::from_shape_vec((rows, cols), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

fn array3<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    shape: (usize, usize, usize),
) -> PyResult<Bound<'_, PyArray3<T>>> {
    Array3::from_shape_vec(shape, v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

fn frame<'py>(py: Python<'py>, f: render::Frame) -> PyResult<Bound<'py, PyArray3<u8>>> {
    array3(py, f.rgb, (f.height, f.width, 3))
}

fn check_long_side(long_side: usize) -> Result<(), Error> {
    if (16..=4096).contains(&long_side) {
        Ok(())
    } else {
        Err(invalid(format!(
            "render size {long_side}: must be 16 to 4096 pixels"
        )))
    }
}

fn placement(
    start: Option<[f64; 3]>,
    goal: Option<[f64; 2]>,
) -> Result<Option<(Pose, Vec2)>, Error> {
    match (start, goal) {
        (Some(s), Some(g)) => {
            if s.iter().chain(&g).any(|v| !v.is_finite()) {
                return Err(invalid(format!(
                    "options start = {s:?}, goal = {g:?}: must be finite numbers"
                )));
            }
            Ok(Some((Pose::new(s[0], s[1], s[2]), Vec2::new(g[0], g[1]))))
        }
        (None, None) => Ok(None),
        _ => Err(invalid(
            "options: give both \"start\" [x, y, yaw] and \"goal\" [x, y], or neither",
        )),
    }
}

/// One world: `navsim::Env` plus the path drawn by `render`.
#[pyclass(name = "Env", module = "photonav._photonav")]
pub struct PyEnv {
    scenario: Scenario,
    env: Env,
    path: Vec<[f64; 2]>,
}

#[pymethods]
impl PyEnv {
    /// A world of `scenario` (path or bundled name) with `overrides_json` merged in, whose
    /// observations carry `obs_history` earlier scans.
    #[new]
    #[pyo3(signature = (scenario, overrides_json = "{}", obs_history = 0))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        overrides_json: &str,
        obs_history: usize,
    ) -> PyResult<Self> {
        let scenario = py.detach(|| load(scenario, overrides_json))?;
        let mut env = Env::new(scenario.clone(), 0);
        env.set_history(obs_history).map_err(Error::from)?;
        Ok(PyEnv {
            scenario,
            env,
            path: Vec::new(),
        })
    }

    /// Length of an observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// `(low, high)` of an observation.
    fn obs_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = obs_bounds(&self.scenario, self.env.history());
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// Steps after which an episode is truncated.
    #[getter]
    fn max_steps(&self) -> usize {
        self.scenario.spec.episode.max_steps
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.scenario.spec.robot.dt
    }

    /// Where the scenario came from (with the override keys).
    #[getter]
    fn source(&self) -> String {
        self.scenario.source.clone()
    }

    /// Starts an episode: `seed` re-creates the random generator; `start`/`goal` fix the
    /// episode (random boxes placed only if `random_boxes`); `task` runs the `[task]`.
    /// Returns `(obs, info)`.
    #[pyo3(signature = (seed = None, start = None, goal = None, random_boxes = true, task = false))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        start: Option<[f64; 3]>,
        goal: Option<[f64; 2]>,
        random_boxes: bool,
        task: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let spec = ResetSpec {
            seed,
            start_goal: placement(start, goal)?,
            random_boxes,
            task,
        };
        let (env, scenario) = (&mut self.env, &self.scenario);
        py.detach(|| reset_env(env, scenario, &spec))?;
        let p = self.env.pose();
        self.path.clear();
        self.path.push([p.x, p.y]);
        let info = Info::of(&self.env, None);
        Ok((
            PyArray1::from_slice(py, self.env.obs()),
            info_dict(py, &info)?,
        ))
    }

    /// One control step. Returns `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        a0: f64,
        a1: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let a = checked_action(&[a0, a1], "action")?;
        let env = &mut self.env;
        let o = py.detach(|| env.step(a));
        let p = self.env.pose();
        self.path.push([p.x, p.y]);
        let info = Info::of(&self.env, Some(o));
        Ok((
            PyArray1::from_slice(py, self.env.obs()),
            o.reward,
            o.terminated,
            o.truncated,
            info_dict(py, &info)?,
        ))
    }

    /// The world as an RGB array `[height, width, 3]` whose longer side is `long_side`.
    #[pyo3(signature = (long_side = 400))]
    fn render<'py>(&self, py: Python<'py>, long_side: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        check_long_side(long_side)?;
        let f = py.detach(|| render::draw(&self.env, &self.path, long_side));
        frame(py, f)
    }
}

/// Most worlds in one vector env: far beyond any core count, and a typo like `10**9` gets a
/// message instead of an allocation abort.
const MAX_ENVS: usize = 65_536;

/// n worlds stepped across threads ([`VecEnv`]).
#[pyclass(name = "VecEnv", module = "photonav._photonav")]
pub struct PyVecEnv {
    inner: VecEnv,
}

#[pymethods]
impl PyVecEnv {
    /// `n` worlds of `scenario`; `autoreset_mode` is `NextStep`, `SameStep` or `Disabled`;
    /// observations carry `obs_history` earlier scans.
    #[new]
    #[pyo3(signature = (n, scenario, overrides_json = "{}", autoreset_mode = "NextStep", obs_history = 0))]
    fn new(
        py: Python<'_>,
        n: usize,
        scenario: &str,
        overrides_json: &str,
        autoreset_mode: &str,
        obs_history: usize,
    ) -> PyResult<Self> {
        if !(1..=MAX_ENVS).contains(&n) {
            return Err(invalid(format!("num_envs = {n}: must be 1 to {MAX_ENVS}")).into());
        }
        let mode = Autoreset::from_name(autoreset_mode)?;
        let scenario = py.detach(|| load(scenario, overrides_json))?;
        let mut inner = VecEnv::new(scenario, n, mode);
        inner.set_history(obs_history)?;
        Ok(PyVecEnv { inner })
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Length of an observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// `(low, high)` of one observation.
    fn obs_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = obs_bounds(self.inner.scenario(), self.inner.history());
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// Resets the worlds where `mask` is true (all without a mask): world i with `seeds[i]`
    /// (None: continue its generator), at `starts[i]`/`goals[i]` if given. Returns
    /// `(obs [n, d], infos)`; rows of worlds left alone hold their current observation.
    #[pyo3(signature = (seeds, mask = None, starts = None, goals = None, random_boxes = true, task = false))]
    #[allow(clippy::too_many_arguments)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        mask: Option<Vec<bool>>,
        starts: Option<PyReadonlyArray2<'py, f64>>,
        goals: Option<PyReadonlyArray2<'py, f64>>,
        random_boxes: bool,
        task: bool,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let n = self.inner.len();
        let rows = |a: &Option<PyReadonlyArray2<'py, f64>>,
                    w: usize,
                    name: &str|
         -> PyResult<Option<Vec<f64>>> {
            match a {
                None => Ok(None),
                Some(a) => {
                    if a.shape() != [n, w] {
                        return Err(shape_err(
                            name,
                            format!("shape {:?}, expected [{n}, {w}]", a.shape()),
                        ));
                    }
                    Ok(Some(a.as_array().iter().copied().collect()))
                }
            }
        };
        let starts = rows(&starts, 3, "options[\"start\"]")?;
        let goals = rows(&goals, 2, "options[\"goal\"]")?;
        if seeds.len() != n || mask.as_ref().is_some_and(|m| m.len() != n) {
            return Err(shape_err(
                "reset",
                format!("seeds and reset_mask need {n} entries"),
            ));
        }
        let mut specs = Vec::with_capacity(n);
        for i in 0..n {
            if mask.as_ref().is_some_and(|m| !m[i]) {
                specs.push(None);
                continue;
            }
            let s = starts
                .as_ref()
                .map(|v| [v[3 * i], v[3 * i + 1], v[3 * i + 2]]);
            let g = goals.as_ref().map(|v| [v[2 * i], v[2 * i + 1]]);
            specs.push(Some(ResetSpec {
                seed: seeds[i],
                start_goal: placement(s, g)?,
                random_boxes,
                task,
            }));
        }
        let inner = &mut self.inner;
        let batch = py.detach(|| inner.reset(&specs))?;
        let d = self.inner.obs_dim();
        let infos: Vec<Info> = batch.records.iter().map(|r| r.info).collect();
        Ok((array2(py, batch.obs, n, d)?, info_arrays(py, &infos)?))
    }

    /// Steps every world with `actions [n, 2]`. Returns `(obs, rewards, terminated,
    /// truncated, infos, autoreset, final_obs, final_mask, final_infos)`: `autoreset` marks
    /// next-step resets; `final_*` are the same-step mode's last observations of the
    /// episodes that ended, where `final_mask` is true.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.inner.len();
        if actions.shape() != [n, 2] {
            return Err(shape_err(
                "actions",
                format!("shape {:?}, expected [{n}, 2]", actions.shape()),
            ));
        }
        let a: Vec<f64> = actions.as_array().iter().copied().collect();
        let inner = &mut self.inner;
        let b = py.detach(|| inner.step(&a))?;
        let d = self.inner.obs_dim();
        let r = &b.records;
        let infos: Vec<Info> = r.iter().map(|x| x.info).collect();
        let finals: Vec<Info> = r.iter().map(|x| x.final_info.unwrap_or_default()).collect();
        Ok((
            array2(py, b.obs, n, d)?,
            PyArray1::from_vec(py, r.iter().map(|x| x.reward).collect()),
            PyArray1::from_vec(py, r.iter().map(|x| x.terminated).collect()),
            PyArray1::from_vec(py, r.iter().map(|x| x.truncated).collect()),
            info_arrays(py, &infos)?,
            PyArray1::from_vec(py, r.iter().map(|x| x.autoreset).collect()),
            array2(py, b.final_obs, n, d)?,
            PyArray1::from_vec(py, r.iter().map(|x| x.final_info.is_some()).collect()),
            info_arrays(py, &finals)?,
        ))
    }

    /// World `i` as an RGB array (no path is kept for vector worlds).
    #[pyo3(signature = (i, long_side = 400))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        long_side: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        check_long_side(long_side)?;
        let env =
            self.inner.envs().get(i).ok_or_else(|| {
                invalid(format!("world {i}: there are {} worlds", self.inner.len()))
            })?;
        let f = py.detach(|| render::draw(env, &[], long_side));
        frame(py, f)
    }
}

/// The spiking Actor of a model file.
#[pyclass(name = "Actor", module = "photonav._photonav")]
pub struct PyActor {
    actor: SpikingActor,
    path: String,
}

#[pymethods]
impl PyActor {
    /// Loads a model file (safetensors, as written by `photonav train`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let actor = py
            .detach(|| SpikingActor::load(&path))
            .map_err(Error::from)?;
        Ok(PyActor {
            actor,
            path: path.display().to_string(),
        })
    }

    /// The file it came from.
    #[getter]
    fn path(&self) -> String {
        self.path.clone()
    }

    /// Time steps T per control step.
    #[getter]
    fn steps(&self) -> usize {
        self.actor.config.steps
    }

    /// Layer-2 width (the lasers).
    #[getter]
    fn h2(&self) -> usize {
        self.actor.config.h2
    }

    /// Raw observation values the Actor reads: 24, plus 20 per earlier scan of its
    /// observation history.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.actor.config.obs_dim()
    }

    /// The model file's metadata (every setting of the Actor).
    fn metadata(&self) -> std::collections::BTreeMap<String, String> {
        self.actor.metadata()
    }

    /// `obs [B, 24]` float32 → `(actions [B, 2], layer-2 currents [B, T, h2], spikes [B, T, h2])`.
    #[allow(clippy::type_complexity)]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray3<f32>>,
        Bound<'py, PyArray3<bool>>,
    )> {
        let shape = obs.shape().to_vec();
        let d = self.actor.config.obs_dim();
        if shape[1] != d {
            return Err(shape_err(
                "obs",
                format!("shape {shape:?}, expected [batch, {d}] (or [{d}])"),
            ));
        }
        let o: Vec<f32> = obs.as_array().iter().copied().collect();
        let actor = &mut self.actor;
        let t = py.detach(|| act_batch(actor, &o, shape[0]))?;
        let shape3 = (t.batch, t.steps, t.h2);
        Ok((
            array2(py, t.actions, t.batch, 2)?,
            array3(py, t.currents, shape3)?,
            array3(py, t.spikes, shape3)?,
        ))
    }
}

/// The co-inference laser array ([`Laser`]).
#[pyclass(name = "LaserArray", module = "photonav._photonav")]
pub struct PyLaser {
    laser: Laser,
}

#[pymethods]
impl PyLaser {
    /// `channels` calibrated lasers under `noise` (`none`, `paper`, `lab` or a TOML file).
    #[new]
    #[pyo3(signature = (channels = 128, noise = "none", seed = 0, period_ns = 10.0))]
    fn new(
        py: Python<'_>,
        channels: usize,
        noise: &str,
        seed: u64,
        period_ns: f64,
    ) -> PyResult<Self> {
        let laser = py.detach(|| Laser::new(channels, noise, seed, period_ns))?;
        Ok(PyLaser { laser })
    }

    /// Number of lasers.
    #[getter]
    fn channels(&self) -> usize {
        self.laser.channels()
    }

    /// The noise preset or file.
    #[getter]
    fn noise(&self) -> String {
        self.laser.noise.clone()
    }

    /// Input at which each laser fires from rest (noiseless).
    fn thresholds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_vec(self.laser.thresholds()).into_pyarray(py)
    }

    /// `currents [samples, channels]` → spikes `[samples, channels]` (bool).
    fn drive<'py>(
        &self,
        py: Python<'py>,
        currents: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let shape = currents.shape().to_vec();
        let c = self.laser.channels();
        if shape[1] != c {
            return Err(shape_err(
                "currents",
                format!("shape {shape:?}, expected [samples, {c}]"),
            ));
        }
        let u: Vec<f64> = currents.as_array().iter().copied().collect();
        let laser = &self.laser;
        let s = py.detach(|| laser.drive(&u, shape[0]))?;
        array2(py, s, shape[0], c)
    }
}

/// The extension module `photonav._photonav`.
#[pymodule]
fn _photonav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_class::<PyVecEnv>()?;
    m.add_class::<PyActor>()?;
    m.add_class::<PyLaser>()?;
    let names: Vec<&str> = source::BUNDLED.iter().map(|(n, _)| *n).collect();
    m.add("BUNDLED_SCENARIOS", names)?;
    Ok(())
}
