//! The headline metrics of each vehicle kind, declared once: the few keys of its
//! `metrics.json` that `dronecoil sweep` prints per run on the terminal and draws by default
//! (`--plot` without `--plot-metric`), each with a label and a display scale and unit. Each key
//! is a scalar that the kind's metrics write (a test checks them against real runs), so a
//! sweep's `sweep.csv` holds it as `<vehicle>.<key>`.

use super::VehicleMetrics;

/// One headline metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Headline {
    /// Its key in the vehicle's `metrics.json` (ending in its SI unit's suffix); in a sweep's
    /// table, the column `<vehicle>.<key>`.
    pub key: &'static str,
    /// What it is, for the terminal.
    pub label: &'static str,
    /// The displayed value is the metric times this (1e3: m to mm, rad to mrad).
    pub scale: f64,
    /// The displayed unit.
    pub unit: &'static str,
}

impl Headline {
    /// `label value unit`, the value scaled with three decimals (`—` when missing or not
    /// finite): `z track max 1.234 mm`.
    pub fn show(&self, value: Option<f64>) -> String {
        let v = value
            .filter(|v| v.is_finite())
            .map_or("—".to_string(), |v| format!("{:.3}", v * self.scale));
        format!("{} {v} {}", self.label, self.unit)
    }
}

/// A vehicle kind's headline metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KindHeadlines {
    /// The kind: `bench` or `multirotor`.
    pub kind: &'static str,
    /// The metrics a sweep prints per run, in order.
    pub metrics: &'static [Headline],
    /// The metric a sweep's figure draws by default.
    pub figure: &'static str,
}

const fn mm(key: &'static str, label: &'static str) -> Headline {
    Headline {
        key,
        label,
        scale: 1e3,
        unit: "mm",
    }
}

const fn mrad(key: &'static str, label: &'static str) -> Headline {
    Headline {
        key,
        label,
        scale: 1e3,
        unit: "mrad",
    }
}

/// The bench's: altitude tracking, the current-based estimate's height and pitch errors over
/// the steady windows; its figure is the mean height-estimate error (Table II's column).
pub const BENCH: KindHeadlines = KindHeadlines {
    kind: "bench",
    metrics: &[
        mm("z_track_max_abs_err_m", "z track max"),
        mm("z_est_mean_err_m", "z est mean err"),
        mm("z_est_rmsd_m", "z est rmsd"),
        mrad("pitch_est_rmsd_rad", "pitch est rmsd"),
    ],
    figure: "z_est_mean_err_m",
};

/// A multirotor's: position tracking, the current-based estimate's height, roll and pitch
/// errors in ground effect; its figure is the mean height-estimate error in ground effect.
pub const MULTIROTOR: KindHeadlines = KindHeadlines {
    kind: "multirotor",
    metrics: &[
        mm("position_track_rmse_m", "position track rms"),
        mm("z_est_rmsd_m", "z est rmsd"),
        mrad("roll_est_rmsd_rad", "roll est rmsd"),
        mrad("pitch_est_rmsd_rad", "pitch est rmsd"),
    ],
    figure: "z_est_mean_err_m",
};

/// Every kind, in the order [`KindHeadlines::of_keys`] tries them.
pub const KINDS: &[KindHeadlines] = &[BENCH, MULTIROTOR];

impl KindHeadlines {
    /// The headlines of a vehicle's metrics.
    pub fn of(metrics: &VehicleMetrics) -> &'static KindHeadlines {
        match metrics {
            VehicleMetrics::Bench(_) => &BENCH,
            VehicleMetrics::Multirotor(_) => &MULTIROTOR,
        }
    }

    /// The first kind whose every headline key (and figure) `has` — how a sweep's row, which
    /// holds keys only, tells its vehicles' kinds apart. `None` when no kind's keys are all
    /// there (a failed run's empty row).
    pub fn of_keys(has: impl Fn(&str) -> bool) -> Option<&'static KindHeadlines> {
        KINDS
            .iter()
            .find(|k| k.metrics.iter().all(|h| has(h.key)) && has(k.figure))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::world::World;
    use crate::io::run::{RunOptions, run};
    use std::path::Path;

    /// The metrics of each vehicle of a shipped world run for 0.05 s, as `metrics.json` holds
    /// them.
    fn metrics_of(world: &str) -> Vec<(&'static KindHeadlines, serde_json::Value)> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("worlds")
            .join(world);
        let overrides = [("duration_s".to_string(), "0.05".to_string())];
        let w = World::load_with_overrides(&path, &overrides).expect("a shipped world");
        let out = run(&w, &RunOptions::default()).expect("a run");
        assert!(out.error.is_none(), "{world}: {:?}", out.error);
        (out.vehicles.iter())
            .map(|(_, m)| {
                let json = serde_json::to_value(m).expect("metrics serialise");
                (KindHeadlines::of(m), json)
            })
            .collect()
    }

    #[test]
    fn every_headline_key_is_a_scalar_the_kinds_metrics_write() {
        let mut seen = Vec::new();
        for world in ["bench_hover_pitch.toml", "quad_current_noise.toml"] {
            for (kind, json) in metrics_of(world) {
                let map = json.as_object().expect("an object");
                let keys = kind.metrics.iter().map(|h| h.key);
                for key in keys.chain(std::iter::once(kind.figure)) {
                    // A number, or null where it has no value: a column of the sweep's table
                    // either way.
                    let v = map.get(key);
                    assert!(
                        v.is_some_and(|v| v.is_number() || v.is_null()),
                        "{world}: the {} metrics write no scalar `{key}`: {v:?}",
                        kind.kind
                    );
                }
                // A sweep's row tells the kind from its keys alone.
                assert_eq!(
                    KindHeadlines::of_keys(|k| map.contains_key(k)).map(|k| k.kind),
                    Some(kind.kind),
                    "{world}"
                );
                seen.push(kind.kind);
            }
        }
        assert_eq!(seen, ["bench", "multirotor"]);
        assert!(KindHeadlines::of_keys(|_| false).is_none());
    }

    #[test]
    fn the_display_unit_is_the_keys_unit_scaled() {
        for kind in KINDS {
            for h in kind.metrics {
                let (si, factor) = match h.unit {
                    "mm" => ("_m", 1e3),
                    "mrad" => ("_rad", 1e3),
                    "m" => ("_m", 1.0),
                    "rad" => ("_rad", 1.0),
                    other => panic!("no rule for the display unit {other}"),
                };
                assert!(h.key.ends_with(si), "`{}` shown in {}", h.key, h.unit);
                assert_eq!(h.scale, factor, "`{}`", h.key);
            }
        }
        assert_eq!(BENCH.metrics[0].show(Some(0.0012)), "z track max 1.200 mm");
        assert_eq!(BENCH.metrics[0].show(Some(f64::NAN)), "z track max — mm");
        assert_eq!(BENCH.metrics[0].show(None), "z track max — mm");
    }
}
