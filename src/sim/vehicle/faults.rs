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

/// A vehicle's faults in the order given, applied when their time comes.
#[derive(Debug, Clone, Default)]
pub(crate) struct Faults {
    list: Vec<Fault>,
}

impl Faults {
    /// The faults of `specs`, rotor faults found among `rotor_names` (in rotor order).
    pub(crate) fn new<'a>(
        specs: &[FaultSpec],
        rotor_names: impl Iterator<Item = &'a str> + Clone,
    ) -> Self {
        let list = specs
            .iter()
            .map(|f| {
                let rotor = f
                    .kind
                    .rotor()
                    .and_then(|name| rotor_names.clone().position(|r| r == name));
                Fault::new(f.clone(), rotor)
            })
            .collect();
        Self { list }
    }

    /// Whether there are none.
    pub(crate) fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The faults whose time has come and that have not been applied yet, marked applied.
    pub(crate) fn due(&mut self, t_s: f64) -> impl Iterator<Item = &Fault> {
        self.list
            .iter_mut()
            .filter(move |f| !f.applied && t_s + 1e-12 >= f.spec.t_s)
            .map(|f| {
                f.applied = true;
                &*f
            })
    }

    /// Folds a distance from the reference into every applied fault's record.
    pub(crate) fn track(&mut self, deviation_m: f64) {
        for f in self.list.iter_mut().filter(|f| f.applied) {
            f.max_deviation_m = f.max_deviation_m.max(deviation_m);
        }
    }

    /// How the vehicle fared after each; `crashed_after` tells whether it touched anything at
    /// or after a time.
    pub(crate) fn reports(&self, crashed_after: impl Fn(f64) -> bool) -> Vec<FaultReport> {
        self.list
            .iter()
            .map(|f| f.report(f.applied && crashed_after(f.spec.t_s)))
            .collect()
    }
}
