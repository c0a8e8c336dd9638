//! A multirotor's heights from its motor currents: the current-based estimator on nominal
//! constants (paper 000's eq. 10 inverted per rotor), the plane fit through the rotors' heights
//! — the true heights for the score, the estimated ones for the estimate — and the fit handed
//! to the navigation filter at the filter's rate.

use super::super::nav::Nav;
use super::super::rotors::{RotorCommand, RotorSample, estimator_inputs};
use super::sample::Estimate;
use crate::estimate::current::CurrentEstimator;
use crate::estimate::plane_fit::PlaneFit;
use crate::sim::scene::Scene;

/// The current-based estimator and the plane fit of one multirotor.
pub(crate) struct CurrentHeights {
    estimator: Option<CurrentEstimator>,
    plane: PlaneFit,
    plane_covariance: [[f64; 3]; 3],
    /// The hub centroid's height above the body origin, body frame, m.
    pub(crate) hub_centroid_z_m: f64,
    /// Per rotor: heights, measured currents and required thrusts, speed references.
    scratch: [Vec<f64>; 3],
}

impl CurrentHeights {
    /// The estimator (when enabled) and the fit over the hubs of `rotors` rotors.
    pub(crate) fn new(
        estimator: Option<CurrentEstimator>,
        plane: PlaneFit,
        hub_centroid_z_m: f64,
        rotors: usize,
    ) -> Self {
        Self {
            estimator,
            plane_covariance: plane.unit_covariance(),
            plane,
            hub_centroid_z_m,
            scratch: [vec![0.0; rotors], vec![0.0; rotors], vec![0.0; rotors]],
        }
    }

    /// Whether the estimator runs.
    pub(crate) fn enabled(&self) -> bool {
        self.estimator.is_some()
    }

    /// Whether the estimate can be used: the estimator runs and no rotor is saturated.
    pub(crate) fn usable(&self) -> bool {
        self.estimator.as_ref().is_some_and(|e| !e.any_saturated())
    }

    /// The plane through the rotors' true heights (the hub centroid's height, m) and whether
    /// every rotor is in ground effect: over a surface below the estimator's ceiling (below
    /// `cutoff_m` without an estimator).
    pub(crate) fn truth(&mut self, rotors: &[RotorSample], cutoff_m: f64) -> (f64, bool) {
        let ceiling = self.estimator.as_ref().map_or(cutoff_m, |e| e.ceiling_m());
        // Not the estimated heights' slot, which [`Self::offer`] reads.
        let [_, heights, _] = &mut self.scratch;
        let mut in_ge = true;
        for (h, rs) in heights.iter_mut().zip(rotors) {
            *h = rs.height_m;
            in_ge &= rs.surface_hit && rs.height_m < ceiling;
        }
        (self.plane.fit(heights).0, in_ge)
    }

    /// Runs the estimator over `ctl_dt_s` on the measured currents of `rotors` and the
    /// `commands` they flew under, writing each rotor's estimate into `rotors` and the plane
    /// fit through them into `out`.
    pub(crate) fn update(
        &mut self,
        rotors: &mut [RotorSample],
        commands: &[RotorCommand],
        ctl_dt_s: f64,
        out: &mut Estimate,
    ) {
        let Some(est) = self.estimator.as_mut() else {
            return;
        };
        estimator_inputs(rotors, commands, &mut self.scratch);
        // The first row holds the currents, then the heights estimated from them.
        let [heights, req, wref] = &mut self.scratch;
        est.update(heights, req, wref, ctl_dt_s);
        for ((h, rs), e) in heights.iter_mut().zip(rotors.iter_mut()).zip(&est.rotors) {
            *h = e.height_m;
            rs.height_est_m = e.height_m;
            rs.est_saturated = e.saturated;
            rs.current_ratio = e.current_ratio;
        }
        let (z, roll, pitch) = self.plane.fit(heights);
        out.on = true;
        out.z_m = z;
        out.roll_rad = roll;
        out.pitch_rad = pitch;
    }

    /// Offers the last [`Self::update`]'s fit to the filter of `nav` when it is due — not
    /// before `feedback_from_s` (the take-off, the estimator's own transient) nor with a rotor
    /// saturated.
    pub(crate) fn offer(&self, nav: &mut Nav, t_s: f64, feedback_from_s: f64, scene: &Scene) {
        let Some(est) = self.estimator.as_ref() else {
            return;
        };
        if est.any_saturated() || t_s < feedback_from_s {
            nav.skip_currents();
        } else if t_s + 1e-9 >= nav.next_currents_s {
            let fit = self.plane.coefficients(&self.scratch[0]);
            nav.fuse_currents(fit, &self.plane_covariance, scene, self.hub_centroid_z_m);
            nav.next_currents_s = t_s + nav.current_period_s();
        }
    }
}
