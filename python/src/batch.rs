//! `BatchSim`: n seeded copies of one world stepped together in Rust — rotor commands in as an
//! `(n, rotors)` array, observations out as `(n, m)` — with no Python per copy per step (the
//! RotorPy-style batched interface for Monte Carlo and learning). Each copy is its own world,
//! stepped on rayon and reset on its own; or, packed (`crate::packed`), all of them one world.

use crate::convert;
use crate::packed::Packed;
use crate::simulation::hover_omega_rad_s;
use crate::world::PyWorld;
use dronecoil::io::columns::Layout;
use dronecoil::{Simulation, World};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Observation names that are not CSV columns: the body-frame specific force averaged over the
/// last `step()` (what a delta-velocity IMU reports: Δv/Δt − g, rotated into the body), and the
/// attitude quaternion (`world_from_body`).
pub const DERIVED: [&str; 7] = [
    "f_body_x_m_s2",
    "f_body_y_m_s2",
    "f_body_z_m_s2",
    "qx",
    "qy",
    "qz",
    "qw",
];

/// Where an observation comes from.
#[derive(Clone, Copy)]
pub(crate) enum Source {
    Column(usize),
    Derived(usize),
}

/// What one vehicle's observation needs between calls: its velocity at the start of the last
/// `step()` (for the specific force) and a row of its columns.
#[derive(Default)]
pub(crate) struct Probe {
    v_prev_m_s: [f64; 3],
    f_body_m_s2: [f64; 3],
    scratch: Vec<f64>,
}

impl Probe {
    /// The probe of vehicle `index` of `sim` at rest in its current state.
    pub(crate) fn new(sim: &Simulation, index: usize, g: f64) -> Self {
        let v = &sim.vehicles()[index];
        let (_, q) = sim.body_pose(v.reference_body());
        Self {
            v_prev_m_s: velocity(v),
            f_body_m_s2: rotate_inverse(q, [0.0, 0.0, g]),
            scratch: Vec::new(),
        }
    }

    /// After `dt_s` of stepping: the specific force over it.
    pub(crate) fn advanced(&mut self, sim: &Simulation, index: usize, dt_s: f64, g: f64) {
        let v = &sim.vehicles()[index];
        let vel = velocity(v);
        if dt_s > 0.0 {
            let a = [
                (vel[0] - self.v_prev_m_s[0]) / dt_s,
                (vel[1] - self.v_prev_m_s[1]) / dt_s,
                (vel[2] - self.v_prev_m_s[2]) / dt_s + g,
            ];
            let (_, q) = sim.body_pose(v.reference_body());
            self.f_body_m_s2 = rotate_inverse(q, a);
        }
        self.v_prev_m_s = vel;
    }

    /// Writes vehicle `index`'s observation into `out`.
    pub(crate) fn observe(
        &mut self,
        sim: &Simulation,
        index: usize,
        layout: &Layout,
        sources: &[Source],
        out: &mut [f64],
    ) {
        let v = &sim.vehicles()[index];
        self.scratch.clear();
        let scratch = &mut self.scratch;
        layout.visit(v, |x| scratch.push(x));
        let (_, q) = sim.body_pose(v.reference_body());
        for (o, s) in out.iter_mut().zip(sources) {
            *o = match *s {
                Source::Column(i) => self.scratch[i],
                Source::Derived(i) if i < 3 => self.f_body_m_s2[i],
                Source::Derived(i) => q[i - 3],
            };
        }
    }
}

fn velocity(v: &dronecoil::Vehicle) -> [f64; 3] {
    v.as_multirotor()
        .map_or([0.0; 3], |m| m.sample().velocity_m_s)
}

/// One copy: its simulation and its vehicle's probe.
struct Member {
    seed: u64,
    sim: Simulation,
    probe: Probe,
    /// What stopped it (with `on_error="flag"`): it is not stepped again until reset.
    error: Option<String>,
}

/// n seeded copies of a world stepped together on rayon.
#[pyclass(module = "dronecoil")]
pub struct BatchSim {
    world: World,
    copies: Vec<Member>,
    /// The packed form (`packed=True`): every copy in one world; `copies` is then empty.
    packed: Option<Packed>,
    vehicle: usize,
    name: String,
    rotors: usize,
    substeps: u32,
    layout: Layout,
    sources: Vec<Source>,
    names: Vec<String>,
    pool: rayon::ThreadPool,
    gravity_m_s2: f64,
    flag_errors: bool,
    threads: usize,
}

pub(crate) fn rotate_inverse(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    // body_from_world · v for the unit quaternion q = world_from_body = [x, y, z, w].
    let (x, y, z, w) = (-q[0], -q[1], -q[2], q[3]);
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

impl Member {
    fn new(world: &World, seed: u64, vehicle: usize, g: f64) -> dronecoil::Result<Self> {
        let w = world.with_seed(seed);
        let sim = Simulation::new(&w)?;
        let probe = Probe::new(&sim, vehicle, g);
        Ok(Self {
            seed,
            sim,
            probe,
            error: None,
        })
    }

    fn step(
        &mut self,
        vehicle: usize,
        omega: Option<&[f64]>,
        n: u32,
        g: f64,
    ) -> dronecoil::Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        let t0 = self.sim.time_s();
        if let Some(w) = omega {
            self.sim.command_rotor_speeds_at(vehicle, w)?;
        }
        for _ in 0..n {
            self.sim.step()?;
        }
        let dt = self.sim.time_s() - t0;
        self.probe.advanced(&self.sim, vehicle, dt, g);
        Ok(())
    }

    fn observe(&mut self, vehicle: usize, layout: &Layout, sources: &[Source], out: &mut [f64]) {
        self.probe.observe(&self.sim, vehicle, layout, sources, out);
    }
}

impl BatchSim {
    fn observation<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.sources.len();
        let mut out = Array2::<f64>::zeros((self.len(), m));
        let (vehicle, layout, sources) = (self.vehicle, &self.layout, &self.sources);
        if let (Some(p), Some(buf)) = (self.packed.as_mut(), out.as_slice_mut()) {
            p.observe(vehicle, layout, sources, buf);
            return out.into_pyarray(py);
        }
        if let Some(buf) = out.as_slice_mut() {
            let copies = &mut self.copies;
            if copies.len() == 1 {
                copies[0].observe(vehicle, layout, sources, buf);
                return out.into_pyarray(py);
            }
            self.pool.install(|| {
                copies
                    .par_iter_mut()
                    .zip(buf.par_chunks_mut(m.max(1)))
                    .for_each(|(c, row)| c.observe(vehicle, layout, sources, row));
            });
        }
        out.into_pyarray(py)
    }

    /// Copies.
    fn len(&self) -> usize {
        self.packed.as_ref().map_or(self.copies.len(), Packed::n)
    }

    fn copy_error(&self, i: usize, e: dronecoil::Error) -> PyErr {
        if self.packed.is_some() {
            let py_err = convert::error(e);
            return Python::attach(|py| {
                let msg = format!("packed batch: {}", py_err.value(py));
                PyErr::from_type(py_err.get_type(py), msg)
            });
        }
        let seed = self.copies.get(i).map_or(0, |c| c.seed);
        let py_err = convert::error(e);
        Python::attach(|py| {
            let msg = format!("copy {i} (seed {seed}): {}", py_err.value(py));
            PyErr::from_type(py_err.get_type(py), msg)
        })
    }
}

#[pymethods]
impl BatchSim {
    /// `n` copies of `world`, copy i seeded `seeds[i]` (default: the world's seed + i). The
    /// copies observe and command `vehicle` (default: the world's first); `columns` picks the
    /// observation (CSV column names and `f_body_*_m_s2`, `qx`…`qw`; default: every CSV
    /// column); `substeps` physics steps per `step()`; `threads` rayon threads (0: every core).
    /// A copy whose run cannot go on (a diverging state, a pack at its cut-off) raises
    /// `SimulationError` naming the copy and its seed (`on_error="raise"`), or is flagged —
    /// `failed()`, `errors()` — and left standing until it is reset (`on_error="flag"`).
    #[new]
    #[pyo3(signature = (world, n, seeds=None, vehicle=None, columns=None, substeps=1, threads=0, on_error="raise", packed=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &PyWorld,
        n: usize,
        seeds: Option<Vec<u64>>,
        vehicle: Option<String>,
        columns: Option<Vec<String>>,
        substeps: u32,
        threads: usize,
        on_error: &str,
        packed: bool,
    ) -> PyResult<Self> {
        let flag_errors = match on_error {
            "raise" => false,
            "flag" => true,
            other => {
                return Err(convert::CommandError::new_err(format!(
                    "on_error = {other:?}: expected \"raise\" or \"flag\""
                )));
            }
        };
        let world = world.inner.clone();
        if n == 0 {
            return Err(convert::CommandError::new_err("n must be at least 1"));
        }
        if substeps == 0 {
            return Err(convert::CommandError::new_err(
                "substeps must be at least 1",
            ));
        }
        let seeds = match seeds {
            Some(s) if s.len() != n => {
                return Err(convert::CommandError::new_err(format!(
                    "{} seeds for {n} copies",
                    s.len()
                )));
            }
            Some(s) => s,
            None => (0..n as u64)
                .map(|i| world.spec.seed.wrapping_add(i))
                .collect(),
        };
        let index = match &vehicle {
            Some(name) => world
                .vehicles
                .iter()
                .position(|v| &v.name == name)
                .ok_or_else(|| {
                    convert::unknown_vehicle(name, world.vehicles.iter().map(|v| v.name.as_str()))
                })?,
            None => 0,
        };
        if world.vehicles.is_empty() {
            return Err(convert::CommandError::new_err("the world has no vehicle"));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| convert::plain(e.to_string()))?;
        let g = world.spec.gravity_m_s2;
        let (copies, packed) = if packed {
            let p = Packed::new(&world, seeds, index, threads, g).map_err(convert::error)?;
            (Vec::new(), Some(p))
        } else {
            let built: Vec<dronecoil::Result<Member>> = pool.install(|| {
                seeds
                    .par_iter()
                    .map(|&s| Member::new(&world, s, index, g))
                    .collect()
            });
            let copies = built
                .into_iter()
                .collect::<dronecoil::Result<Vec<_>>>()
                .map_err(convert::error)?;
            (copies, None)
        };
        let first = match &packed {
            Some(p) => &p.sim,
            None => &copies[0].sim,
        };
        let v = &first.vehicles()[index];
        let layout = Layout::of(v);
        let names: Vec<String> = match columns {
            Some(c) => c,
            None => layout.names().to_vec(),
        };
        let sources = names
            .iter()
            .map(|n| {
                if let Some(i) = layout.names().iter().position(|c| c == n) {
                    Ok(Source::Column(i))
                } else if let Some(i) = DERIVED.iter().position(|c| c == n) {
                    Ok(Source::Derived(i))
                } else {
                    Err(convert::CommandError::new_err(format!(
                        "no observation `{n}` (the vehicle's columns: {}; and {})",
                        layout.names().join(", "),
                        DERIVED.join(", ")
                    )))
                }
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            name: world.vehicles[index].name.clone(),
            rotors: v.rotors().len(),
            world,
            copies,
            packed,
            vehicle: index,
            substeps,
            layout,
            sources,
            names,
            pool,
            gravity_m_s2: g,
            flag_errors,
            threads,
        })
    }

    /// Steps every copy `substeps` physics steps, copy i on the rotor speed references
    /// `actions[i]` (rad/s; `None`: the vehicles' own controllers), and returns the
    /// observation `(n, len(columns))`.
    #[pyo3(signature = (actions=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.len();
        let view = match &actions {
            Some(a) => {
                let shape = a.shape();
                if shape != [n, self.rotors] {
                    return Err(convert::CommandError::new_err(format!(
                        "actions of shape {shape:?}, expected [{n}, {}] (copies, rotors)",
                        self.rotors
                    )));
                }
                Some(a.as_array())
            }
            None => None,
        };
        // Row-major, whatever the array's strides.
        let flat: Option<Vec<f64>> = view.map(|v| v.iter().copied().collect());
        let r_n = self.rotors;
        let (vehicle, substeps, g) = (self.vehicle, self.substeps, self.gravity_m_s2);
        if let Some(p) = self.packed.as_mut() {
            let actions = flat.as_deref().map(|f| (f, r_n));
            let r = py.detach(|| p.step(vehicle, actions, substeps, g));
            match r {
                Err(e) if self.flag_errors => p.error = Some(e.to_string()),
                Err(e) => return Err(self.copy_error(0, e)),
                Ok(()) => {}
            }
            return Ok(self.observation(py));
        }
        let copies = &mut self.copies;
        let pool = &self.pool;
        let flag = self.flag_errors;
        let one = |(i, c): (usize, &mut Member)| {
            let w = flat.as_ref().map(|f| &f[i * r_n..(i + 1) * r_n]);
            match c.step(vehicle, w, substeps, g) {
                Err(e) if flag => {
                    c.error = Some(e.to_string());
                    Ok(())
                }
                r => r.map_err(|e| (i, e)),
            }
        };
        let r: Result<(), (usize, dronecoil::Error)> = if copies.len() == 1 {
            // One copy: on the caller's thread (no hand-over to the pool).
            copies.iter_mut().enumerate().try_for_each(one)
        } else {
            py.detach(|| pool.install(|| copies.par_iter_mut().enumerate().try_for_each(one)))
        };
        if let Err((i, e)) = r {
            return Err(self.copy_error(i, e));
        }
        Ok(self.observation(py))
    }

    /// The observation now, `(n, len(columns))`.
    fn observe<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.observation(py)
    }

    /// Rebuilds copies `indices` (default: all) from the world, seeded `seeds` (default: the
    /// seeds they had), flies each `warmup_steps` physics steps on its own controller (so that
    /// its estimator and motors have settled), and returns the observation of every copy.
    #[pyo3(signature = (indices=None, seeds=None, warmup_steps=0))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        indices: Option<Vec<usize>>,
        seeds: Option<Vec<u64>>,
        warmup_steps: u32,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.len();
        let indices = indices.unwrap_or_else(|| (0..n).collect());
        if let Some(i) = indices.iter().find(|i| **i >= n) {
            return Err(convert::CommandError::new_err(format!(
                "no copy {i} of {n}"
            )));
        }
        let seeds = match seeds {
            Some(s) if s.len() != indices.len() => {
                return Err(convert::CommandError::new_err(format!(
                    "{} seeds for {} copies",
                    s.len(),
                    indices.len()
                )));
            }
            Some(s) => s,
            None => indices.iter().map(|&i| self.seeds()[i]).collect(),
        };
        if let Some(p) = &self.packed {
            let mut all: Vec<usize> = indices.clone();
            all.sort_unstable();
            all.dedup();
            if all.len() != n {
                return Err(convert::CommandError::new_err(
                    "a packed batch shares one clock: reset all its copies together",
                ));
            }
            let mut new_seeds = p.seeds.clone();
            for (&i, &s) in indices.iter().zip(&seeds) {
                new_seeds[i] = s;
            }
            let (world, vehicle, g, threads) =
                (&self.world, self.vehicle, self.gravity_m_s2, self.threads);
            let mut fresh = py
                .detach(|| Packed::new(world, new_seeds, vehicle, threads, g))
                .map_err(convert::error)?;
            if warmup_steps > 0 {
                fresh
                    .step(vehicle, None, warmup_steps, g)
                    .map_err(convert::error)?;
            }
            self.packed = Some(fresh);
            return Ok(self.observation(py));
        }
        let (world, vehicle, g) = (&self.world, self.vehicle, self.gravity_m_s2);
        let built: Vec<dronecoil::Result<Member>> = py.detach(|| {
            self.pool.install(|| {
                seeds
                    .par_iter()
                    .map(|&s| {
                        let mut m = Member::new(world, s, vehicle, g)?;
                        if warmup_steps > 0 {
                            m.step(vehicle, None, warmup_steps, g)?;
                        }
                        Ok(m)
                    })
                    .collect()
            })
        });
        for (&i, c) in indices.iter().zip(built) {
            self.copies[i] = c.map_err(convert::error)?;
        }
        Ok(self.observation(py))
    }

    /// Whether each copy has stopped on an error (`on_error="flag"`).
    fn failed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let f: Vec<bool> = match &self.packed {
            Some(p) => vec![p.error.is_some(); p.n()],
            None => self.copies.iter().map(|c| c.error.is_some()).collect(),
        };
        PyArray1::from_vec(py, f)
    }

    /// What stopped each copy (`None`: running).
    fn errors(&self) -> Vec<Option<String>> {
        match &self.packed {
            Some(p) => vec![p.error.clone(); p.n()],
            None => self.copies.iter().map(|c| c.error.clone()).collect(),
        }
    }

    /// The observation's names, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Copies.
    #[getter]
    fn n(&self) -> usize {
        self.len()
    }

    /// The commanded vehicle's rotor count.
    #[getter]
    fn rotors(&self) -> usize {
        self.rotors
    }

    /// The commanded vehicle's name.
    #[getter]
    fn vehicle(&self) -> &str {
        &self.name
    }

    /// Physics steps per `step()`.
    #[getter]
    fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Each copy's seed.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        match &self.packed {
            Some(p) => p.seeds.clone(),
            None => self.copies.iter().map(|c| c.seed).collect(),
        }
    }

    /// Each copy's simulated time, s.
    fn time_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = match &self.packed {
            Some(p) => vec![p.sim.time_s(); p.n()],
            None => self.copies.iter().map(|c| c.sim.time_s()).collect(),
        };
        PyArray1::from_vec(py, t)
    }

    /// Contact episodes so far in each copy (a vehicle touching the ground, a pad's housing,
    /// a static box or another vehicle).
    fn contact_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let c: Vec<u64> = match &self.packed {
            Some(p) => p.contact_counts(),
            None => self
                .copies
                .iter()
                .map(|c| c.sim.contact_count() as u64)
                .collect(),
        };
        PyArray1::from_vec(py, c)
    }

    /// The commanded vehicle's hover rotor speed out of ground effect, rad/s.
    fn hover_omega_rad_s(&self) -> f64 {
        match &self.packed {
            Some(p) => hover_omega_rad_s(&self.world, &p.sim, self.vehicle),
            None => hover_omega_rad_s(&self.world, &self.copies[0].sim, self.vehicle),
        }
    }

    /// Where each copy's origin lies, m `(n, 3)`: its positions are in the packed world (zeros
    /// for independent copies).
    fn offsets_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.len();
        let rows: Vec<[f64; 3]> = match &self.packed {
            Some(p) => p.offsets_m.clone(),
            None => vec![[0.0; 3]; n],
        };
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        let a = Array2::from_shape_vec((n, 3), flat).unwrap_or_else(|_| Array2::zeros((n, 3)));
        a.into_pyarray(py)
    }

    /// Whether the copies are packed into one world (`packed=True`).
    #[getter]
    fn packed(&self) -> bool {
        self.packed.is_some()
    }

    /// The distance between neighbouring copies of a packed batch, m (`None`: independent).
    #[getter]
    fn spacing_m(&self) -> Option<f64> {
        self.packed.as_ref().map(Packed::spacing)
    }

    fn __repr__(&self) -> String {
        format!(
            "BatchSim(n={}, vehicle={:?}, substeps={}, columns={}, packed={})",
            self.len(),
            self.name,
            self.substeps,
            self.names.len(),
            self.packed.is_some()
        )
    }
}
