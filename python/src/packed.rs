//! The packed form of a `BatchSim` (`packed=True`): the n copies side by side in one rapier
//! world ([`dronecoil::World::packed`]), stepped as a fleet — rapier's cost per step shared by
//! every copy, the per-vehicle stages on both cores. For Monte Carlo runs from a common start:
//! its copies share one clock, so they are reset together.

use crate::batch::{Probe, Source};
use dronecoil::io::columns::Layout;
use dronecoil::{Simulation, World};

/// Room between copies beyond the world's own extent, m: clear of the pads' coupling cut-off
/// and of a vehicle's rays either side, with margin for its flight.
const CLEARANCE_M: f64 = 10.0;

/// The packed copies.
pub(crate) struct Packed {
    pub(crate) seeds: Vec<u64>,
    pub(crate) sim: Simulation,
    /// Vehicles per copy.
    per_copy: usize,
    probes: Vec<Probe>,
    pub(crate) error: Option<String>,
    spacing_m: f64,
    /// Where each copy's origin lies in the packed world, m.
    pub(crate) offsets_m: Vec<[f64; 3]>,
}

/// How far apart to pack copies of `world`: twice the distance from its origin to the farthest
/// thing in it (a static box's corner, a pad's edge, a vehicle's start or waypoint), plus the
/// pads' coupling cut-off both ways and [`CLEARANCE_M`].
pub(crate) fn spacing_m(world: &World) -> f64 {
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

impl Packed {
    /// The copies of `world` seeded `seeds`, the per-vehicle stages on `threads` threads.
    pub(crate) fn new(
        world: &World,
        seeds: Vec<u64>,
        vehicle: usize,
        threads: usize,
        g: f64,
    ) -> dronecoil::Result<Self> {
        let spacing_m = spacing_m(world);
        let packed = world.packed(&seeds, spacing_m)?;
        let mut sim = Simulation::new(&packed)?;
        sim.set_threads(threads)?;
        let per_copy = world.vehicles.len();
        let offsets_m = (0..seeds.len())
            .map(|i| {
                let (a, b) = (
                    packed.vehicles[i * per_copy].offset_m,
                    world.vehicles[0].offset_m,
                );
                [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
            })
            .collect();
        let probes = (0..seeds.len())
            .map(|i| Probe::new(&sim, i * per_copy + vehicle, g))
            .collect();
        Ok(Self {
            seeds,
            sim,
            per_copy,
            probes,
            error: None,
            spacing_m,
            offsets_m,
        })
    }

    /// Copies.
    pub(crate) fn n(&self) -> usize {
        self.seeds.len()
    }

    /// Copy `i`'s commanded vehicle in the packed world.
    fn index(&self, i: usize, vehicle: usize) -> usize {
        i * self.per_copy + vehicle
    }

    /// Steps the world `n` physics steps, copy i's vehicle on row i of `actions` (row-major,
    /// `rotors` a row) when given.
    pub(crate) fn step(
        &mut self,
        vehicle: usize,
        actions: Option<(&[f64], usize)>,
        n: u32,
        g: f64,
    ) -> dronecoil::Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        if let Some((flat, rotors)) = actions {
            for (i, row) in flat.chunks(rotors.max(1)).enumerate() {
                let k = self.index(i, vehicle);
                self.sim.command_rotor_speeds_at(k, row)?;
            }
        }
        let t0 = self.sim.time_s();
        for _ in 0..n {
            self.sim.step()?;
        }
        let dt = self.sim.time_s() - t0;
        for i in 0..self.probes.len() {
            let k = self.index(i, vehicle);
            self.probes[i].advanced(&self.sim, k, dt, g);
        }
        Ok(())
    }

    /// Writes every copy's observation into `out` (`n` rows of `sources.len()`).
    pub(crate) fn observe(
        &mut self,
        vehicle: usize,
        layout: &Layout,
        sources: &[Source],
        out: &mut [f64],
    ) {
        let m = sources.len().max(1);
        for (i, row) in out.chunks_mut(m).enumerate() {
            let k = i * self.per_copy + vehicle;
            self.probes[i].observe(&self.sim, k, layout, sources, row);
        }
    }

    /// Contact episodes so far that involved each copy's vehicles.
    pub(crate) fn contact_counts(&self) -> Vec<u64> {
        let mut counts = vec![0u64; self.n()];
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

    /// The distance between neighbouring copies, m.
    pub(crate) fn spacing(&self) -> f64 {
        self.spacing_m
    }
}
