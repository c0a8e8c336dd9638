//! Vehicle files for paper 001's sizing (`models/vehicles/*.toml`): platform, propeller, drive
//! efficiency, optional battery and atmosphere, plus the paper's measured values.

use crate::error::{Error, Result};
use crate::power::battery::DischargeLaw;
use crate::util::toml as toml_util;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Standard gravity used by paper 001, m/s².
pub(crate) const G_M_S2: f64 = 9.81;
/// Specific gas constant of dry air, J/(kg·K).
pub(crate) const R_AIR: f64 = 287.05;

/// The vehicle-file schema.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// The platform.
    pub vehicle: Platform,
    /// The propellers (all the same).
    pub propeller: PropellerGeometry,
    /// Drive (ESC + motor + cables) efficiency.
    pub drive: Drive,
    /// The battery pack, if endurance and sizing are wanted.
    #[serde(default)]
    pub battery: Option<BatterySpec>,
    /// Air.
    pub atmosphere: Atmosphere,
    /// The paper's measured values, for comparison.
    #[serde(default)]
    pub measured: Option<Measured>,
}

/// Platform data.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Platform {
    /// Name.
    pub name: String,
    /// Number of rotors N.
    pub rotors: u32,
    /// Take-off mass, kg (or give `empty_weight_n` and a battery mass).
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Operative empty weight W_0, N (the battery's weight is added).
    #[serde(default)]
    pub empty_weight_n: Option<f64>,
    /// Rotor dihedral ψ, degrees.
    #[serde(default)]
    pub dihedral_deg: f64,
    /// Rotor tilt φ, degrees.
    #[serde(default)]
    pub tilt_deg: f64,
    /// Power of avionics and payload P_s, W.
    pub avionics_power_w: f64,
}

/// Propeller data (Table 1 of paper 001).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerGeometry {
    /// Diameter D, inches.
    pub diameter_in: f64,
    /// Nominal advance pitch Γ, inches.
    pub pitch_in: f64,
    /// Mean aerodynamic chord c̄, m.
    pub mean_chord_m: f64,
    /// Chord at 75 % radius c_75, m.
    pub chord_75_m: f64,
    /// Blades B.
    #[serde(default = "d_blades")]
    pub blades: u32,
}
fn d_blades() -> u32 {
    2
}

/// Drive efficiency: a constant or the polynomial surface η_e(Ω, Q) of section 5.2.2.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Constant η_e.
    #[serde(default)]
    pub efficiency: Option<f64>,
    /// η_e = p00 + p10 Ω + p01 Q + p20 Ω² + p11 Ω Q + p02 Q².
    #[serde(default)]
    pub efficiency_poly: Option<EfficiencyPoly>,
}

/// Coefficients of η_e(Ω [rad/s], Q [N·m]).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EfficiencyPoly {
    /// Constant.
    pub p00: f64,
    /// Ω.
    pub p10: f64,
    /// Q.
    pub p01: f64,
    /// Ω².
    pub p20: f64,
    /// Ω·Q.
    pub p11: f64,
    /// Q².
    pub p02: f64,
}

impl Drive {
    /// η_e at rotor speed `omega_rad_s` and torque `torque_nm`.
    pub(crate) fn efficiency_at(&self, omega_rad_s: f64, torque_nm: f64) -> f64 {
        if let Some(p) = &self.efficiency_poly {
            let (w, q) = (omega_rad_s, torque_nm);
            p.p00 + p.p10 * w + p.p01 * q + p.p20 * w * w + p.p11 * w * q + p.p02 * q * q
        } else {
            self.efficiency.unwrap_or(f64::NAN)
        }
    }
}

/// A Li-Po pack.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatterySpec {
    /// Cells in series N_s.
    pub cells_series: u32,
    /// Nominal capacity C_0, Ah.
    pub capacity_ah: f64,
    /// Mass, kg (gives χ = W_b/(V_0·C_0)).
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Weight/energy ratio χ, N/Wh (when the mass is not given).
    #[serde(default)]
    pub weight_energy_ratio_n_per_wh: Option<f64>,
    /// Nominal voltage V_0, V (default 3.7 V a cell).
    #[serde(default)]
    pub nominal_voltage_v: Option<f64>,
    /// Discharge fraction K.
    pub discharge_fraction: f64,
    /// Temperature of the pack for eqs. (23)–(25), °C (default: the air's, else 23 °C).
    #[serde(default)]
    pub temperature_c: Option<f64>,
    /// δ overriding eqs. (21)–(25).
    #[serde(default)]
    pub delta: Option<f64>,
    /// ε overriding eqs. (21)–(25).
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// β overriding eqs. (21)–(25).
    #[serde(default)]
    pub beta: Option<f64>,
}

/// Air: temperature and pressure, or density and viscosity directly.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Temperature, °C.
    #[serde(default)]
    pub temperature_c: Option<f64>,
    /// Static pressure, Pa.
    #[serde(default)]
    pub pressure_pa: Option<f64>,
    /// Density, kg/m³.
    #[serde(default)]
    pub density_kg_m3: Option<f64>,
    /// Dynamic viscosity, Pa·s.
    #[serde(default)]
    pub viscosity_pa_s: Option<f64>,
}

/// Air density by the ideal-gas law, kg/m³.
pub fn air_density(temperature_c: f64, pressure_pa: f64) -> f64 {
    pressure_pa / (R_AIR * (temperature_c + 273.15))
}

/// Air viscosity by Sutherland's law, Pa·s.
pub fn air_viscosity(temperature_c: f64) -> f64 {
    let t = temperature_c + 273.15;
    1.458e-6 * t.powf(1.5) / (t + 110.4)
}

impl Atmosphere {
    /// (ρ, μ).
    pub fn density_viscosity(&self) -> (f64, f64) {
        let rho = self.density_kg_m3.unwrap_or_else(|| {
            air_density(
                self.temperature_c.unwrap_or(15.0),
                self.pressure_pa.unwrap_or(101_325.0),
            )
        });
        let mu = self
            .viscosity_pa_s
            .unwrap_or_else(|| air_viscosity(self.temperature_c.unwrap_or(15.0)));
        (rho, mu)
    }
}

/// Values the paper measured.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    /// Battery power at hover, W.
    #[serde(default)]
    pub battery_power_w: Option<f64>,
    /// Hover endurance, min.
    #[serde(default)]
    pub endurance_min: Option<f64>,
}

/// A vehicle as paper 001's sizing sees it: a loaded, validated vehicle file (not the simulated
/// `sim::Vehicle`).
#[derive(Debug, Clone)]
pub struct SizingVehicle {
    /// The file.
    pub path: PathBuf,
    /// Its contents.
    pub file: VehicleFile,
    /// Warnings (values outside the fits' range) that do not stop the prediction.
    pub warnings: Vec<String>,
}

impl SizingVehicle {
    /// Reads and validates a vehicle file.
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_source(path, &toml_util::read_text(path)?)
    }

    /// A vehicle from the text of a vehicle file; `path` names the file in errors.
    pub fn from_source(path: &Path, src: &str) -> Result<Self> {
        let file: VehicleFile = toml_util::from_str(path, src)?;
        let mut v = SizingVehicle {
            path: path.to_path_buf(),
            file,
            warnings: Vec::new(),
        };
        v.validate(src)?;
        Ok(v)
    }

    fn validate(&mut self, src: &str) -> Result<()> {
        let err = |field: &str, message: String| Error::Invalid {
            path: self.path.clone(),
            line: toml_util::locate(src, field),
            field: field.to_string(),
            message,
        };
        let pos = |field: &str, v: f64| crate::util::check::positive(v).map_err(|m| err(field, m));
        let f = &self.file;
        if f.vehicle.rotors == 0 {
            return Err(err("vehicle.rotors", "must be ≥ 1".into()));
        }
        match (f.vehicle.mass_kg, f.vehicle.empty_weight_n) {
            (Some(m), None) => pos("vehicle.mass_kg", m)?,
            (None, Some(w)) => {
                pos("vehicle.empty_weight_n", w)?;
                if f.battery.and_then(|b| b.mass_kg).is_none() {
                    return Err(err(
                        "vehicle.empty_weight_n",
                        "needs `battery.mass_kg` to make the take-off weight".into(),
                    ));
                }
            }
            (Some(_), Some(_)) => {
                return Err(err(
                    "vehicle.mass_kg",
                    "give either mass_kg or empty_weight_n, not both".into(),
                ));
            }
            (None, None) => {
                return Err(err(
                    "vehicle",
                    "missing field `mass_kg` (or `empty_weight_n`)".into(),
                ));
            }
        }
        crate::util::check::non_negative(f.vehicle.avionics_power_w)
            .map_err(|m| err("vehicle.avionics_power_w", m))?;
        for (k, v) in [
            ("vehicle.dihedral_deg", f.vehicle.dihedral_deg),
            ("vehicle.tilt_deg", f.vehicle.tilt_deg),
        ] {
            if !(v.is_finite() && v.abs() < 60.0) {
                return Err(err(k, format!("must be finite and below 60°, got {v}")));
            }
        }
        let p = &f.propeller;
        pos("propeller.diameter_in", p.diameter_in)?;
        pos("propeller.pitch_in", p.pitch_in)?;
        pos("propeller.mean_chord_m", p.mean_chord_m)?;
        pos("propeller.chord_75_m", p.chord_75_m)?;
        if p.blades == 0 {
            return Err(err("propeller.blades", "must be ≥ 1".into()));
        }
        match (f.drive.efficiency, f.drive.efficiency_poly) {
            (Some(e), None) => {
                if !(e.is_finite() && e > 0.0 && e <= 1.0) {
                    return Err(err(
                        "drive.efficiency",
                        format!("must be in (0, 1], got {e}"),
                    ));
                }
            }
            (None, Some(_)) => {}
            _ => {
                return Err(err(
                    "drive",
                    "give exactly one of `efficiency` or `[drive.efficiency_poly]`".into(),
                ));
            }
        }
        if let Some(b) = &f.battery {
            if b.cells_series == 0 {
                return Err(err("battery.cells_series", "must be ≥ 1".into()));
            }
            pos("battery.capacity_ah", b.capacity_ah)?;
            if !(b.discharge_fraction > 0.0 && b.discharge_fraction <= 1.0) {
                return Err(err(
                    "battery.discharge_fraction",
                    format!("must be in (0, 1], got {}", b.discharge_fraction),
                ));
            }
            if let Some(m) = b.mass_kg {
                pos("battery.mass_kg", m)?;
            }
            if let Some(x) = b.weight_energy_ratio_n_per_wh {
                pos("battery.weight_energy_ratio_n_per_wh", x)?;
            }
            if let Some(v) = b.nominal_voltage_v {
                pos("battery.nominal_voltage_v", v)?;
            }
            if let Some(d) = b.delta {
                pos("battery.delta", d)?;
            }
            if let Some(beta) = b.beta
                && !(beta > 0.0 && beta <= 1.0)
            {
                return Err(err(
                    "battery.beta",
                    format!("must be in (0, 1], got {beta}"),
                ));
            }
            if let Some(e) = b.epsilon
                && !(e.is_finite() && e < 0.0)
            {
                return Err(err("battery.epsilon", format!("must be < 0, got {e}")));
            }
        }
        let a = &f.atmosphere;
        match (a.density_kg_m3, a.temperature_c, a.pressure_pa) {
            (Some(rho), _, _) => {
                pos("atmosphere.density_kg_m3", rho)?;
                if a.viscosity_pa_s.is_none() && a.temperature_c.is_none() {
                    return Err(err(
                        "atmosphere",
                        "with density_kg_m3, give viscosity_pa_s (or temperature_c)".into(),
                    ));
                }
            }
            (None, Some(t), Some(pr)) => {
                if !(t.is_finite() && t > -100.0 && t < 80.0) {
                    return Err(err("atmosphere.temperature_c", format!("implausible: {t}")));
                }
                pos("atmosphere.pressure_pa", pr)?;
            }
            _ => {
                return Err(err(
                    "atmosphere",
                    "give temperature_c and pressure_pa, or density_kg_m3 and viscosity_pa_s"
                        .into(),
                ));
            }
        }
        if let Some(mu) = a.viscosity_pa_s {
            pos("atmosphere.viscosity_pa_s", mu)?;
        }
        // Assumption 1 of paper 001: the fits hold for 0.3 ≤ Γ/D ≤ 0.6 and D ≤ 16 in.
        let gd = p.pitch_in / p.diameter_in;
        if !(0.3..=0.6).contains(&gd) {
            self.warnings.push(format!(
                "{}: propeller pitch/diameter Γ/D = {gd:.3} is outside the fits' range 0.3–0.6 (paper 001, Assumption 1)",
                self.path.display()
            ));
        }
        if p.diameter_in > 16.0 {
            self.warnings.push(format!(
                "{}: propeller diameter {} in exceeds the fits' 16 in (paper 001, Assumption 1)",
                self.path.display(),
                p.diameter_in
            ));
        }
        if p.blades != 2 {
            self.warnings.push(format!(
                "{}: the fits were made for two-bladed propellers, this one has {}",
                self.path.display(),
                p.blades
            ));
        }
        Ok(())
    }

    /// Battery nominal voltage V_0, V.
    pub(crate) fn battery_voltage_v(&self) -> Option<f64> {
        self.file
            .battery
            .map(|b| b.nominal_voltage_v.unwrap_or(3.7 * b.cells_series as f64))
    }

    /// The discharge law: the file's δ, ε, β where given, eqs. (21)–(25) otherwise.
    pub fn discharge_law(&self) -> Option<DischargeLaw> {
        let b = self.file.battery?;
        let t = b
            .temperature_c
            .or(self.file.atmosphere.temperature_c)
            .unwrap_or(crate::power::battery::REFERENCE_TEMPERATURE_C);
        let base = DischargeLaw::lipo(b.cells_series, t);
        Some(DischargeLaw {
            delta: b.delta.unwrap_or(base.delta),
            epsilon: b.epsilon.unwrap_or(base.epsilon),
            beta: b.beta.unwrap_or(base.beta),
        })
    }

    /// Battery weight/energy ratio χ, N/Wh.
    pub(crate) fn weight_energy_ratio(&self) -> Option<f64> {
        let b = self.file.battery?;
        b.weight_energy_ratio_n_per_wh.or_else(|| {
            b.mass_kg
                .map(|m| m * G_M_S2 / (self.battery_voltage_v().unwrap_or(1.0) * b.capacity_ah))
        })
    }

    /// Operative empty weight W_0, N (take-off weight less the battery's).
    pub fn empty_weight_n(&self) -> Option<f64> {
        if let Some(w) = self.file.vehicle.empty_weight_n {
            return Some(w);
        }
        let m = self.file.vehicle.mass_kg?;
        let b = self.file.battery?;
        let wb = b.mass_kg.map(|mb| mb * G_M_S2).or_else(|| {
            self.weight_energy_ratio()
                .map(|x| x * self.battery_voltage_v().unwrap_or(0.0) * b.capacity_ah)
        })?;
        Some(m * G_M_S2 - wb)
    }

    /// Take-off weight W, N.
    pub fn weight_n(&self) -> f64 {
        match (self.file.vehicle.mass_kg, self.file.vehicle.empty_weight_n) {
            (Some(m), _) => m * G_M_S2,
            (None, Some(w0)) => {
                w0 + self.file.battery.and_then(|b| b.mass_kg).unwrap_or(0.0) * G_M_S2
            }
            _ => f64::NAN,
        }
    }
}
