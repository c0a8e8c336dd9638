//! `[[vehicle.fault]]`: what breaks on a multirotor and when (a rotor's loss of thrust or stop,
//! a current sensor's bias or dropout, a gyro bias step, a GNSS outage), and the bound the vehicle
//! should stay within afterwards. The simulation's record of each is
//! [`crate::sim::vehicle::faults`].

use serde::{Deserialize, Serialize};

/// One `[[vehicle.fault]]`. (Unknown keys are refused by [`FaultKind`], which takes every key
/// but these two.)
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct FaultSpec {
    /// When it happens, s.
    pub t_s: f64,
    /// What happens.
    #[serde(flatten)]
    pub kind: FaultKind,
    /// The distance from the reference the vehicle should stay within afterwards, m.
    #[serde(default = "d_bound")]
    pub bound_m: f64,
}

fn d_bound() -> f64 {
    0.3
}

/// What a fault does.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// A rotor keeps only `1 − fraction` of its thrust (a damaged propeller or a weak ESC: the
    /// loss of actuator effectiveness of fault-tolerant control).
    MotorLoss {
        /// The rotor's link.
        rotor: String,
        /// The fraction of thrust lost, 0–1.
        fraction: f64,
    },
    /// A rotor stops: its ESC commands zero speed from then on.
    RotorStop {
        /// The rotor's link.
        rotor: String,
    },
    /// A rotor's current sensor reads `bias_a` high.
    CurrentBias {
        /// The rotor's link.
        rotor: String,
        /// The bias, A.
        bias_a: f64,
    },
    /// A rotor's current sensor stops: it reads 0 A.
    CurrentDropout {
        /// The rotor's link.
        rotor: String,
    },
    /// The gyroscope's bias steps by `rate_rad_s`.
    GyroBias {
        /// The step, body frame, rad/s.
        rate_rad_s: [f64; 3],
    },
    /// GNSS fixes stop for `duration_s` (for good when absent).
    GnssOutage {
        /// How long, s.
        #[serde(default)]
        duration_s: Option<f64>,
    },
}

impl FaultKind {
    /// The rotor it names, if any.
    pub fn rotor(&self) -> Option<&str> {
        match self {
            FaultKind::MotorLoss { rotor, .. }
            | FaultKind::RotorStop { rotor }
            | FaultKind::CurrentBias { rotor, .. }
            | FaultKind::CurrentDropout { rotor } => Some(rotor),
            _ => None,
        }
    }

    /// Checks the values; returns the offending field and why.
    pub(crate) fn validate(&self) -> Result<(), (&'static str, String)> {
        match self {
            FaultKind::MotorLoss { fraction, .. } if !(0.0..=1.0).contains(fraction) => {
                Err(("fraction", format!("must be within 0–1, got {fraction}")))
            }
            FaultKind::CurrentBias { bias_a, .. } if !bias_a.is_finite() => {
                Err(("bias_a", "must be finite".into()))
            }
            FaultKind::GyroBias { rate_rad_s } if rate_rad_s.iter().any(|r| !r.is_finite()) => {
                Err(("rate_rad_s", "must be finite".into()))
            }
            FaultKind::GnssOutage {
                duration_s: Some(d),
            } if !(d.is_finite() && *d > 0.0) => {
                Err(("duration_s", format!("must be finite and > 0, got {d}")))
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_by_kind_and_refuse_unknown_keys() {
        let f: FaultSpec =
            toml::from_str("t_s = 2.0\nkind = \"motor_loss\"\nrotor = \"rotor1\"\nfraction = 0.3")
                .expect("a motor loss");
        assert_eq!(f.bound_m, 0.3);
        assert_eq!(
            f.kind,
            FaultKind::MotorLoss {
                rotor: "rotor1".into(),
                fraction: 0.3
            }
        );
        assert!(
            toml::from_str::<FaultSpec>("t_s = 2.0\nkind = \"gyro_bias\"\nrate = [0, 0, 1]")
                .is_err()
        );
        assert!(toml::from_str::<FaultSpec>("t_s = 2.0\nkind = \"melt\"").is_err());
    }
}
