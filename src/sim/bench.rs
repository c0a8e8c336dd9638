//! The bench's control step and the current-based estimator's step (eq. 16 or the plane fit,
//! the observer, and the differentiators for closing the loops on the estimate).

use super::{BenchFeedback, BenchReference, Feedback, Simulation, schedule_accel};

/// Filtered derivatives of the estimate, for closing the loops on it.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct EstimateRates {
    pub(super) z_last: f64,
    pub(super) pitch_last: f64,
    pub(super) vz: f64,
    pub(super) pitch_rate: f64,
    pub(super) started: bool,
}

/// Cutoff of the differentiators applied to the estimate, rad/s.
const EST_DIFF_CUTOFF_RAD_S: f64 = 150.0;

impl Simulation {
    pub(super) fn control_bench(&mut self, ctl_dt: f64) {
        {
            let s = &self.sample;
            let on_estimate =
                self.feedback == Feedback::Estimate && s.t_s >= self.estimate_feedback_from_s;
            let fb = match on_estimate {
                false => BenchFeedback {
                    z_m: s.z_m,
                    vz_m_s: s.vz_m_s,
                    pitch_rad: s.pitch_rad,
                    pitch_rate_rad_s: s.pitch_rate_rad_s,
                },
                true => match &self.observer {
                    Some(o) => BenchFeedback {
                        z_m: o.z_m,
                        vz_m_s: o.vz_m_s,
                        pitch_rad: o.pitch_rad,
                        pitch_rate_rad_s: o.pitch_rate_rad_s,
                    },
                    None => BenchFeedback {
                        z_m: s.z_est_m,
                        vz_m_s: self.est_rates.vz,
                        pitch_rad: s.pitch_est_rad,
                        pitch_rate_rad_s: self.est_rates.pitch_rate,
                    },
                },
            };
            let t = s.t_s;
            let reference = BenchReference {
                z_m: s.z_ref_m,
                z_acc_m_s2: schedule_accel(&self.z_segments, self.z0, t),
                pitch_rad: s.pitch_ref_rad,
                pitch_acc_rad_s2: schedule_accel(&self.pitch_segments, self.pitch0, t),
            };
            let cmd = self.controller.update(&fb, &reference, ctl_dt);
            for (i, r) in self.rotors.iter().enumerate() {
                let f = cmd.rotor_thrust_n.get(i).copied().unwrap_or(0.0);
                let rs = &mut self.sample.rotors[i];
                rs.thrust_ref_n = f;
                rs.thrust_req_n = cmd.rotor_thrust_required_n.get(i).copied().unwrap_or(f);
                rs.omega_ref_rad_s = r.propeller.omega_for_thrust(f);
            }
        }
    }

    /// Runs the estimator on the measured currents and the last commands, and the
    /// differentiators of its output.
    pub(super) fn estimate(&mut self, ctl_dt: f64) {
        let Some(est) = self.estimator.as_mut() else {
            let s = &mut self.sample;
            s.z_est_m = s.z_m;
            s.pitch_est_rad = s.pitch_rad;
            s.z_obs_m = s.z_m;
            s.pitch_obs_rad = s.pitch_rad;
            return;
        };
        let [meas, req, wref] = &mut self.scratch;
        for (i, r) in self.sample.rotors.iter().enumerate() {
            meas[i] = r.current_meas_a;
            // Before the first control step there is no command yet: use the hover share.
            req[i] = r.thrust_req_n;
            wref[i] = r.omega_ref_rad_s;
        }
        est.update(meas, req, wref, ctl_dt);
        let (z, pitch) = match &self.quad {
            Some(q) => {
                for (h, e) in meas.iter_mut().zip(&est.rotors) {
                    *h = e.height_m;
                }
                let (z, roll, pitch) = q.plane.fit(meas);
                if let Some(f) = self.sample.flight.as_mut() {
                    f.roll_est_rad = roll;
                }
                (z, pitch)
            }
            None => est.altitude_pitch(),
        };
        if let Some(o) = self.observer.as_mut() {
            est.predicted_speeds(wref);
            o.update(wref, est.nominal(), z, pitch, ctl_dt);
            self.sample.z_obs_m = o.z_m;
            self.sample.pitch_obs_rad = o.pitch_rad;
        }
        for (rs, e) in self.sample.rotors.iter_mut().zip(&est.rotors) {
            rs.height_est_m = e.height_m;
            rs.est_saturated = e.saturated;
            rs.current_ratio = e.current_ratio;
        }
        let s = &mut self.sample;
        s.z_est_m = z;
        s.pitch_est_rad = pitch;
        if self.observer.is_none() {
            s.z_obs_m = z;
            s.pitch_obs_rad = pitch;
        }
        s.estimator_on = true;
        let d = &mut self.est_rates;
        if !d.started {
            d.z_last = z;
            d.pitch_last = pitch;
            d.started = true;
        }
        let a = 1.0 - (-EST_DIFF_CUTOFF_RAD_S * ctl_dt).exp();
        d.vz += a * ((z - d.z_last) / ctl_dt - d.vz);
        d.pitch_rate += a * ((pitch - d.pitch_last) / ctl_dt - d.pitch_rate);
        d.z_last = z;
        d.pitch_last = pitch;
    }
}
