//! Injected faults on a multirotor ([`crate::config::faults`] says what breaks and when): each
//! one's schedule on its vehicle and the record of how the vehicle fared afterwards — the largest
//! distance from its reference and whether it stayed within the fault's bound. Crashes are the
//! run's contact events after the fault.

pub use crate::config::faults::{FaultKind, FaultSpec};
use serde::Serialize;

/// How a vehicle fared after one fault.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultReport {
    /// When it happened, s.
    pub t_s: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: FaultKind,
    /// Whether the run reached it.
    pub applied: bool,
    /// Largest distance from the reference after it, m.
    pub max_deviation_m: f64,
    /// The bound it was given, m.
    pub bound_m: f64,
    /// Whether the vehicle stayed within the bound and did not crash.
    pub within_bound: bool,
    /// Whether the vehicle touched anything after it (a contact event).
    pub crashed: bool,
}

/// A fault's schedule and record on one vehicle.
#[derive(Debug, Clone)]
pub(crate) struct Fault {
    pub(crate) spec: FaultSpec,
    /// The rotor's index, for rotor faults.
    pub(crate) rotor: Option<usize>,
    pub(crate) applied: bool,
    pub(crate) max_deviation_m: f64,
}

impl Fault {
    pub(crate) fn new(spec: FaultSpec, rotor: Option<usize>) -> Self {
        Self {
            spec,
            rotor,
            applied: false,
            max_deviation_m: 0.0,
        }
    }

    /// Its report, given whether the vehicle touched anything after it.
    pub(crate) fn report(&self, crashed: bool) -> FaultReport {
        FaultReport {
            t_s: self.spec.t_s,
            kind: self.spec.kind.clone(),
            applied: self.applied,
            max_deviation_m: self.max_deviation_m,
            bound_m: self.spec.bound_m,
            within_bound: self.applied && !crashed && self.max_deviation_m <= self.spec.bound_m,
            crashed,
        }
    }
}
