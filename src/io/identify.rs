//! The points of paper 000's Fig. 4 from a run's `timeseries.csv`: one rotor's true height and
//! current ratio (`rotor<i>_height_m`, `rotor<i>_current_ratio` of the signal table,
//! [`crate::io::columns::ROTOR`]) from a time on, for [`crate::estimate::identify::fit`].

use crate::error::{Error, Result};
use crate::io::table::Columns;
use std::path::Path;

/// Reads `(rotor{i}_height_m, rotor{i}_current_ratio)` from a `timeseries.csv` written with the
/// estimator on, keeping rows with `t_s ≥ from_s` and a finite ratio in (0, 2).
pub fn read_points(path: &Path, rotor: usize, from_s: f64) -> Result<Vec<(f64, f64)>> {
    let c = Columns::read(path)?;
    // The rotors the CSV holds: a rotor it does not have is named as such.
    let rotors = (1..)
        .take_while(|i| c.get(&format!("rotor{i}_height_m")).is_some())
        .count();
    if rotors > 0 && !(1..=rotors).contains(&rotor) {
        return Err(Error::invalid(
            path,
            "rotor",
            format!("rotor {rotor}: the vehicle has rotors 1 to {rotors}"),
        ));
    }
    let col = |name: String| -> Result<&[f64]> {
        c.get(&name).ok_or_else(|| Error::UnknownName {
            path: path.to_path_buf(),
            kind: "column (run the world with the estimator enabled)",
            name,
            known: Vec::new(),
        })
    };
    let t = col("t_s".into())?;
    let h = col(format!("rotor{rotor}_height_m"))?;
    let r = col(format!("rotor{rotor}_current_ratio"))?;
    Ok(t.iter()
        .zip(h)
        .zip(r)
        .filter(|((tv, hv), rv)| {
            **tv >= from_s && rv.is_finite() && **rv > 0.0 && **rv < 2.0 && hv.is_finite()
        })
        .map(|((_, hv), rv)| (*hv, *rv))
        .collect())
}
