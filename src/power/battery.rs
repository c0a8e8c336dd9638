//! Battery: paper 001's constant-power discharge law and its differential form for power that
//! varies, with charging and the terminal condition.
//!
//! Eq. (20): a pack discharged at constant power `P` (W) delivers capacity `C` (Ah) after
//! `t = δ·P^ε·C^β` hours. Written for the state `u = C^β` this is `du/dt = 1/(δ·P^ε)` (per
//! hour), which is regular at `C = 0` (the form `dC/dt = C^(1−β)/(β·δ·P^ε)` of the guide's Reference is
//! the same law but stalls at `C = 0`) and reproduces eq. (20) exactly at constant power.
//! Coefficients come from eqs. (21)–(25) for Li-Po packs of `N_s` cells at temperature `τ`,
//! unless given.
//!
//! Charging (net power < 0) is coulombic: `dC/dt = −η_charge·P_in/V_0`, up to a state-of-charge
//! ceiling. The battery is depleted when `C` reaches `K·C_0` (the discharge fraction).

use serde::Serialize;

/// Reference temperature of eqs. (21)–(22), °C.
pub(crate) const REFERENCE_TEMPERATURE_C: f64 = 23.0;

/// The coefficients of eq. (20).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DischargeLaw {
    /// δ (> 0), in h·W^(−ε)·Ah^(−β).
    pub delta: f64,
    /// ε (< −1 for real packs; −1 is an ideal one).
    pub epsilon: f64,
    /// β (0 < β ≤ 1).
    pub beta: f64,
}

impl DischargeLaw {
    /// Eqs. (21)–(25): Li-Po coefficients for `cells_series` cells at `temperature_c`.
    pub fn lipo(cells_series: u32, temperature_c: f64) -> Self {
        let n = cells_series as f64;
        let delta0 = -0.1067 * n.powi(3) + 0.8960 * n * n + 2.488 * n + 0.6299;
        let eps0 = 2.917e-4 * n.powi(3) - 1.375e-3 * n * n + 3.083e-3 * n - 1.041;
        let beta0 = 0.9664;
        let dt = temperature_c - REFERENCE_TEMPERATURE_C;
        Self {
            delta: delta0 * (1.0 - 0.0046 * dt),
            epsilon: eps0 * (1.0 - 0.0024 * dt),
            beta: beta0 * (1.0 - 0.0011 * dt),
        }
    }

    /// Eq. (20): hours to deliver `capacity_ah` at constant `power_w`.
    pub fn time_h(&self, power_w: f64, capacity_ah: f64) -> f64 {
        self.delta * power_w.powf(self.epsilon) * capacity_ah.powf(self.beta)
    }

    /// Eq. (20) solved for the capacity delivered after `time_h` hours at `power_w`.
    pub fn capacity_ah(&self, power_w: f64, time_h: f64) -> f64 {
        (time_h / (self.delta * power_w.powf(self.epsilon))).powf(1.0 / self.beta)
    }
}

/// A battery pack with its state, for simulations whose power varies.
#[derive(Debug, Clone, PartialEq)]
pub struct Battery {
    /// Discharge law.
    pub law: DischargeLaw,
    /// Nominal capacity `C_0`, Ah.
    pub capacity_ah: f64,
    /// Nominal voltage `V_0`, V.
    pub nominal_voltage_v: f64,
    /// Discharge fraction `K`: depleted at `C = K·C_0`.
    pub discharge_fraction: f64,
    /// Fraction of charging power stored.
    pub charge_efficiency: f64,
    /// Highest state of charge charging reaches (1 = full).
    pub soc_ceiling: f64,
    u: f64,
    discharged_ah: f64,
    drawn_j: f64,
    charged_j: f64,
    last_current_a: f64,
}

impl Battery {
    /// A full pack.
    pub fn new(
        law: DischargeLaw,
        capacity_ah: f64,
        nominal_voltage_v: f64,
        discharge_fraction: f64,
    ) -> Self {
        Self {
            law,
            capacity_ah,
            nominal_voltage_v,
            discharge_fraction,
            charge_efficiency: 0.9,
            soc_ceiling: 1.0,
            u: 0.0,
            discharged_ah: 0.0,
            drawn_j: 0.0,
            charged_j: 0.0,
            last_current_a: 0.0,
        }
    }

    /// Advances by `dt_s` at net power `power_w` (W, > 0 discharging, < 0 charging). A step of
    /// no time (the first sample of a run) changes nothing and reports the current the power
    /// takes at the nominal voltage.
    pub fn step(&mut self, power_w: f64, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            self.last_current_a = power_w / self.nominal_voltage_v;
            return;
        }
        let dt_h = dt_s / 3600.0;
        let before = self.discharged_ah;
        if power_w > 0.0 {
            self.u += dt_h / (self.law.delta * power_w.powf(self.law.epsilon));
            self.discharged_ah = self.u.powf(1.0 / self.law.beta);
            self.drawn_j += power_w * dt_s;
        } else if power_w < 0.0 {
            let floor = self.capacity_ah * (1.0 - self.soc_ceiling);
            let gained = self.charge_efficiency * (-power_w) / self.nominal_voltage_v * dt_h;
            self.discharged_ah = (self.discharged_ah - gained).max(floor.min(self.discharged_ah));
            self.u = self.discharged_ah.powf(self.law.beta);
            self.charged_j += -power_w * dt_s;
        }
        self.last_current_a = (self.discharged_ah - before) / dt_h;
    }

    /// Discharged capacity `C`, Ah.
    pub fn discharged_ah(&self) -> f64 {
        self.discharged_ah
    }

    /// State of charge, `1 − C/C_0`.
    pub(crate) fn state_of_charge(&self) -> f64 {
        1.0 - self.discharged_ah / self.capacity_ah
    }

    /// Battery current of the last step (`dC/dt`), A; negative while charging.
    pub fn current_a(&self) -> f64 {
        self.last_current_a
    }

    /// Energy drawn from the pack so far, J.
    pub fn energy_drawn_j(&self) -> f64 {
        self.drawn_j
    }

    /// Energy offered to the pack by charging so far, J.
    pub(crate) fn energy_charged_j(&self) -> f64 {
        self.charged_j
    }

    /// Whether the discharge fraction has been reached.
    pub fn depleted(&self) -> bool {
        self.discharged_ah >= self.discharge_fraction * self.capacity_ah
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_at_22c_for_6s_match_reference() {
        // Re-derived (the guide's Reference): δ = 24.88, ε = −1.0114, β = 0.9675 (the paper prints δ = 25.07).
        let l = DischargeLaw::lipo(6, 22.0);
        assert!((l.delta - 24.88).abs() < 0.005, "{}", l.delta);
        assert!((l.epsilon + 1.0114).abs() < 0.00005, "{}", l.epsilon);
        assert!((l.beta - 0.9675).abs() < 0.00005, "{}", l.beta);
    }

    #[test]
    fn differential_law_reproduces_eq20_at_constant_power() {
        let law = DischargeLaw {
            delta: 17.93,
            epsilon: -1.025,
            beta: 0.9632,
        };
        let mut b = Battery::new(law, 9.0, 14.8, 0.6);
        let p = 468.4;
        let dt = 0.01;
        let mut t = 0.0;
        for _ in 0..60_000 {
            b.step(p, dt);
            t += dt;
        }
        let expect = law.capacity_ah(p, t / 3600.0);
        assert!((b.discharged_ah() / expect - 1.0).abs() < 1e-6);
        // And the inverse: eq. (20) at that capacity gives back the time.
        assert!((law.time_h(p, b.discharged_ah()) * 3600.0 / t - 1.0).abs() < 1e-6);
    }

    #[test]
    fn charging_lowers_the_discharged_capacity_up_to_the_ceiling() {
        let law = DischargeLaw::lipo(4, 23.0);
        let mut b = Battery::new(law, 9.0, 14.8, 0.6);
        for _ in 0..3600 {
            b.step(100.0, 1.0);
        }
        assert!(b.discharged_ah() > 5.0 && b.discharged_ah() < 9.0);
        let c = b.discharged_ah();
        b.step(-148.0, 3600.0);
        // 148 W at 14.8 V for an hour is 10 Ah offered, 9 Ah stored: back to full.
        assert!(b.discharged_ah() < c && b.discharged_ah() >= 0.0);
        assert!((b.state_of_charge() - 1.0).abs() < 1e-12);
        assert!(b.current_a() < 0.0);
    }
}
