//! The free-flying vehicle's part of the simulation: its runtime (cascaded controller, lap
//! trajectory, four-rotor plane fit, battery and its never-charged twin), the control step with
//! its optional feedback on the current-based estimate, and the energy bookkeeping.

use super::{Rotor, Simulation, model_err, v3};
use crate::error::Result;
use crate::config::model::{Model, VehicleKind};
use crate::config::world::{Feedback, World};
use rapier3d::prelude::*;

/// What a free-flying vehicle adds to a sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlightSample {
    /// Body origin in the world, m.
    pub position_m: [f64; 3],
    /// Its velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Reference position, m.
    pub position_ref_m: [f64; 3],
    /// Roll, pitch, yaw (Z-Y-X), rad.
    pub rpy_rad: [f64; 3],
    /// Estimated roll (plane fit), rad.
    pub roll_est_rad: f64,
    /// Lap of the trajectory (from 0).
    pub lap: u32,
    /// Whether every rotor is in ground effect: its true height is below the estimator's
    /// ceiling (the region where the estimator is scored).
    pub in_ge: bool,
    /// The plane through the rotors' true heights: height of the hub centroid, m (the truth the
    /// four-rotor estimator is scored against).
    pub z_plane_m: f64,
    /// Electrical power drawn from the battery, W.
    pub power_draw_w: f64,
    /// Battery current (dC/dt), A; negative while charging.
    pub battery_current_a: f64,
    /// Discharged capacity, Ah.
    pub discharged_ah: f64,
    /// Discharged capacity of the same flight without charging, Ah.
    pub discharged_no_charge_ah: f64,
    /// Whether the height, roll and pitch fed back this step came from the currents (else truth).
    pub fb_estimate: bool,
    /// State of charge.
    pub soc: f64,
}

/// The free-flying vehicle's runtime.
pub(super) struct QuadRuntime {
    pub(super) controller: crate::control::multirotor::QuadController,
    pub(super) trajectory: crate::control::multirotor::Trajectory,
    pub(super) plane: crate::control::multirotor::PlaneFit,
    pub(super) battery: Option<(crate::power::battery::Battery, crate::power::battery::Battery)>,
    esc_efficiency: f64,
    avionics_power_w: f64,
    yaw_ref: f64,
    filter: HeightFilter,
    hub_centroid_z_m: f64,
}

/// The quadrotor's feedback on the estimate: height above the surface, roll and pitch from the
/// current-based plane fit, propagated between corrections by the vertical velocity and the body
/// rates (inertial sensors, "truth elsewhere"): `x' = rate + L*(x_meas - x)` per component. It
/// starts from the truth when the rotors enter ground effect (the estimator unsaturated) and
/// hands back to the truth when they leave it.
#[derive(Debug, Clone, Copy, Default)]
struct HeightFilter {
    z_m: f64,
    roll_rad: f64,
    pitch_rad: f64,
    active: bool,
}

/// Correction bandwidth of [`HeightFilter`], rad/s.
const HEIGHT_FILTER_RAD_S: f64 = 1.0;

/// Builds the free flyer's runtime (none for the bench), and puts the body at the first waypoint.
pub(super) fn build(
    world: &World,
    model: &Model,
    physics: &mut PhysicsWorld,
    beam: RigidBodyHandle,
    rotors: &[Rotor],
) -> Result<Option<QuadRuntime>> {
    let est_spec = world.spec.estimator;
    Ok(match &model.kind {
        VehicleKind::Bench { .. } => None,
        VehicleKind::Quadrotor {
            nominal_mass_kg,
            nominal_inertia_kg_m2,
            esc_efficiency,
            avionics_power_w,
            ..
        } => {
            let traj_spec = world.spec.trajectory.as_ref().ok_or_else(|| {
                world.invalid("trajectory", "a free-flying vehicle needs a [trajectory]")
            })?;
            if world.spec.control.feedback == Feedback::Estimate && !est_spec.enabled {
                return Err(world.invalid(
                    "control.feedback",
                    "\"estimate\" needs estimator.enabled = true",
                ));
            }
            // Start at the first waypoint, at rest.
            let start = traj_spec.waypoints[0].position_m;
            let body = &mut physics.bodies[beam];
            body.set_translation(
                Vector::new(start[0] as Real, start[1] as Real, start[2] as Real),
                true,
            );
            let com = body.local_center_of_mass();
            let hubs: Vec<[f64; 3]> = rotors
                .iter()
                .map(|r| {
                    let h = r.hub_local - com;
                    [h.x as f64, h.y as f64, h.z as f64]
                })
                .collect();
            let spins: Vec<f64> = rotors.iter().map(|r| r.spin).collect();
            let cq_cf = rotors[0].propeller.c_q / rotors[0].propeller.c_f;
            let controller = crate::control::multirotor::QuadController::new(
                world.spec.control.quad(),
                *nominal_mass_kg,
                *nominal_inertia_kg_m2,
                world.spec.gravity_m_s2,
                &hubs,
                &spins,
                cq_cf,
            )
            .ok_or_else(|| model_err(model, "rotor", "the four rotors' allocation is singular"))?;
            let centroid = hubs
                .iter()
                .fold([0.0; 2], |a, h| [a[0] + h[0] / 4.0, a[1] + h[1] / 4.0]);
            let xy: Vec<[f64; 2]> = hubs
                .iter()
                .map(|h| [h[0] - centroid[0], h[1] - centroid[1]])
                .collect();
            let plane = crate::control::multirotor::PlaneFit::new(&xy)
                .ok_or_else(|| model_err(model, "rotor", "rotor hubs are collinear"))?;
            let battery = world.spec.battery.map(|b| {
                let law = crate::power::battery::DischargeLaw::lipo(b.cells_series, b.temperature_c);
                let v0 = b.nominal_voltage_v.unwrap_or(3.7 * b.cells_series as f64);
                let mut pack =
                    crate::power::battery::Battery::new(law, b.capacity_ah, v0, b.discharge_fraction);
                pack.charge_efficiency = b.charge_efficiency;
                pack.soc_ceiling = b.soc_ceiling;
                (pack.clone(), pack)
            });
            Some(QuadRuntime {
                controller,
                trajectory: crate::control::multirotor::Trajectory::new(traj_spec),
                plane,
                battery,
                esc_efficiency: *esc_efficiency,
                avionics_power_w: *avionics_power_w,
                yaw_ref: 0.0,
                filter: HeightFilter::default(),
                hub_centroid_z_m: hubs.iter().map(|h| h[2]).sum::<f64>() / 4.0 + com.z as f64,
            })
        }
    })
}

impl Simulation {
    pub(super) fn control_quad(&mut self, ctl_dt: f64) {
        let body = &self.physics.bodies[self.beam];
        let w_body = body.rotation().inverse() * body.angvel();
        let on_estimate =
            self.feedback == Feedback::Estimate && self.sample.t_s >= self.estimate_feedback_from_s;
        let in_ge_est = self.estimator.as_ref().is_some_and(|e| !e.any_saturated());
        // The surface under the hub centroid, from the map (a ray from high above at the
        // vehicle's horizontal position): the estimate is a height above it.
        let elevation = if on_estimate {
            let mut c = Vector::ZERO;
            for r in &self.sample.rotors {
                c += Vector::new(r.hub_world_m[0] as Real, r.hub_world_m[1] as Real, 0.0);
            }
            c /= self.sample.rotors.len() as Real;
            let top = 100.0;
            self.cast_ray_m(Vector::new(c.x, c.y, top as Real), -Vector::Z, 2.0 * top)
                .map_or(0.0, |d| top - d)
        } else {
            0.0
        };
        let (z_est, pitch_est, z_true) = (
            self.sample.z_est_m,
            self.sample.pitch_est_rad,
            self.sample.z_m,
        );
        let Some(q) = self.quad.as_mut() else { return };
        let Some(f) = self.sample.flight.as_mut() else {
            return;
        };
        let mut state = crate::control::multirotor::QuadState {
            position_m: f.position_m,
            velocity_m_s: f.velocity_m_s,
            rpy_rad: f.rpy_rad,
            rates_rad_s: v3(w_body),
        };
        f.fb_estimate = false;
        if on_estimate && in_ge_est {
            let h = &mut q.filter;
            if !h.active {
                *h = HeightFilter {
                    z_m: z_true,
                    roll_rad: f.rpy_rad[0],
                    pitch_rad: f.rpy_rad[1],
                    active: true,
                };
            }
            let l = HEIGHT_FILTER_RAD_S;
            h.z_m += ctl_dt * (f.velocity_m_s[2] + l * (z_est - h.z_m));
            h.roll_rad += ctl_dt * (state.rates_rad_s[0] + l * (f.roll_est_rad - h.roll_rad));
            h.pitch_rad += ctl_dt * (state.rates_rad_s[1] + l * (pitch_est - h.pitch_rad));
            let tilt = h.roll_rad.cos() * h.pitch_rad.cos();
            state.position_m[2] = elevation + h.z_m - q.hub_centroid_z_m * tilt;
            state.rpy_rad[0] = h.roll_rad;
            state.rpy_rad[1] = h.pitch_rad;
            f.fb_estimate = true;
        } else {
            q.filter.active = false;
        }
        let r = q.trajectory.sample(self.sample.t_s);
        let cmd = q.controller.update(&state, &r, q.yaw_ref, ctl_dt);
        for (i, rotor) in self.rotors.iter().enumerate() {
            let rs = &mut self.sample.rotors[i];
            rs.thrust_ref_n = cmd.rotor_thrust_n[i];
            rs.thrust_req_n = cmd.rotor_thrust_required_n[i];
            rs.omega_ref_rad_s = rotor.propeller.omega_for_thrust(cmd.rotor_thrust_n[i]);
        }
    }

    /// Free flyers: the electrical power the motors, ESCs and avionics draw, the received power,
    /// and the battery (with a twin that is never charged, for the endurance without charging).
    pub(super) fn energy(&mut self, dt: f64) {
        let Some(q) = self.quad.as_mut() else { return };
        let motors: f64 = self
            .rotors
            .iter()
            .map(|r| r.motor.electrical_power_w().max(0.0))
            .sum();
        let draw = motors / q.esc_efficiency + q.avionics_power_w;
        let received = self.sample.link.map_or(0.0, |l| l.power.load_w);
        let Some(f) = self.sample.flight.as_mut() else {
            return;
        };
        f.power_draw_w = draw;
        if let Some((pack, twin)) = q.battery.as_mut() {
            pack.step(draw - received, dt);
            twin.step(draw, dt);
            f.battery_current_a = pack.current_a();
            f.discharged_ah = pack.discharged_ah();
            f.discharged_no_charge_ah = twin.discharged_ah();
            f.soc = pack.state_of_charge();
        }
    }

    /// The battery and its never-charged twin, for free flyers with a `[battery]`.
    pub fn batteries(&self) -> Option<(&crate::power::battery::Battery, &crate::power::battery::Battery)> {
        self.quad.as_ref()?.battery.as_ref().map(|(a, b)| (a, b))
    }

    /// The trajectory of a free flyer.
    pub fn trajectory(&self) -> Option<&crate::control::multirotor::Trajectory> {
        self.quad.as_ref().map(|q| &q.trajectory)
    }
}
