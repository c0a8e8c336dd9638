//! A free-flying multirotor with any number of rotors (three or more) as a vehicle: one free
//! body (rotors and receiver lumped into it), a waypoint trajectory or a held setpoint, the
//! cascaded controller with its allocation, the current-based estimator with the plane fit
//! through the rotor heights, optional feedback on that estimate in ground effect, and its
//! energy: motors, ESCs and avionics drawing from a battery that its receiver charges (with a
//! never-charged twin, for the endurance without charging); the air it flies in (wind, the
//! wakes of vehicles above, drag), its navigation sensors and filter, and its injected faults.

use super::faults::{Fault, FaultKind, FaultReport};
use super::insert::{BodyInfo, Inserted};
use super::nav::{Nav, NavSample, rpy_of};
use super::rotors::{Air, Drive, RotorSample, Rotors, hub_centroid, v3};
use super::stage::{Mode, Mount, StepCtx, check_bodies, pitch_of};
use crate::aero::downwash::Wake;
use crate::aero::drag::Drag;
use crate::aero::wind::WindSampler;
use crate::config::entry::Feedback;
use crate::config::model::MultirotorModel;
use crate::config::vehicle::MultirotorConfig;
use crate::config::world::{VehicleEntry, World};
use crate::control::multirotor::{MultirotorController, MultirotorState};
use crate::control::trajectory::{Trajectory, TrajectorySample};
use crate::error::{Error, Result};
use crate::estimate::current::CurrentEstimator;
use crate::estimate::plane_fit::PlaneFit;
use crate::power::onboard::Onboard;
use crate::wpt::link::LinkSample;
use rapier3d::prelude::*;

/// A multirotor's state at one time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MultirotorSample {
    /// Simulation time, s.
    pub t_s: f64,
    /// Body origin in the world, m.
    pub position_m: [f64; 3],
    /// Its velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Attitude, quaternion `[x, y, z, w]` (`world_from_body`).
    pub attitude_xyzw: [f64; 4],
    /// Roll, pitch, yaw (Z-Y-X), rad.
    pub rpy_rad: [f64; 3],
    /// Angular velocity in the body frame, rad/s.
    pub rates_rad_s: [f64; 3],
    /// Reference position, m.
    pub position_ref_m: [f64; 3],
    /// Reference heading, rad.
    pub yaw_ref_rad: f64,
    /// Lap of the trajectory (from 0).
    pub lap: u32,
    /// Height of the hub centroid above the static surface below it (along gravity), m.
    pub height_m: f64,
    /// Whether every rotor is in ground effect: its true height is below the estimator's
    /// ceiling (the region where the estimator is scored).
    pub in_ge: bool,
    /// The plane through the rotors' true heights: height of the hub centroid, m (the truth the
    /// current-based estimate is scored against).
    pub z_plane_m: f64,
    /// Whether the estimator ran.
    pub estimator_on: bool,
    /// Height from the currents (plane fit), m.
    pub z_est_m: f64,
    /// Roll from the currents, rad.
    pub roll_est_rad: f64,
    /// Pitch from the currents, rad.
    pub pitch_est_rad: f64,
    /// Whether the height, roll and pitch fed back this step came from the currents.
    pub fb_estimate: bool,
    /// Electrical power drawn from the battery, W.
    pub power_draw_w: f64,
    /// Battery current (dC/dt), A; negative while charging.
    pub battery_current_a: f64,
    /// Discharged capacity, Ah.
    pub discharged_ah: f64,
    /// Discharged capacity of the same flight without charging, Ah.
    pub discharged_no_charge_ah: f64,
    /// Terminal voltage of the battery (its nominal voltage for paper 001's law), V.
    pub battery_v: f64,
    /// State of charge.
    pub soc: f64,
    /// The pack's own ledgers: energy drawn from it and offered to it by charging, J.
    pub battery_ledger_j: [f64; 2],
    /// Per rotor, numbered from 1 in the model's order.
    pub rotors: Vec<RotorSample>,
    /// The inductive link (held between coupling evaluations), with a receiver.
    pub link: Option<LinkSample>,
    /// The wind at the vehicle (mean + turbulence + gusts), world frame, m/s.
    pub wind_m_s: [f64; 3],
    /// The downward velocity of the wakes of vehicles above, m/s.
    pub downwash_m_s: f64,
    /// Speed of the body relative to the air, m/s.
    pub airspeed_m_s: f64,
    /// Navigation sensors and filter, when fitted.
    pub nav: Option<NavSample>,
}

/// A setpoint for a multirotor, replacing its trajectory: hover there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultirotorSetpoint {
    /// Body origin, m.
    pub position_m: [f64; 3],
    /// Heading, rad.
    pub yaw_rad: f64,
}

/// The feedback on the estimate: height above the surface, roll and pitch from the plane fit,
/// propagated between corrections by the vertical velocity and the body rates (inertial
/// sensors, "truth elsewhere"): `x' = rate + L·(x_meas − x)` per component. It starts from the
/// truth when the rotors enter ground effect (the estimator unsaturated) and hands back to the
/// truth when they leave it.
#[derive(Debug, Clone, Copy, Default)]
struct HeightFilter {
    z_m: f64,
    roll_rad: f64,
    pitch_rad: f64,
    active: bool,
}

/// Correction bandwidth of [`HeightFilter`], rad/s.
const HEIGHT_FILTER_RAD_S: f64 = 1.0;

/// The multirotor vehicle.
pub struct Multirotor {
    name: String,
    index: usize,
    pub(crate) bodies: Vec<BodyInfo>,
    body: RigidBodyHandle,
    pub(crate) rotors: Rotors,
    controller: MultirotorController,
    plane: PlaneFit,
    plane_covariance: [[f64; 3]; 3],
    trajectory: Option<Trajectory>,
    setpoint: MultirotorSetpoint,
    hold: bool,
    battery: Option<Onboard>,
    esc_efficiency: f64,
    avionics_power_w: f64,
    filter: HeightFilter,
    hub_centroid_z_m: f64,
    estimator: Option<CurrentEstimator>,
    feedback: Feedback,
    estimate_feedback_from_s: f64,
    control_every: u64,
    hover_share_n: f64,
    scratch: [Vec<f64>; 3],
    pub(crate) mount: Option<Mount>,
    pub(crate) mode: Mode,
    pub(crate) sample: MultirotorSample,
    wind: Option<WindSampler>,
    drag: Drag,
    air_density_kg_m3: f64,
    ground_z_m: f64,
    downwash: bool,
    wake_radius_m: f64,
    nav: Option<Nav>,
    faults: Vec<Fault>,
}

impl Multirotor {
    /// Builds the multirotor of `entry` from its inserted body, placed at its start.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn build(
        world: &World,
        entry: &VehicleEntry,
        config: &MultirotorConfig,
        kind: &MultirotorModel,
        index: usize,
        physics: &mut PhysicsWorld,
        inserted: Inserted,
        mount: Option<Mount>,
    ) -> Result<Self> {
        let model = &entry.model;
        let spec = &entry.spec;
        let MultirotorModel {
            body_link,
            nominal_mass_kg,
            esc_efficiency,
            avionics_power_w,
            ..
        } = kind;
        let body = inserted.body_of(model, body_link)?;
        let start = config.start.position_m;
        let yaw0 = config.start.yaw_rad;
        physics.bodies[body].set_position(
            Pose::new(
                Vector::new(start[0] as Real, start[1] as Real, start[2] as Real),
                Vector::new(0.0, 0.0, yaw0 as Real),
            ),
            true,
        );
        let (stream_seed, stream_owner) = entry.stream_key(world);
        let rotors = Rotors::build(model, spec, stream_owner, stream_seed, &|l| {
            inserted.body_of(model, l)
        })?;
        let layout = Layout::new(
            world,
            entry,
            config,
            kind,
            &rotors,
            physics.bodies[body].local_center_of_mass(),
        )?;
        let estimator = super::stage::estimator(world, entry, &rotors, layout.arm_m)?;
        let n = rotors.len();
        let ekf_on = spec.ekf.enabled || config.control.feedback == Feedback::Ekf;
        let nav = Nav::build(
            spec,
            stream_seed,
            stream_owner,
            world.spec.gravity_m_s2,
            start,
            yaw0,
            ekf_on,
        );
        let disc_area: f64 = rotors
            .rotors
            .iter()
            .map(|r| std::f64::consts::PI * r.propeller.radius_m.powi(2))
            .sum();
        let faults = spec
            .faults
            .iter()
            .map(|f| {
                let rotor = f
                    .kind
                    .rotor()
                    .and_then(|name| rotors.rotors.iter().position(|r| r.name == name));
                Fault::new(f.clone(), rotor)
            })
            .collect();
        Ok(Self {
            name: entry.name.clone(),
            index,
            wind: world
                .spec
                .wind
                .as_ref()
                .map(|w| WindSampler::new(w, stream_seed, stream_owner)),
            drag: model.drag,
            air_density_kg_m3: world.spec.air_density_kg_m3,
            ground_z_m: world.spec.ground.height_m,
            downwash: world.spec.downwash,
            wake_radius_m: (disc_area / std::f64::consts::PI).sqrt(),
            nav,
            faults,
            bodies: inserted.bodies,
            body,
            rotors,
            controller: layout.controller,
            plane_covariance: layout.plane.unit_covariance(),
            plane: layout.plane,
            trajectory: config.trajectory.as_ref().map(Trajectory::new),
            setpoint: MultirotorSetpoint {
                position_m: start,
                yaw_rad: yaw0,
            },
            hold: config.trajectory.is_none(),
            battery: spec.battery.as_ref().map(Onboard::from_spec),
            esc_efficiency: *esc_efficiency,
            avionics_power_w: *avionics_power_w,
            filter: HeightFilter::default(),
            hub_centroid_z_m: layout.hub_centroid_z_m,
            estimator,
            feedback: config.control.feedback,
            estimate_feedback_from_s: config.control.estimate_feedback_from_s,
            control_every: super::stage::control_every(&config.control, world.spec.dt_s),
            hover_share_n: nominal_mass_kg * world.spec.gravity_m_s2 / n as f64,
            scratch: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            mount,
            mode: Mode::BuiltIn,
            sample: MultirotorSample {
                rotors: vec![RotorSample::default(); n],
                nav: spec.sensors.any().then(NavSample::default),
                ..Default::default()
            },
        })
    }

    /// The wake this vehicle leaves (for the vehicles below it).
    pub(crate) fn wake(&self) -> Wake {
        let c = hub_centroid(&self.sample.rotors);
        Wake {
            position_m: v3(c),
            thrust_n: self.sample.rotors.iter().map(|r| r.thrust_n).sum(),
            radius_m: self.wake_radius_m,
        }
    }

    /// How it fared after each of its faults; `crashed_after` tells whether it touched anything
    /// at or after a time.
    pub fn fault_reports(&self, crashed_after: impl Fn(f64) -> bool) -> Vec<FaultReport> {
        self.faults
            .iter()
            .map(|f| f.report(f.applied && crashed_after(f.spec.t_s)))
            .collect()
    }

    /// The navigation filter's estimate, when it runs.
    pub fn ekf(&self) -> Option<&crate::estimate::ekf::Ekf> {
        self.nav.as_ref().and_then(|n| n.ekf.as_ref())
    }

    /// The vehicle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The latest sample.
    pub fn sample(&self) -> &MultirotorSample {
        &self.sample
    }

    /// The body.
    pub fn body(&self) -> RigidBodyHandle {
        self.body
    }

    /// The trajectory, when it flies one.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    /// The battery and its never-charged twin.
    pub fn battery(&self) -> Option<&Onboard> {
        self.battery.as_ref()
    }

    /// Whether the current-based estimator runs.
    pub(crate) fn estimator_enabled(&self) -> bool {
        self.estimator.is_some()
    }

    /// Hovers at `sp` instead of following the trajectory from now on.
    pub fn set_setpoint(&mut self, sp: MultirotorSetpoint) {
        self.setpoint = sp;
        self.hold = true;
    }

    /// Spins the motors up to hover in free air and takes the first sample; a pack that cannot
    /// carry the first load is an error here, before the first step.
    pub(crate) fn start(&mut self, weight_n: f64, ctx: &StepCtx) -> Result<()> {
        let share = weight_n / self.rotors.len() as f64;
        self.rotors.spin_up(share, &mut self.sample.rotors);
        self.sense(ctx);
        self.couple(ctx);
        self.energy(0.0, 0.0)
    }

    fn reference(&self, t_s: f64) -> (TrajectorySample, f64) {
        match (&self.trajectory, self.hold) {
            (Some(t), false) => (t.sample(t_s), self.setpoint.yaw_rad),
            _ => (
                TrajectorySample {
                    position_m: self.setpoint.position_m,
                    ..Default::default()
                },
                self.setpoint.yaw_rad,
            ),
        }
    }

    /// Sense: pose, velocities, the rotors, the true heights and the reference.
    pub(crate) fn sense(&mut self, ctx: &StepCtx) {
        let body = &ctx.bodies[self.body];
        let p = body.translation();
        let v = body.linvel();
        let rot = body.rotation();
        let (xa, ya, za) = (rot * Vector::X, rot * Vector::Y, rot * Vector::Z);
        let roll = (ya.z as f64).atan2(za.z as f64);
        let pitch = pitch_of(rot);
        let yaw = (xa.y as f64).atan2(xa.x as f64);
        let rates = v3(rot.inverse() * body.angvel());
        self.rotors
            .sense(ctx.bodies, ctx.scene, &mut self.sample.rotors);
        let ceiling = self
            .estimator
            .as_ref()
            .map_or(self.rotors.cutoff_m, |e| e.ceiling_m());
        let [heights, _, _] = &mut self.scratch;
        let mut in_ge = true;
        for (h, rs) in heights.iter_mut().zip(&self.sample.rotors) {
            *h = rs.height_m;
            in_ge &= rs.surface_hit && rs.height_m < ceiling;
        }
        let mid = hub_centroid(&self.sample.rotors);
        let height = ctx
            .scene
            .cast_ray_m(mid, -Vector::Z, self.rotors.cutoff_m)
            .unwrap_or(self.rotors.cutoff_m);
        let (z_plane, _, _) = self.plane.fit(heights);
        let (r, yaw_ref) = self.reference(ctx.t_s);
        let s = &mut self.sample;
        s.t_s = ctx.t_s;
        s.position_m = v3(p);
        s.velocity_m_s = v3(v);
        s.attitude_xyzw = [rot.x as f64, rot.y as f64, rot.z as f64, rot.w as f64];
        s.rpy_rad = [roll, pitch, yaw];
        s.rates_rad_s = rates;
        s.position_ref_m = r.position_m;
        s.yaw_ref_rad = yaw_ref;
        s.lap = r.lap;
        s.height_m = height;
        s.in_ge = in_ge;
        s.z_plane_m = z_plane;
        self.sense_air(ctx);
        if let Some(nav) = self.nav.as_mut() {
            nav.sense(ctx.t_s, ctx.dt_s, body, ctx.scene);
            self.sample.nav = Some(nav.sample);
        }
    }

    /// The air at the vehicle: the wind sampled at its height above the ground, and at the
    /// wakes' rate the downwash of the vehicles above.
    fn sense_air(&mut self, ctx: &StepCtx) {
        let s = &mut self.sample;
        if let Some(w) = self.wind.as_mut() {
            let h = s.position_m[2] - self.ground_z_m;
            s.wind_m_s = w.sample(ctx.t_s, ctx.dt_s, h, s.velocity_m_s).total_m_s;
        }
        if self.downwash && ctx.wakes_due {
            let c = hub_centroid(&s.rotors);
            s.downwash_m_s = crate::aero::downwash::downwash_at(
                ctx.wakes,
                ctx.wake_order,
                self.index,
                v3(c),
                self.air_density_kg_m3,
                ctx.wake_reach_m,
            );
        }
        let rel = [
            s.velocity_m_s[0] - s.wind_m_s[0],
            s.velocity_m_s[1] - s.wind_m_s[1],
            s.velocity_m_s[2] - s.wind_m_s[2] + s.downwash_m_s,
        ];
        s.airspeed_m_s = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
    }

    /// Applies the faults whose time has come.
    fn apply_faults(&mut self, t_s: f64) {
        for f in &mut self.faults {
            if f.applied || t_s + 1e-12 < f.spec.t_s {
                continue;
            }
            f.applied = true;
            let rotor = f.rotor.and_then(|i| self.rotors.rotors.get_mut(i));
            match (&f.spec.kind, rotor) {
                (FaultKind::MotorLoss { fraction, .. }, Some(r)) => {
                    r.effectiveness *= 1.0 - fraction;
                }
                (FaultKind::RotorStop { .. }, Some(r)) => r.stopped = true,
                (FaultKind::CurrentBias { bias_a, .. }, Some(r)) => r.current_bias_a += bias_a,
                (FaultKind::CurrentDropout { .. }, Some(r)) => r.current_dropout = true,
                (FaultKind::GyroBias { rate_rad_s }, _) => {
                    if let Some(n) = self.nav.as_mut() {
                        n.add_gyro_bias(*rate_rad_s);
                    }
                }
                (FaultKind::GnssOutage { duration_s }, _) => {
                    if let Some(n) = self.nav.as_mut()
                        && let Some(g) = n.gnss.as_mut()
                    {
                        g.outage = true;
                        n.gnss_outage_until_s = duration_s.map_or(f64::INFINITY, |d| t_s + d);
                    }
                }
                _ => {}
            }
        }
    }

    /// Folds the distance from the reference into every applied fault's record.
    fn track_faults(&mut self) {
        let s = &self.sample;
        let d = ((s.position_m[0] - s.position_ref_m[0]).powi(2)
            + (s.position_m[1] - s.position_ref_m[1]).powi(2)
            + (s.position_m[2] - s.position_ref_m[2]).powi(2))
        .sqrt();
        for f in self.faults.iter_mut().filter(|f| f.applied) {
            f.max_deviation_m = f.max_deviation_m.max(d);
        }
    }

    /// Estimate and control at the control rate, then the motors over one step.
    pub(crate) fn pre_physics(&mut self, ctx: &StepCtx) -> Result<()> {
        if !self.faults.is_empty() {
            self.apply_faults(ctx.t_s);
        }
        let prescribed = matches!(self.mode, Mode::Prescribed(_));
        if !prescribed && ctx.step.is_multiple_of(self.control_every) {
            let ctl_dt = ctx.dt_s * self.control_every as f64;
            if self.mode == Mode::External {
                // The caller's commands carry no thrust the nominal model requires: in steady
                // hover it is the weight share.
                for rs in &mut self.sample.rotors {
                    rs.thrust_req_n = self.hover_share_n;
                }
            }
            self.estimate(ctl_dt, ctx.scene);
            if self.mode == Mode::BuiltIn {
                self.control(ctx, ctl_dt);
            }
        }
        let s = &self.sample;
        let air = Air {
            velocity_m_s: [s.wind_m_s[0], s.wind_m_s[1], s.wind_m_s[2] - s.downwash_m_s],
            density_kg_m3: self.air_density_kg_m3,
            drag: &self.drag,
        };
        self.rotors.actuate(
            ctx.bodies,
            &mut self.sample.rotors,
            Drive::of(self.mode.prescribed(), Some(&air)),
            ctx.t_s,
            ctx.dt_s,
            &self.name,
        )
    }

    /// After the physics step: the divergence check, sense, the link at its rate, energy.
    pub(crate) fn post_physics(&mut self, ctx: &StepCtx) -> Result<()> {
        check_bodies(ctx.bodies, &self.bodies, &self.name, ctx.t_s)?;
        self.sense(ctx);
        if !self.faults.is_empty() {
            self.track_faults();
        }
        if ctx.step.is_multiple_of(ctx.couple_every) {
            self.couple(ctx);
        }
        self.energy(ctx.dt_s, ctx.t_s)
    }

    fn couple(&mut self, ctx: &StepCtx) {
        if let Some(m) = self.mount.as_mut() {
            let view = self
                .battery
                .as_ref()
                .and_then(|b| b.view(self.sample.power_draw_w));
            let dt = ctx.dt_s * ctx.couple_every as f64;
            self.sample.link = Some(m.couple(ctx.bodies, ctx.pads, view.as_ref(), dt));
        }
    }

    fn estimate(&mut self, ctl_dt: f64, scene: &super::super::scene::Scene) {
        let Some(est) = self.estimator.as_mut() else {
            return;
        };
        let [meas, req, wref] = &mut self.scratch;
        for (i, r) in self.sample.rotors.iter().enumerate() {
            meas[i] = r.current_meas_a;
            req[i] = r.thrust_req_n;
            wref[i] = r.omega_ref_rad_s;
        }
        est.update(meas, req, wref, ctl_dt);
        for (h, e) in meas.iter_mut().zip(&est.rotors) {
            *h = e.height_m;
        }
        let (z, roll, pitch) = self.plane.fit(meas);
        for (rs, e) in self.sample.rotors.iter_mut().zip(&est.rotors) {
            rs.height_est_m = e.height_m;
            rs.est_saturated = e.saturated;
            rs.current_ratio = e.current_ratio;
        }
        let s = &mut self.sample;
        s.z_est_m = z;
        s.roll_est_rad = roll;
        s.pitch_est_rad = pitch;
        s.estimator_on = true;
        if let Some(nav) = self.nav.as_mut() {
            // Before `estimate_feedback_from_s` (the take-off, the estimator's own transient) the
            // filter does not take the currents either.
            if est.any_saturated() || s.t_s < self.estimate_feedback_from_s {
                nav.skip_currents();
            } else if s.t_s + 1e-9 >= nav.next_currents_s {
                let fit = self.plane.coefficients(meas);
                nav.fuse_currents(fit, &self.plane_covariance, scene, self.hub_centroid_z_m);
                nav.next_currents_s = s.t_s + nav.current_period_s();
            }
            if let Some(n) = s.nav.as_mut() {
                n.ekf_currents_fused = nav.sample.ekf_currents_fused;
            }
        }
    }

    fn control(&mut self, ctx: &StepCtx, ctl_dt: f64) {
        let s = &self.sample;
        let on_estimate =
            self.feedback == Feedback::Estimate && s.t_s >= self.estimate_feedback_from_s;
        let in_ge_est = self.estimator.as_ref().is_some_and(|e| !e.any_saturated());
        let mut state = MultirotorState {
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            rpy_rad: s.rpy_rad,
            rates_rad_s: s.rates_rad_s,
        };
        let mut fb_estimate = false;
        if self.feedback == Feedback::Ekf
            && let Some(e) = self.nav.as_ref().and_then(|n| n.ekf.as_ref())
        {
            let st = e.state();
            state.position_m = st.position_m;
            state.velocity_m_s = st.velocity_m_s;
            state.rpy_rad = rpy_of(&e.attitude());
            state.rates_rad_s = e.rates_rad_s();
        } else if on_estimate && in_ge_est {
            // The surface under the hub centroid, from the map: the estimate is a height above it.
            let c = hub_centroid(&s.rotors);
            let elevation = ctx.scene.elevation_m(c.x, c.y);
            let h = &mut self.filter;
            if !h.active {
                *h = HeightFilter {
                    z_m: s.z_plane_m,
                    roll_rad: s.rpy_rad[0],
                    pitch_rad: s.rpy_rad[1],
                    active: true,
                };
            }
            let l = HEIGHT_FILTER_RAD_S;
            h.z_m += ctl_dt * (s.velocity_m_s[2] + l * (s.z_est_m - h.z_m));
            h.roll_rad += ctl_dt * (state.rates_rad_s[0] + l * (s.roll_est_rad - h.roll_rad));
            h.pitch_rad += ctl_dt * (state.rates_rad_s[1] + l * (s.pitch_est_rad - h.pitch_rad));
            let tilt = h.roll_rad.cos() * h.pitch_rad.cos();
            state.position_m[2] = elevation + h.z_m - self.hub_centroid_z_m * tilt;
            state.rpy_rad[0] = h.roll_rad;
            state.rpy_rad[1] = h.pitch_rad;
            fb_estimate = true;
        } else {
            self.filter.active = false;
        }
        let (r, yaw_ref) = self.reference(s.t_s);
        let cmd = self.controller.update(&state, &r, yaw_ref, ctl_dt);
        let [thrusts, _, _] = &mut self.scratch;
        self.controller.allocate(&cmd.wrench, thrusts);
        self.rotors
            .command_thrusts(thrusts, &mut self.sample.rotors);
        for rs in &mut self.sample.rotors {
            rs.thrust_req_n = cmd.thrust_required_per_rotor_n;
        }
        self.sample.fb_estimate = fb_estimate;
    }

    /// The electrical power the motors, ESCs and avionics draw, the received power, and the
    /// battery over `dt_s`.
    fn energy(&mut self, dt_s: f64, t_s: f64) -> Result<()> {
        let draw = self.rotors.electrical_power_w() / self.esc_efficiency + self.avionics_power_w;
        let s = &mut self.sample;
        s.power_draw_w = draw;
        if let Some(b) = self.battery.as_mut() {
            b.step(draw, s.link.as_ref().map(|l| l.charge_input()), dt_s)
                .map_err(|f| crate::error::Error::Battery {
                    t_s,
                    vehicle: self.name.clone(),
                    message: f.to_string(),
                })?;
            s.battery_current_a = b.current_a();
            [s.discharged_ah, s.discharged_no_charge_ah] = b.discharged_ah();
            s.soc = b.soc();
            s.battery_v = b.terminal_v();
            s.battery_ledger_j = b.ledger_j();
            if let Some(c) = s.link.as_mut().and_then(|l| l.chain.as_mut()) {
                c.battery_soc = s.soc;
                c.battery_v = s.battery_v;
            }
        }
        Ok(())
    }
}

/// What the rotors' layout gives a multirotor: its controller with the allocation, the plane
/// fit, the hub centroid's height in the body frame and the mean hub distance.
struct Layout {
    controller: MultirotorController,
    plane: PlaneFit,
    hub_centroid_z_m: f64,
    arm_m: f64,
}

impl Layout {
    fn new(
        world: &World,
        entry: &VehicleEntry,
        config: &MultirotorConfig,
        kind: &MultirotorModel,
        rotors: &Rotors,
        com: Vector,
    ) -> Result<Self> {
        let model = &entry.model;
        let MultirotorModel {
            nominal_mass_kg,
            nominal_inertia_kg_m2,
            ..
        } = kind;
        let model_err = |field: &str, m: &str| Error::invalid(&model.sidecar_path, field, m);
        let hubs: Vec<[f64; 3]> = rotors
            .rotors
            .iter()
            .map(|r| v3(r.hub_local - com))
            .collect();
        let spins: Vec<f64> = rotors.rotors.iter().map(|r| r.spin).collect();
        let p0 = &rotors.rotors[0].propeller;
        let controller = MultirotorController::new(
            config.gains,
            *nominal_mass_kg,
            *nominal_inertia_kg_m2,
            world.spec.gravity_m_s2,
            &hubs,
            &spins,
            p0.c_q / p0.c_f,
        )
        .ok_or_else(|| {
            model_err(
                "rotor",
                "the rotors cannot produce thrust, roll and pitch torque independently",
            )
        })?;
        let n = hubs.len() as f64;
        let centroid = hubs.iter().fold([0.0; 3], |a, h| {
            [a[0] + h[0] / n, a[1] + h[1] / n, a[2] + h[2] / n]
        });
        let xy: Vec<[f64; 2]> = hubs
            .iter()
            .map(|h| [h[0] - centroid[0], h[1] - centroid[1]])
            .collect();
        let plane =
            PlaneFit::new(&xy).ok_or_else(|| model_err("rotor", "rotor hubs are collinear"))?;
        Ok(Self {
            controller,
            plane,
            hub_centroid_z_m: centroid[2] + com.z as f64,
            // The estimator's two-rotor formula is unused here (the plane fit takes over).
            arm_m: xy.iter().map(|h| h[0].hypot(h[1])).sum::<f64>() / n,
        })
    }
}
