//! A multirotor's autopilot: what it flies (its trajectory, or a held setpoint), the state it
//! closes its loops on — the truth, the navigation filter's estimate, or in ground effect the
//! current-based height and tilt through a complementary filter — and the cascaded controller
//! with its allocation, which commands the rotors.

use super::super::nav::{Nav, rpy_of};
use super::super::rotors::{Rotors, hub_centroid};
use super::heights::CurrentHeights;
use super::sample::{MultirotorSample, MultirotorSetpoint, Reference};
use crate::config::entry::Feedback;
use crate::control::multirotor::{MultirotorController, MultirotorState};
use crate::control::trajectory::{Trajectory, TrajectorySample};
use crate::sim::scene::Scene;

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

/// A multirotor's reference, feedback selection and controller.
pub(crate) struct Autopilot {
    controller: MultirotorController,
    trajectory: Option<Trajectory>,
    setpoint: MultirotorSetpoint,
    /// Whether it holds the setpoint rather than flying the trajectory.
    hold: bool,
    feedback: Feedback,
    /// Time from which the loops may close on an estimate, s.
    pub(crate) feedback_from_s: f64,
    /// Physics steps per control step.
    pub(crate) control_every: u64,
    filter: HeightFilter,
    /// Per rotor: the allocated thrusts, N.
    thrusts_n: Vec<f64>,
}

impl Autopilot {
    /// The autopilot flying `trajectory` (else holding `start`), with `feedback` from
    /// `feedback_from_s`, at one control step every `control_every` physics steps.
    pub(crate) fn new(
        controller: MultirotorController,
        trajectory: Option<Trajectory>,
        start: MultirotorSetpoint,
        feedback: Feedback,
        feedback_from_s: f64,
        control_every: u64,
        rotors: usize,
    ) -> Self {
        Self {
            controller,
            hold: trajectory.is_none(),
            trajectory,
            setpoint: start,
            feedback,
            feedback_from_s,
            control_every,
            filter: HeightFilter::default(),
            thrusts_n: vec![0.0; rotors],
        }
    }

    /// The trajectory, when it flies one.
    pub(crate) fn trajectory(&self) -> Option<&Trajectory> {
        self.trajectory.as_ref()
    }

    /// Hovers at `sp` instead of following the trajectory from now on.
    pub(crate) fn hold(&mut self, sp: MultirotorSetpoint) {
        self.setpoint = sp;
        self.hold = true;
    }

    /// The reference at `t_s`, with its accelerations for the controller.
    pub(crate) fn target(&self, t_s: f64) -> TrajectorySample {
        match (&self.trajectory, self.hold) {
            (Some(t), false) => t.sample(t_s),
            _ => TrajectorySample {
                position_m: self.setpoint.position_m,
                ..Default::default()
            },
        }
    }

    /// The reference at `t_s`.
    pub(crate) fn reference(&self, t_s: f64) -> Reference {
        let r = self.target(t_s);
        Reference {
            position_m: r.position_m,
            yaw_rad: self.setpoint.yaw_rad,
            lap: r.lap,
        }
    }

    /// One control step of `ctl_dt_s` from the state in `s`: closes the loops on the chosen
    /// feedback and commands `rotors`; returns whether the height and tilt fed back came from
    /// the currents.
    pub(crate) fn control(
        &mut self,
        s: &MultirotorSample,
        heights: &CurrentHeights,
        nav: Option<&Nav>,
        scene: &Scene,
        rotors: &mut Rotors,
        ctl_dt_s: f64,
    ) -> bool {
        let truth = &s.truth;
        let on_estimate = self.feedback == Feedback::Estimate && s.t_s >= self.feedback_from_s;
        let mut state = MultirotorState {
            position_m: truth.position_m,
            velocity_m_s: truth.velocity_m_s,
            rpy_rad: truth.rpy_rad,
            rates_rad_s: truth.rates_rad_s,
        };
        let mut fed_back = false;
        if self.feedback == Feedback::Ekf
            && let Some(e) = nav.and_then(|n| n.ekf.as_ref())
        {
            let st = e.state();
            state.position_m = st.position_m;
            state.velocity_m_s = st.velocity_m_s;
            state.rpy_rad = rpy_of(&e.attitude());
            state.rates_rad_s = e.rates_rad_s();
        } else if on_estimate && heights.usable() {
            // The surface under the hub centroid, from the map: the estimate is a height above it.
            let c = hub_centroid(&s.rotors);
            let elevation = scene.elevation_m(c.x, c.y);
            let h = &mut self.filter;
            if !h.active {
                *h = HeightFilter {
                    z_m: truth.z_plane_m,
                    roll_rad: truth.rpy_rad[0],
                    pitch_rad: truth.rpy_rad[1],
                    active: true,
                };
            }
            let l = HEIGHT_FILTER_RAD_S;
            let est = &s.estimate;
            h.z_m += ctl_dt_s * (truth.velocity_m_s[2] + l * (est.z_m - h.z_m));
            h.roll_rad += ctl_dt_s * (state.rates_rad_s[0] + l * (est.roll_rad - h.roll_rad));
            h.pitch_rad += ctl_dt_s * (state.rates_rad_s[1] + l * (est.pitch_rad - h.pitch_rad));
            let tilt = h.roll_rad.cos() * h.pitch_rad.cos();
            state.position_m[2] = elevation + h.z_m - heights.hub_centroid_z_m * tilt;
            state.rpy_rad[0] = h.roll_rad;
            state.rpy_rad[1] = h.pitch_rad;
            fed_back = true;
        } else {
            self.filter.active = false;
        }
        let r = self.target(s.t_s);
        let cmd = self
            .controller
            .update(&state, &r, self.setpoint.yaw_rad, ctl_dt_s);
        self.controller.allocate(&cmd.wrench, &mut self.thrusts_n);
        rotors.command_thrusts(&self.thrusts_n, None);
        rotors.require_thrust(cmd.thrust_required_per_rotor_n);
        fed_back
    }
}
