//! The packed form of a batch: the n copies side by side in one rapier world
//! ([`World::packed`]), [`spacing_m`] apart, stepped as a fleet — rapier's cost per step shared
//! by every copy, the per-vehicle stages on the simulation's threads. For Monte Carlo runs from
//! a common start: its copies share one clock, so they are reset together.

use super::observe::{Probe, Source};
use super::options::OnError;
use crate::config::world::World;
use crate::error::{Error, Result};
use crate::io::columns::Layout;
use crate::sim::Simulation;

/// Room between packed copies beyond the world's own extent, m: clear of the pads' coupling
/// cut-off and of a vehicle's rays either side, with margin for its flight.
pub const CLEARANCE_M: f64 = 10.0;

/// How far apart a packed batch places copies of `world`, m: twice the horizontal distance from
/// its origin to the farthest thing in it (a static box's corner, a pad's edge, a vehicle's
/// start or waypoint) plus the pads' coupling cut-off, and [`CLEARANCE_M`].
pub fn spacing_m(world: &World) -> f64 {
    let r = |x: f64, y: f64| (x * x + y * y).sqrt();
    let mut extent: f64 = 0.0;
    for b in &world.spec.static_boxes {
        extent = extent.max(r(b.center_m[0], b.center_m[1]) + 0.5 * r(b.size_m[0], b.size_m[1]));
    }
    let mut cutoff = 0.0;
    if let Some(c) = &world.spec.coil {
        cutoff = c.cutoff_distance_m;
        for t in &c.transmitter {
            extent = extent.max(r(t.center_m[0], t.center_m[1]) + 0.5);
        }
    }
    for v in &world.vehicles {
        if let Some(m) = v.config.as_multirotor() {
            let p = m.start.position_m;
            extent = extent.max(r(p[0], p[1]));
            for w in m.trajectory.iter().flat_map(|t| &t.waypoints) {
                extent = extent.max(r(w.position_m[0], w.position_m[1]));
            }
        }
    }
    2.0 * (extent + cutoff) + CLEARANCE_M
}

/// The packed copies: one simulation, a probe per copy.
pub(crate) struct Packed {
    pub(crate) sim: Simulation,
    /// Vehicles per copy.
    per_copy: usize,
    /// The commanded vehicle's index within a copy.
    vehicle: usize,
    probes: Vec<Probe>,
    /// What stopped the world (with [`OnError::Flag`]): every copy stands until reset.
    pub(crate) error: Option<Error>,
    pub(crate) spacing_m: f64,
    /// Where each copy's origin lies in the packed world, m.
    pub(crate) offsets_m: Vec<[f64; 3]>,
    g_m_s2: f64,
}

impl Packed {
    /// The copies of `world` seeded `seeds`, the per-vehicle stages on `threads` threads.
    pub(crate) fn new(
        world: &World,
        seeds: &[u64],
        vehicle: usize,
        threads: usize,
    ) -> Result<Self> {
        let spacing_m = spacing_m(world);
        let packed = world.packed(seeds, spacing_m)?;
        let mut sim = Simulation::new(&packed)?;
        sim.set_threads(threads)?;
        let per_copy = world.vehicles.len();
        let origin = world.vehicles.first().map_or([0.0; 3], |v| v.offset_m);
        let offsets_m = (0..seeds.len())
            .map(|i| {
                let a = packed.vehicles[i * per_copy].offset_m;
                [a[0] - origin[0], a[1] - origin[1], a[2] - origin[2]]
            })
            .collect();
        let g_m_s2 = world.spec.gravity_m_s2;
        let probes = (0..seeds.len())
            .map(|i| Probe::new(&sim, i * per_copy + vehicle, g_m_s2))
            .collect();
        Ok(Self {
            sim,
            per_copy,
            vehicle,
            probes,
            error: None,
            spacing_m,
            offsets_m,
            g_m_s2,
        })
    }

    /// Copy `i`'s commanded vehicle in the packed world.
    pub(crate) fn index(&self, i: usize) -> usize {
        i * self.per_copy + self.vehicle
    }

    /// Steps the world `substeps` physics steps, copy i's vehicle on row i of `actions`
    /// (row-major, `rotors` a row) when given. With [`OnError::Flag`] a failure is kept.
    pub(crate) fn step(
        &mut self,
        actions: Option<&[f64]>,
        rotors: usize,
        substeps: u32,
        on_error: OnError,
    ) -> Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        match self.step_inner(actions, rotors, substeps) {
            Err(e) if on_error == OnError::Flag => {
                self.error = Some(e);
                Ok(())
            }
            r => r,
        }
    }

    fn step_inner(&mut self, actions: Option<&[f64]>, rotors: usize, substeps: u32) -> Result<()> {
        if let Some(flat) = actions {
            for (i, row) in flat.chunks(rotors.max(1)).enumerate() {
                let k = self.index(i);
                self.sim
                    .command_rotor_speeds(crate::sim::VehicleId::from_index(k), row)?;
            }
        }
        let t0 = self.sim.time_s();
        for _ in 0..substeps {
            self.sim.step()?;
        }
        let dt = self.sim.time_s() - t0;
        for i in 0..self.probes.len() {
            let k = self.index(i);
            self.probes[i].advanced(&self.sim, k, dt, self.g_m_s2);
        }
        Ok(())
    }

    /// Writes every copy's observation into `out` (a row of `sources.len()` per copy).
    pub(crate) fn observe(&mut self, layout: &Layout, sources: &[Source], out: &mut [f64]) {
        let m = sources.len().max(1);
        let (per_copy, vehicle) = (self.per_copy, self.vehicle);
        for (i, (row, probe)) in out.chunks_mut(m).zip(&mut self.probes).enumerate() {
            probe.observe(&self.sim, i * per_copy + vehicle, layout, sources, row);
        }
    }

    /// Contact episodes so far that involved each copy's vehicles (an episode between two
    /// copies counts for the first one named).
    pub(crate) fn contact_counts(&self) -> Vec<u64> {
        let mut counts = vec![0u64; self.probes.len()];
        let copy_of = |name: &str| {
            name.rsplit_once('#')
                .and_then(|(_, i)| i.parse::<usize>().ok())
        };
        for c in self.sim.contacts() {
            let (a, b) = (copy_of(&c.a), copy_of(&c.b));
            if let Some(i) = a.or(b).filter(|i| *i < counts.len()) {
                counts[i] += 1;
            }
        }
        counts
    }
}
