//! Batched simulation: [`BatchSim`], n seeded copies of one world stepped together — rotor
//! commands in as one row-major `n × rotors` slice, observations out as `n × m` — for Monte
//! Carlo studies and learning (the Python package's `BatchSim` is this, with NumPy arrays).
//!
//! The copies are either independent (each its own world at its seed, stepped in parallel on
//! rayon, reset one by one: `independent`) or packed (side by side in one rapier world,
//! [`spacing_m`] apart, one clock: `packed`). Their observation (`observe`) is the commanded
//! vehicle's CSV columns and the [`DERIVED`] values, by name. A copy that cannot go on is
//! handled by the batch's [`OnError`] policy. Nothing in [`BatchSim::step`] or
//! [`BatchSim::observe_into`] allocates.
//!
//! ```no_run
//! use dronecoil::World;
//! use dronecoil::batch::{BatchOptions, BatchSim, OnError};
//! let world = World::load("worlds/pad_hover.toml".as_ref())?;
//! let mut batch = BatchSim::new(
//!     &world,
//!     BatchOptions { n: 8, substeps: 10, on_error: OnError::Flag, ..BatchOptions::default() },
//! )?;
//! let omega = vec![batch.hover_omega_rad_s(); batch.len() * batch.rotors()];
//! for _ in 0..100 {
//!     batch.step(Some(&omega))?;
//! }
//! let (m, z) = (batch.columns().len(), batch.columns().iter().position(|c| c == "z_m"));
//! let heights: Vec<f64> = batch.observe().chunks(m).map(|r| r[z.unwrap_or(0)]).collect();
//! # let _ = heights;
//! # Ok::<(), dronecoil::Error>(())
//! ```

mod independent;
mod observe;
mod options;
mod packed;

pub use observe::DERIVED;
pub use options::{BatchOptions, OnError};
pub use packed::{CLEARANCE_M, spacing_m};

use crate::config::world::World;
use crate::error::{Error, Result};
use crate::io::columns::Layout;
use crate::sim::Simulation;
use independent::Independent;
use observe::Source;
use packed::Packed;

/// The copies, in one of the two forms.
enum Form {
    Independent(Independent),
    /// Boxed: a simulation is large, and a batch holds one either way.
    Packed(Box<Packed>),
}

/// n seeded copies of one world stepped together, each flying one commanded vehicle on its own
/// controller or on per-copy rotor speed commands, observed as one `n × m` row-major array.
pub struct BatchSim {
    world: World,
    form: Form,
    seeds: Vec<u64>,
    /// Where each copy's origin lies, m (zeros for independent copies).
    offsets_m: Vec<[f64; 3]>,
    /// The commanded vehicle's index in the world.
    vehicle: usize,
    rotors: usize,
    substeps: u32,
    threads: usize,
    on_error: OnError,
    layout: Layout,
    sources: Vec<Source>,
    names: Vec<String>,
    /// The reused buffer of [`Self::observe`].
    buffer: Vec<f64>,
}

fn batch_error(message: impl Into<String>) -> Error {
    Error::Batch {
        message: message.into(),
    }
}

impl BatchSim {
    /// `options.n` copies of `world`, copy i seeded `options.seeds[i]` (default: the world's
    /// seed + i), each built at rest in hover trim. Refused with [`Error::Batch`]: no copies, no
    /// substeps, a seed count other than `n`, a vehicle or observation name the world does not
    /// have; with [`Error::Invalid`]: a packed batch of a world with a bench.
    pub fn new(world: &World, options: BatchOptions) -> Result<Self> {
        let BatchOptions {
            n,
            seeds,
            vehicle,
            columns,
            substeps,
            threads,
            on_error,
            packed,
        } = options;
        if n == 0 {
            return Err(batch_error("n must be at least 1"));
        }
        if substeps == 0 {
            return Err(batch_error("substeps must be at least 1"));
        }
        let seeds = match seeds {
            Some(s) if s.len() != n => {
                return Err(batch_error(format!("{} seeds for {n} copies", s.len())));
            }
            Some(s) => s,
            None => (0..n as u64)
                .map(|i| world.spec.seed.wrapping_add(i))
                .collect(),
        };
        if world.vehicles.is_empty() {
            return Err(batch_error("the world has no vehicle"));
        }
        let index = match &vehicle {
            Some(name) => world
                .vehicles
                .iter()
                .position(|v| &v.name == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = world.vehicles.iter().map(|v| v.name.as_str()).collect();
                    batch_error(format!("no vehicle `{name}` (known: {})", known.join(", ")))
                })?,
            None => 0,
        };
        let form = if packed {
            Form::Packed(Box::new(Packed::new(world, &seeds, index, threads)?))
        } else {
            Form::Independent(Independent::new(world, &seeds, index, threads)?)
        };
        let offsets_m = match &form {
            Form::Packed(p) => p.offsets_m.clone(),
            Form::Independent(_) => vec![[0.0; 3]; n],
        };
        let (sim, k) = first(&form);
        let v = &sim.vehicles()[k];
        let layout = Layout::of(v);
        let rotors = v.rotors().len();
        let names = columns.unwrap_or_else(|| layout.names().to_vec());
        let sources = observe::sources(&layout, &names)?;
        Ok(Self {
            world: world.clone(),
            form,
            seeds,
            offsets_m,
            vehicle: index,
            rotors,
            substeps,
            threads,
            on_error,
            layout,
            sources,
            buffer: vec![0.0; n * names.len()],
            names,
        })
    }

    /// Steps every running copy [`Self::substeps`] physics steps, copy i on the rotor speed
    /// references `actions[i·rotors .. (i+1)·rotors]` (rad/s, row-major `n × rotors`, rotors in
    /// the model's order; `None`: the vehicles' own controllers). A commanded copy stays on its
    /// commands until reset. A copy whose step fails is handled by the [`OnError`] policy:
    /// [`Error::InBatch`] naming it (the first met), or flagged. Refused with [`Error::Batch`]:
    /// `actions` of another length (nothing is stepped).
    pub fn step(&mut self, actions: Option<&[f64]>) -> Result<()> {
        let n = self.len();
        if let Some(a) = actions
            && a.len() != n * self.rotors
        {
            return Err(batch_error(format!(
                "{} rotor speeds for {n} copies of {} rotors (expected {})",
                a.len(),
                self.rotors,
                n * self.rotors
            )));
        }
        let (rotors, substeps, on_error) = (self.rotors, self.substeps, self.on_error);
        match &mut self.form {
            Form::Independent(c) => {
                c.step(actions, rotors, substeps, on_error)
                    .map_err(|(i, e)| Error::InBatch {
                        copy: Some((i, self.seeds.get(i).copied().unwrap_or_default())),
                        cause: Box::new(e),
                    })
            }
            Form::Packed(p) => {
                p.step(actions, rotors, substeps, on_error)
                    .map_err(|e| Error::InBatch {
                        copy: None,
                        cause: Box::new(e),
                    })
            }
        }
    }

    /// Writes the observation now into `out`: `n` rows of [`Self::columns`]`.len()` values,
    /// row-major, in the columns' units. Refused with [`Error::Batch`]: `out` of another length.
    pub fn observe_into(&mut self, out: &mut [f64]) -> Result<()> {
        let want = self.len() * self.names.len();
        if out.len() != want {
            return Err(batch_error(format!(
                "an observation buffer of {} values, expected {want} ({} copies × {} columns)",
                out.len(),
                self.len(),
                self.names.len()
            )));
        }
        let (layout, sources) = (&self.layout, &self.sources);
        match &mut self.form {
            Form::Independent(c) => c.observe(layout, sources, out),
            Form::Packed(p) => p.observe(layout, sources, out),
        }
        Ok(())
    }

    /// The observation now, as [`Self::observe_into`] writes it (in a buffer the batch reuses).
    pub fn observe(&mut self) -> &[f64] {
        let mut buffer = std::mem::take(&mut self.buffer);
        // The buffer is sized at construction: this cannot be refused.
        let _ = self.observe_into(&mut buffer);
        self.buffer = buffer;
        &self.buffer
    }

    /// Rebuilds copies `indices` from the world, seeded `seeds` (one per index; `None`: the
    /// seeds they had), flies each `warmup_steps` physics steps on its own controller (so that
    /// its estimator and motors have settled) and clears their failure: a rebuilt copy is back
    /// on its own controller, at t = `warmup_steps` × dt. A packed batch shares one clock: `indices` must name
    /// every copy. Refused with [`Error::Batch`]: an index ≥ n, a seed count other than
    /// `indices.len()`, a packed batch not reset whole (nothing changes).
    pub fn reset(
        &mut self,
        indices: &[usize],
        seeds: Option<&[u64]>,
        warmup_steps: u32,
    ) -> Result<()> {
        let n = self.len();
        if let Some(i) = indices.iter().find(|i| **i >= n) {
            return Err(batch_error(format!("no copy {i} of {n}")));
        }
        if let Some(s) = seeds
            && s.len() != indices.len()
        {
            return Err(batch_error(format!(
                "{} seeds for {} copies",
                s.len(),
                indices.len()
            )));
        }
        let mut new_seeds = self.seeds.clone();
        if let Some(s) = seeds {
            for (&i, &seed) in indices.iter().zip(s) {
                new_seeds[i] = seed;
            }
        }
        match &mut self.form {
            Form::Packed(p) => {
                let mut named = vec![false; n];
                indices.iter().for_each(|&i| named[i] = true);
                if named.contains(&false) {
                    return Err(batch_error(
                        "a packed batch shares one clock: reset all its copies together",
                    ));
                }
                let mut fresh = Packed::new(&self.world, &new_seeds, self.vehicle, self.threads)?;
                if warmup_steps > 0 {
                    fresh.step(None, self.rotors, warmup_steps, OnError::Raise)?;
                }
                **p = fresh;
            }
            Form::Independent(c) => {
                let seeds: Vec<u64> = indices.iter().map(|&i| new_seeds[i]).collect();
                c.reset(&self.world, indices, &seeds, warmup_steps)?;
            }
        }
        self.seeds = new_seeds;
        Ok(())
    }

    /// Copies.
    pub fn len(&self) -> usize {
        self.seeds.len()
    }

    /// Whether the batch has no copies (never: it is built with at least one).
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty()
    }

    /// Each copy's seed.
    pub fn seeds(&self) -> &[u64] {
        &self.seeds
    }

    /// The observation's names, in order.
    pub fn columns(&self) -> &[String] {
        &self.names
    }

    /// The commanded vehicle's rotor count.
    pub fn rotors(&self) -> usize {
        self.rotors
    }

    /// The commanded vehicle's name in the world.
    pub fn vehicle(&self) -> &str {
        self.world
            .vehicles
            .get(self.vehicle)
            .map_or("", |v| v.name.as_str())
    }

    /// Physics steps per [`Self::step`].
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The error policy.
    pub fn on_error(&self) -> OnError {
        self.on_error
    }

    /// The world the copies were made from.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Whether the copies stand in one packed world.
    pub fn is_packed(&self) -> bool {
        matches!(self.form, Form::Packed(_))
    }

    /// The distance between neighbouring copies of a packed batch, m (`None`: independent).
    pub fn spacing_m(&self) -> Option<f64> {
        match &self.form {
            Form::Packed(p) => Some(p.spacing_m),
            Form::Independent(_) => None,
        }
    }

    /// Where each copy's origin lies, m: positions of a packed copy are in the packed world,
    /// this far from where they would be alone (zeros for independent copies).
    pub fn offsets_m(&self) -> &[[f64; 3]] {
        &self.offsets_m
    }

    /// The simulation holding copy `i` and its commanded vehicle's index there (a packed batch:
    /// the one shared world), or `None` for `i ≥ n`.
    pub fn simulation(&self, i: usize) -> Option<(&Simulation, usize)> {
        match &self.form {
            Form::Independent(c) => c.members.get(i).map(|m| (&m.sim, self.vehicle)),
            Form::Packed(p) => (i < self.len()).then(|| (&p.sim, p.index(i))),
        }
    }

    /// Copy `i`'s simulated time, s (`None` for `i ≥ n`).
    pub fn time_s(&self, i: usize) -> Option<f64> {
        self.simulation(i).map(|(s, _)| s.time_s())
    }

    /// Whether copy `i` has stopped on an error ([`OnError::Flag`]; false for `i ≥ n`).
    pub fn failed(&self, i: usize) -> bool {
        self.error(i).is_some()
    }

    /// What stopped copy `i` ([`OnError::Flag`]; `None`: running, or `i ≥ n`). Every copy of a
    /// packed batch shares its world's error.
    pub fn error(&self, i: usize) -> Option<&Error> {
        match &self.form {
            Form::Independent(c) => c.members.get(i).and_then(|m| m.error.as_ref()),
            Form::Packed(p) => p.error.as_ref().filter(|_| i < self.len()),
        }
    }

    /// Contact episodes so far that involved each copy's vehicles (touching the ground, a pad's
    /// housing, a static box or another vehicle).
    pub fn contact_counts(&self) -> Vec<u64> {
        match &self.form {
            Form::Independent(c) => c
                .members
                .iter()
                .map(|m| m.sim.contact_count() as u64)
                .collect(),
            Form::Packed(p) => p.contact_counts(),
        }
    }

    /// The commanded vehicle's hover rotor speed out of ground effect, rad/s:
    /// `sqrt(W / Σ c_f)` over its rotors' thrust coefficients.
    pub fn hover_omega_rad_s(&self) -> f64 {
        let (sim, k) = first(&self.form);
        sim.hover_omega_of(&sim.vehicles()[k])
    }
}

/// The first copy's simulation and commanded vehicle.
fn first(form: &Form) -> (&Simulation, usize) {
    match form {
        Form::Independent(c) => (&c.members[0].sim, c.vehicle()),
        Form::Packed(p) => (&p.sim, p.index(0)),
    }
}
