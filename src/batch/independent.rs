//! The independent form of a batch: each copy its own [`Simulation`] of the world at its seed,
//! the copies stepped, observed and rebuilt in parallel on a rayon pool — each one as if it
//! were alone ([`crate::World::with_seed`]), and each reset on its own.

use super::observe::{Probe, Source};
use super::options::OnError;
use crate::config::world::World;
use crate::error::{Error, Result};
use crate::io::columns::Layout;
use crate::sim::Simulation;
use rayon::prelude::*;

/// One copy: its simulation, its vehicle's probe and what stopped it.
pub(crate) struct Member {
    pub(crate) sim: Simulation,
    probe: Probe,
    /// What stopped it (with [`OnError::Flag`]): it is not stepped again until rebuilt.
    pub(crate) error: Option<Error>,
}

impl Member {
    /// The copy of `world` seeded `seed`, observing vehicle `vehicle`.
    fn new(world: &World, seed: u64, vehicle: usize) -> Result<Self> {
        let sim = Simulation::new(&world.with_seed(seed))?;
        let probe = Probe::new(&sim, vehicle, world.spec.gravity_m_s2);
        Ok(Self {
            sim,
            probe,
            error: None,
        })
    }

    /// Steps `n` physics steps, on the rotor speed references `omega_rad_s` when given.
    fn step(&mut self, vehicle: usize, omega_rad_s: Option<&[f64]>, n: u32, g: f64) -> Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        let t0 = self.sim.time_s();
        if let Some(w) = omega_rad_s {
            self.sim
                .command_rotor_speeds(crate::sim::VehicleId::from_index(vehicle), w)?;
        }
        for _ in 0..n {
            self.sim.step()?;
        }
        let dt = self.sim.time_s() - t0;
        self.probe.advanced(&self.sim, vehicle, dt, g);
        Ok(())
    }
}

/// The independent copies and the pool they run on.
pub(crate) struct Independent {
    pub(crate) members: Vec<Member>,
    pool: rayon::ThreadPool,
    /// The commanded vehicle's index in each copy's world.
    vehicle: usize,
    g_m_s2: f64,
}

impl Independent {
    /// The copies of `world` seeded `seeds`, built on a pool of `threads` threads (0: every
    /// core).
    pub(crate) fn new(
        world: &World,
        seeds: &[u64],
        vehicle: usize,
        threads: usize,
    ) -> Result<Self> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| world.invalid("threads", e.to_string()))?;
        let members = pool.install(|| {
            seeds
                .par_iter()
                .map(|&s| Member::new(world, s, vehicle))
                .collect::<Result<Vec<_>>>()
        })?;
        Ok(Self {
            members,
            pool,
            vehicle,
            g_m_s2: world.spec.gravity_m_s2,
        })
    }

    /// The commanded vehicle's index in each copy's world.
    pub(crate) fn vehicle(&self) -> usize {
        self.vehicle
    }

    /// Steps every running copy `substeps` physics steps, copy i on row i of `actions`
    /// (row-major, `rotors` a row) when given. A failure is returned as `(copy, error)` or, with
    /// [`OnError::Flag`], kept on the copy.
    pub(crate) fn step(
        &mut self,
        actions: Option<&[f64]>,
        rotors: usize,
        substeps: u32,
        on_error: OnError,
    ) -> std::result::Result<(), (usize, Error)> {
        let (vehicle, g) = (self.vehicle, self.g_m_s2);
        let one = |(i, c): (usize, &mut Member)| {
            let w = actions.map(|a| &a[i * rotors..(i + 1) * rotors]);
            match c.step(vehicle, w, substeps, g) {
                Err(e) if on_error == OnError::Flag => {
                    c.error = Some(e);
                    Ok(())
                }
                r => r.map_err(|e| (i, e)),
            }
        };
        let members = &mut self.members;
        if members.len() == 1 {
            // One copy: on the caller's thread (no hand-over to the pool).
            return members.iter_mut().enumerate().try_for_each(one);
        }
        self.pool
            .install(|| members.par_iter_mut().enumerate().try_for_each(one))
    }

    /// Writes every copy's observation into `out` (`members.len()` rows of `sources.len()`).
    pub(crate) fn observe(&mut self, layout: &Layout, sources: &[Source], out: &mut [f64]) {
        let m = sources.len().max(1);
        let vehicle = self.vehicle;
        let members = &mut self.members;
        let one = |(c, row): (&mut Member, &mut [f64])| {
            c.probe.observe(&c.sim, vehicle, layout, sources, row)
        };
        if members.len() == 1 {
            members.iter_mut().zip(out.chunks_mut(m)).for_each(one);
            return;
        }
        self.pool.install(|| {
            members
                .par_iter_mut()
                .zip(out.par_chunks_mut(m))
                .for_each(one)
        });
    }

    /// Rebuilds copies `indices` of `world` seeded `seeds`, each flown `warmup_steps` physics
    /// steps on its own controller; no copy changes unless every one could be rebuilt.
    pub(crate) fn reset(
        &mut self,
        world: &World,
        indices: &[usize],
        seeds: &[u64],
        warmup_steps: u32,
    ) -> Result<()> {
        let (vehicle, g) = (self.vehicle, self.g_m_s2);
        let built = self.pool.install(|| {
            seeds
                .par_iter()
                .map(|&s| {
                    let mut m = Member::new(world, s, vehicle)?;
                    if warmup_steps > 0 {
                        m.step(vehicle, None, warmup_steps, g)?;
                    }
                    Ok(m)
                })
                .collect::<Result<Vec<_>>>()
        })?;
        for (&i, m) in indices.iter().zip(built) {
            self.members[i] = m;
        }
        Ok(())
    }
}
