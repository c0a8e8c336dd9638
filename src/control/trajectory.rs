//! Waypoint laps for multirotors. A lap is a list of waypoints, each reached from the previous
//! one along a straight leg whose progress follows a quintic "smootherstep" in time
//! (`10u³ − 15u⁴ + 6u⁵`): velocity and acceleration are continuous (both zero at the waypoints)
//! and the speed peaks at the leg's `speed_m_s` (a leg of length L lasts `1.875·L/v`); the lap
//! repeats `laps` times.

use rapier3d::na::Vector3;
use serde::Deserialize;

/// One waypoint of a lap.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Peak speed on the leg that reaches it, m/s.
    pub speed_m_s: f64,
    /// Hover here before the next leg, s.
    #[serde(default)]
    pub hold_s: f64,
}

/// `[vehicle.trajectory]` of a multirotor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// The lap's waypoints (the lap starts from the first).
    pub waypoints: Vec<Waypoint>,
    /// Laps flown.
    #[serde(default = "d_laps")]
    pub laps: u32,
    /// Hover at the first waypoint before the first lap, s.
    #[serde(default)]
    pub start_hold_s: f64,
}
fn d_laps() -> u32 {
    1
}

#[derive(Debug, Clone, Copy)]
struct Leg {
    t0: f64,
    duration: f64,
    from: Vector3<f64>,
    to: Vector3<f64>,
    lap: u32,
    /// Index of the waypoint this leg goes to (or holds at).
    to_waypoint: usize,
}

/// A reference sample: position, velocity, acceleration, lap index.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrajectorySample {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s².
    pub acceleration_m_s2: [f64; 3],
    /// Lap (from 0); `laps` after the last.
    pub lap: u32,
    /// Index of the waypoint the current leg goes to or holds at (0 while holding at the start).
    pub leg_to: usize,
}

/// A flattened trajectory.
#[derive(Debug, Clone)]
pub struct Trajectory {
    legs: Vec<Leg>,
    start: Vector3<f64>,
    end_time_s: f64,
    laps: u32,
    /// When each lap starts and ends, s.
    pub lap_times_s: Vec<(f64, f64)>,
}

impl Trajectory {
    /// Builds the legs of `laps` laps.
    pub fn new(spec: &TrajectorySpec) -> Self {
        let w = &spec.waypoints;
        let mut legs = Vec::new();
        let mut t = spec.start_hold_s;
        let start = Vector3::from(w[0].position_m);
        let mut lap_times = Vec::new();
        let mut pos = start;
        for lap in 0..spec.laps {
            let lap_start = t;
            for k in 0..w.len() {
                // Each lap flies from the current position through every waypoint, ending at the
                // first again.
                let target = w[(k + 1) % w.len()];
                let to = Vector3::from(target.position_m);
                let len = (to - pos).norm();
                let duration = if len > 0.0 {
                    1.875 * len / target.speed_m_s
                } else {
                    0.0
                };
                let to_waypoint = (k + 1) % w.len();
                legs.push(Leg {
                    t0: t,
                    duration,
                    from: pos,
                    to,
                    lap,
                    to_waypoint,
                });
                t += duration;
                if target.hold_s > 0.0 {
                    legs.push(Leg {
                        t0: t,
                        duration: target.hold_s,
                        from: to,
                        to,
                        lap,
                        to_waypoint,
                    });
                    t += target.hold_s;
                }
                pos = to;
            }
            lap_times.push((lap_start, t));
        }
        Self {
            legs,
            start,
            end_time_s: t,
            laps: spec.laps,
            lap_times_s: lap_times,
        }
    }

    /// Time at which the last lap ends, s.
    pub fn end_time_s(&self) -> f64 {
        self.end_time_s
    }

    /// The reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> TrajectorySample {
        // The last leg that has started (legs are in time order).
        let started = self.legs.partition_point(|l| l.t0 <= t_s);
        let Some(idx) = started.checked_sub(1) else {
            return TrajectorySample {
                position_m: self.start.into(),
                ..Default::default()
            };
        };
        let leg = &self.legs[idx];
        let d = leg.to - leg.from;
        if leg.duration <= 0.0 || t_s >= leg.t0 + leg.duration {
            let after_last = idx + 1 == self.legs.len() && t_s >= self.end_time_s;
            return TrajectorySample {
                position_m: leg.to.into(),
                lap: if after_last { self.laps } else { leg.lap },
                leg_to: leg.to_waypoint,
                ..Default::default()
            };
        }
        let u = (t_s - leg.t0) / leg.duration;
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / leg.duration;
        let dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (leg.duration * leg.duration);
        TrajectorySample {
            position_m: (leg.from + d * s).into(),
            velocity_m_s: (d * ds).into(),
            acceleration_m_s2: (d * dds).into(),
            lap: leg.lap,
            leg_to: leg.to_waypoint,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_is_continuous_in_velocity_and_reaches_the_waypoints() {
        let spec = TrajectorySpec {
            waypoints: vec![
                Waypoint {
                    position_m: [0.0, 0.0, 1.0],
                    speed_m_s: 1.0,
                    hold_s: 0.0,
                },
                Waypoint {
                    position_m: [3.0, 0.0, 1.0],
                    speed_m_s: 2.0,
                    hold_s: 1.0,
                },
                Waypoint {
                    position_m: [3.0, 4.0, 1.0],
                    speed_m_s: 2.0,
                    hold_s: 0.0,
                },
            ],
            laps: 2,
            start_hold_s: 1.0,
        };
        let tr = Trajectory::new(&spec);
        let mut last = tr.sample(0.0);
        let dt = 1e-3;
        let mut t = dt;
        let mut peak: f64 = 0.0;
        while t < tr.end_time_s() + 1.0 {
            let s = tr.sample(t);
            for k in 0..3 {
                assert!(
                    (s.velocity_m_s[k] - last.velocity_m_s[k]).abs() < 0.05,
                    "jump at {t}"
                );
            }
            peak = peak.max(Vector3::from(s.velocity_m_s).norm());
            last = s;
            t += dt;
        }
        assert!((peak - 2.0).abs() < 1e-3, "{peak}");
        assert_eq!(tr.sample(tr.end_time_s() + 0.5).position_m, [0.0, 0.0, 1.0]);
        assert_eq!(tr.lap_times_s.len(), 2);
    }
}
