//! The regulated charging chain, evaluated at the coupling rate for one receiver:
//!
//! **Transmitters.** Each pad's full-bridge inverter (fundamental-harmonic model: at most
//! `2√2/π·V_bus` RMS at full phase shift) regulates its primary current I1 to what the receiver
//! asks for over its communication link (the current that holds the DC link at its setpoint
//! while the charger draws its demand), within its current limit and its voltage limit; losses
//! `2·R_on·I1²` (two switches conduct) plus a fixed loss while energised. Detection with
//! hysteresis: a pad starts when its k reaches `k_on` and shuts down below `k_off`; it ramps I1
//! up over `soft_start_s`. Its state (off, starting, on, limited) is reported. Several
//! energised pads are driven in phase at one current; their mutual inductances to each other
//! load each inverter with a reactive voltage (and so its voltage limit), and each pad's own
//! detuning (its coil's resonance against the drive frequency, the first pad's) adds its
//! reactance.
//!
//! **Receiver.** The induced voltage `ω·Σ|M_i|·I1` drives the receiver coil (its resistance and
//! its detuning reactance) into a full-bridge rectifier: the rectifier's input is resistive,
//! `V_ac = 2√2/π·(V_dc + 2·V_d)` and `I_dc = 2√2/π·I2` (so the DC load `R_dc` is seen as
//! `8/π²·R_dc` less the diode drops). The DC link feeds a CC/CV charger (efficiency η) whose
//! output current joins the battery's terminals.
//!
//! **Who limits.** The charger's demand is set by the battery: its CC current, or the current
//! that holds the pack at its CV voltage (with the vehicle's own load), or nothing once
//! terminated. The transmitter throttles to exactly that demand: power the battery cannot take
//! is never drawn from the bus (the receiver does not detune). When the pad cannot deliver the
//! demand (limited or still starting), the DC link sags; below `dc_link_min_v` the charger takes
//! only what flows at that voltage (`input limited`).
//!
//! Each receiver sees each pad as if the other receivers were absent (a pad shared by two
//! vehicles at once is modelled twice).

pub use crate::power::onboard::BatteryView;
use rapier3d::na::Complex;
use serde::{Deserialize, Serialize};

/// 2√2/π: fundamental RMS of a square wave over its amplitude.
const A: f64 = 2.0 * std::f64::consts::SQRT_2 / std::f64::consts::PI;

/// `[coil.inverter]`: the pads' regulated drive.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InverterSpec {
    /// DC bus voltage, V.
    #[serde(default = "d_bus")]
    pub bus_voltage_v: f64,
    /// Largest primary current (RMS), A.
    #[serde(default = "d_limit")]
    pub current_limit_a: f64,
    /// On-resistance of one switch, Ω.
    #[serde(default = "d_ron")]
    pub on_resistance_ohm: f64,
    /// Loss while energised (gate drive, control), W.
    #[serde(default = "d_fixed")]
    pub fixed_loss_w: f64,
    /// Time to ramp I1 from 0 to the limit when a pad starts, s.
    #[serde(default = "d_soft")]
    pub soft_start_s: f64,
    /// A pad shuts down when its k falls below this (default 0.8 × `k_on`).
    #[serde(default)]
    pub k_off: Option<f64>,
}
fn d_bus() -> f64 {
    48.0
}
fn d_limit() -> f64 {
    10.0
}
fn d_ron() -> f64 {
    0.02
}
fn d_fixed() -> f64 {
    1.0
}
fn d_soft() -> f64 {
    0.2
}

impl InverterSpec {
    /// Every field at its default (an empty `[coil.inverter]`): a 48 V bus, 10 A limit.
    pub fn new() -> Self {
        Self::default()
    }

    /// DC bus voltage, V (default 48 V).
    pub fn with_bus_voltage_v(mut self, bus_voltage_v: f64) -> Self {
        self.bus_voltage_v = bus_voltage_v;
        self
    }

    /// Largest primary current (RMS), A (default 10 A).
    pub fn with_current_limit_a(mut self, current_limit_a: f64) -> Self {
        self.current_limit_a = current_limit_a;
        self
    }

    /// On-resistance of one switch, Ω (default 0.02 Ω).
    pub fn with_on_resistance_ohm(mut self, on_resistance_ohm: f64) -> Self {
        self.on_resistance_ohm = on_resistance_ohm;
        self
    }

    /// Loss while energised (gate drive, control), W (default 1 W).
    pub fn with_fixed_loss_w(mut self, fixed_loss_w: f64) -> Self {
        self.fixed_loss_w = fixed_loss_w;
        self
    }

    /// Time to ramp I1 from 0 to the limit when a pad starts, s (default 0.2 s).
    pub fn with_soft_start_s(mut self, soft_start_s: f64) -> Self {
        self.soft_start_s = soft_start_s;
        self
    }

    /// The coupling coefficient below which a pad shuts down (default 0.8 × `k_on`).
    pub fn with_k_off(mut self, k_off: f64) -> Self {
        self.k_off = Some(k_off);
        self
    }
}

impl Default for InverterSpec {
    fn default() -> Self {
        Self {
            bus_voltage_v: d_bus(),
            current_limit_a: d_limit(),
            on_resistance_ohm: d_ron(),
            fixed_loss_w: d_fixed(),
            soft_start_s: d_soft(),
            k_off: None,
        }
    }
}

/// `[vehicle.receiver.charger]`: rectifier, DC link and CC/CV charger.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ChargerSpec {
    /// The DC-link voltage the receiver asks the pad to hold, V.
    #[serde(default = "d_vdc")]
    pub dc_link_v: f64,
    /// Below this the charger takes only what flows, V.
    #[serde(default = "d_vdc_min")]
    pub dc_link_min_v: f64,
    /// Forward drop of one rectifier diode, V.
    #[serde(default = "d_vd")]
    pub diode_drop_v: f64,
    /// Charger efficiency (output over input).
    #[serde(default = "d_eta")]
    pub efficiency: f64,
    /// Constant-current limit, A.
    #[serde(default = "d_cc")]
    pub cc_current_a: f64,
    /// Constant-voltage limit per cell, V.
    #[serde(default = "d_cv")]
    pub cv_cell_v: f64,
    /// Charging ends when the CV current falls below this, A.
    #[serde(default = "d_term")]
    pub termination_current_a: f64,
    /// A terminated charger starts again when the open-circuit voltage falls below this per
    /// cell, V.
    #[serde(default = "d_recharge")]
    pub recharge_cell_v: f64,
}
fn d_vdc() -> f64 {
    24.0
}
fn d_vdc_min() -> f64 {
    18.0
}
fn d_vd() -> f64 {
    0.5
}
fn d_eta() -> f64 {
    0.95
}
fn d_cc() -> f64 {
    6.0
}
fn d_cv() -> f64 {
    4.10
}
fn d_term() -> f64 {
    0.26
}
fn d_recharge() -> f64 {
    4.0
}

impl ChargerSpec {
    /// Every field at its default (an empty `[vehicle.receiver.charger]`): a 24 V DC link, a
    /// 6 A / 4.10 V-per-cell CC/CV charger.
    pub fn new() -> Self {
        Self::default()
    }

    /// The DC-link voltage the receiver asks the pad to hold, V (default 24 V).
    pub fn with_dc_link_v(mut self, dc_link_v: f64) -> Self {
        self.dc_link_v = dc_link_v;
        self
    }

    /// The DC-link voltage below which the charger takes only what flows, V (default 18 V).
    pub fn with_dc_link_min_v(mut self, dc_link_min_v: f64) -> Self {
        self.dc_link_min_v = dc_link_min_v;
        self
    }

    /// Forward drop of one rectifier diode, V (default 0.5 V).
    pub fn with_diode_drop_v(mut self, diode_drop_v: f64) -> Self {
        self.diode_drop_v = diode_drop_v;
        self
    }

    /// Charger efficiency, output over input (default 0.95).
    pub fn with_efficiency(mut self, efficiency: f64) -> Self {
        self.efficiency = efficiency;
        self
    }

    /// Constant-current limit, A (default 6 A).
    pub fn with_cc_current_a(mut self, cc_current_a: f64) -> Self {
        self.cc_current_a = cc_current_a;
        self
    }

    /// Constant-voltage limit per cell, V (default 4.10 V).
    pub fn with_cv_cell_v(mut self, cv_cell_v: f64) -> Self {
        self.cv_cell_v = cv_cell_v;
        self
    }

    /// The CV current below which charging ends, A (default 0.26 A).
    pub fn with_termination_current_a(mut self, termination_current_a: f64) -> Self {
        self.termination_current_a = termination_current_a;
        self
    }

    /// The open-circuit voltage per cell below which a terminated charger starts again, V (default 4.0 V).
    pub fn with_recharge_cell_v(mut self, recharge_cell_v: f64) -> Self {
        self.recharge_cell_v = recharge_cell_v;
        self
    }
}

impl Default for ChargerSpec {
    fn default() -> Self {
        Self {
            dc_link_v: d_vdc(),
            dc_link_min_v: d_vdc_min(),
            diode_drop_v: d_vd(),
            efficiency: d_eta(),
            cc_current_a: d_cc(),
            cv_cell_v: d_cv(),
            termination_current_a: d_term(),
            recharge_cell_v: d_recharge(),
        }
    }
}

/// A pad's state for a receiver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum PadState {
    /// Not energised.
    #[default]
    Off,
    /// Ramping its current up.
    Starting,
    /// Regulating to the receiver's request.
    On,
    /// At its current or voltage limit, short of the request.
    Limited,
}

impl PadState {
    /// Its code in the CSV: 0 off, 1 starting, 2 on, 3 limited.
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// The charger's mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum ChargerMode {
    /// No pad energised.
    #[default]
    Idle,
    /// Constant current.
    ConstantCurrent,
    /// Constant voltage (the current tapering).
    ConstantVoltage,
    /// The link delivers less than asked: the DC link at its minimum.
    InputLimited,
    /// Terminated (the CV current fell below the termination current).
    Done,
}

impl ChargerMode {
    /// Its code in the CSV: 0 idle, 1 CC, 2 CV, 3 input limited, 4 done.
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// One evaluation of the chain: the state and every element's power.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ChainSample {
    /// Primary current of the energised pads (RMS), A.
    pub i1_a: f64,
    /// The state of the best-coupled pad.
    pub pad_state: PadState,
    /// DC-link voltage, V.
    pub v_dc_v: f64,
    /// The charger's mode.
    pub charger_mode: ChargerMode,
    /// The charger's output current into the battery's terminals, A.
    pub i_charge_a: f64,
    /// From the DC bus into the inverters, W.
    pub p_bus_w: f64,
    /// Lost in the inverters, W.
    pub loss_inverter_w: f64,
    /// From the inverters into the pad coils, W.
    pub p_pad_w: f64,
    /// Lost in the pad coils, W.
    pub loss_pads_w: f64,
    /// Lost in the receiver coil, W.
    pub loss_receiver_w: f64,
    /// Into the rectifier, W.
    pub p_receiver_w: f64,
    /// Lost in the rectifier's diodes, W.
    pub loss_rectifier_w: f64,
    /// Into the charger (the DC link), W.
    pub p_dc_w: f64,
    /// Lost in the charger, W.
    pub loss_charger_w: f64,
    /// Out of the charger into the battery's terminals, W.
    pub p_battery_in_w: f64,
    /// Largest inverter output voltage over the energised pads (RMS), V.
    pub v1_max_v: f64,
    /// Real power out of the inverters from their output voltages, `Σ Re(V1_i·I1)`, W (equals
    /// `p_pad_w` when the receiver's operating point is consistent).
    pub p_inverter_out_w: f64,
}

/// The coils' electrical data the chain needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilData {
    /// Resistance, Ω.
    pub r_ohm: f64,
    /// Self-inductance, H.
    pub l_h: f64,
    /// Resonant angular frequency, rad/s.
    pub omega0_rad_s: f64,
}

impl From<&crate::wpt::coil::Coil> for CoilData {
    fn from(c: &crate::wpt::coil::Coil) -> Self {
        Self {
            r_ohm: c.spec.resistance_ohm,
            l_h: c.inductance_h,
            omega0_rad_s: c.omega_rad_s,
        }
    }
}

impl CoilData {
    /// Reactance at the drive frequency `omega_rad_s` (0 at its own resonance), Ω.
    pub fn reactance_ohm(&self, omega_rad_s: f64) -> f64 {
        let r = self.omega0_rad_s / omega_rad_s;
        omega_rad_s * self.l_h * (1.0 - r * r)
    }
}

/// The regulated chain of one receiver: each pad's state and ramp, the charger's mode.
#[derive(Debug, Clone, PartialEq)]
pub struct RegulatedChain {
    /// The pads' inverter settings.
    pub inverter: InverterSpec,
    /// The receiver's charger.
    pub charger: ChargerSpec,
    k_on: f64,
    states: Vec<PadState>,
    ramp_a: Vec<f64>,
    mode: ChargerMode,
    energised: Vec<usize>,
    v1: Vec<Complex<f64>>,
}

/// The operating point of the receiver at a given induced voltage.
struct Point {
    v_dc: f64,
    i2: f64,
    p_dc: f64,
    limited: bool,
}

impl RegulatedChain {
    /// A chain for `pads` pads, all off.
    pub fn new(inverter: InverterSpec, charger: ChargerSpec, k_on: f64, pads: usize) -> Self {
        Self {
            inverter,
            charger,
            k_on,
            states: vec![PadState::Off; pads],
            ramp_a: vec![0.0; pads],
            mode: ChargerMode::Idle,
            energised: Vec::with_capacity(pads),
            v1: Vec::with_capacity(pads),
        }
    }

    /// Each pad's state after the last evaluation.
    pub(crate) fn pad_states(&self) -> &[PadState] {
        &self.states
    }

    /// The charger's mode after the last evaluation.
    pub fn mode(&self) -> ChargerMode {
        self.mode
    }

    fn k_off(&self) -> f64 {
        self.inverter.k_off.unwrap_or(0.8 * self.k_on)
    }

    /// The charger's output current the battery asks for, and the mode it puts the charger in.
    fn demand(&self, b: &BatteryView) -> (f64, ChargerMode) {
        let c = &self.charger;
        let ns = f64::from(b.cells_series);
        if self.mode == ChargerMode::Done && b.ocv_v >= ns * c.recharge_cell_v {
            return (0.0, ChargerMode::Done);
        }
        // Terminal: V = E − R0·(I_load − I_ch); at the CV voltage I_ch = (V_cv − E)/R0 + I_load.
        let i_cv = (ns * c.cv_cell_v - b.source_v) / b.r0_ohm + b.load_a;
        if i_cv >= c.cc_current_a {
            (c.cc_current_a, ChargerMode::ConstantCurrent)
        } else if i_cv < c.termination_current_a
            && matches!(self.mode, ChargerMode::ConstantVoltage | ChargerMode::Done)
        {
            (0.0, ChargerMode::Done)
        } else {
            (i_cv.max(0.0), ChargerMode::ConstantVoltage)
        }
    }

    /// The receiver's operating point with `v_oc` induced and the charger asking `p_dem` W.
    fn point(&self, v_oc: f64, p_dem: f64, z2: Complex<f64>) -> Point {
        let c = &self.charger;
        let vd2 = 2.0 * c.diode_drop_v;
        // |V_ac + I2·Z2| with I2 = (π/2√2)·P/V_dc.
        let need = |v_dc: f64| {
            let i2 = p_dem / v_dc / A;
            (Complex::new(A * (v_dc + vd2), 0.0) + z2 * i2).norm()
        };
        if need(c.dc_link_v) <= v_oc + 1e-12 {
            // Enough induced voltage: the regulation holds the setpoint.
            let i2 = p_dem / c.dc_link_v / A;
            return Point {
                v_dc: c.dc_link_v,
                i2,
                p_dc: p_dem,
                limited: false,
            };
        }
        if need(c.dc_link_min_v) <= v_oc {
            // The DC link sags to where the induced voltage carries the demand.
            let (mut lo, mut hi) = (c.dc_link_min_v, c.dc_link_v);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if need(mid) <= v_oc {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let i2 = p_dem / lo / A;
            return Point {
                v_dc: lo,
                i2,
                p_dc: p_dem,
                limited: false,
            };
        }
        // Input limited: the DC link at its minimum takes what flows,
        // |V_ac + I2·Z2| = V_oc solved for I2 ≥ 0.
        let v_ac = A * (c.dc_link_min_v + vd2);
        let (r2, x2) = (z2.re, z2.im);
        let zz = r2 * r2 + x2 * x2;
        let disc = v_ac * v_ac * r2 * r2 - zz * (v_ac * v_ac - v_oc * v_oc);
        let i2 = if v_oc > v_ac && disc >= 0.0 {
            (-v_ac * r2 + disc.sqrt()) / zz
        } else {
            0.0
        };
        Point {
            v_dc: c.dc_link_min_v,
            i2,
            p_dc: c.dc_link_min_v * A * i2,
            limited: true,
        }
    }

    /// Evaluates the chain: `m_h[i]`, `k[i]` to each pad, `pads[i]` their coils, `cross_h` the
    /// pads' mutual inductances to each other (row-major, `pads.len()²`), `rx` the receiver's
    /// coil, `battery` the pack, `dt_s` the time since the last evaluation.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &mut self,
        m_h: &[f64],
        k: &[f64],
        pads: &[CoilData],
        cross_h: &[f64],
        rx: &CoilData,
        battery: &BatteryView,
        dt_s: f64,
    ) -> ChainSample {
        let n = pads.len();
        let inv = self.inverter;
        let k_off = self.k_off();
        let ramp_rate = inv.current_limit_a / inv.soft_start_s.max(1e-9);
        for ((state, ramp), k) in self.states.iter_mut().zip(&mut self.ramp_a).zip(k) {
            let on = *state != PadState::Off;
            if !on && k.abs() >= self.k_on {
                *state = PadState::Starting;
                *ramp = 0.0;
            } else if on && k.abs() < k_off {
                *state = PadState::Off;
                *ramp = 0.0;
            }
            if *state != PadState::Off {
                *ramp = (*ramp + ramp_rate * dt_s).min(inv.current_limit_a);
            }
        }
        let best = (0..n)
            .max_by(|&a, &b| k[a].abs().total_cmp(&k[b].abs()))
            .unwrap_or(0);
        // Scratch taken out for the evaluation (no allocation once sized), put back at the end.
        let mut energised = std::mem::take(&mut self.energised);
        let mut v1 = std::mem::take(&mut self.v1);
        energised.clear();
        energised.extend((0..n).filter(|&i| self.states[i] != PadState::Off));
        let out = self.solve(&energised, &mut v1, m_h, pads, cross_h, rx, battery, best);
        self.energised = energised;
        self.v1 = v1;
        out
    }

    /// The chain's operating point with the pads `energised` (after their states are set).
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        energised: &[usize],
        v1: &mut Vec<Complex<f64>>,
        m_h: &[f64],
        pads: &[CoilData],
        cross_h: &[f64],
        rx: &CoilData,
        battery: &BatteryView,
        best: usize,
    ) -> ChainSample {
        let n = pads.len();
        let inv = self.inverter;
        let mut out = ChainSample::default();
        if energised.is_empty() {
            self.mode = match self.mode {
                ChargerMode::Done => ChargerMode::Done,
                _ => ChargerMode::Idle,
            };
            out.charger_mode = self.mode;
            return out;
        }
        let omega = pads[energised[0]].omega0_rad_s;
        let sum_m: f64 = energised.iter().map(|&i| m_h[i].abs()).sum();
        let z2 = Complex::new(rx.r_ohm, rx.reactance_ohm(omega));
        let (i_ch_dem, mode) = self.demand(battery);
        let v_term = battery.source_v - battery.r0_ohm * (battery.load_a - i_ch_dem);
        let p_dem = i_ch_dem * v_term / self.charger.efficiency;
        // The current the receiver asks for: the one that holds the DC link at its setpoint.
        let c = &self.charger;
        let i2_req = p_dem / c.dc_link_v / A;
        let v_oc_req =
            (Complex::new(A * (c.dc_link_v + 2.0 * c.diode_drop_v), 0.0) + z2 * i2_req).norm();
        let i1_req = v_oc_req / (omega * sum_m);
        let ramp = energised
            .iter()
            .map(|&i| self.ramp_a[i])
            .fold(f64::INFINITY, f64::min);
        let mut i1 = i1_req.min(inv.current_limit_a).min(ramp);
        let v1_limit = A * inv.bus_voltage_v;
        // Each inverter's output voltage at i1 (linear in i1 at a fixed receiver load).
        let v1_at = |i1: f64, p: &Point, v1: &mut Vec<Complex<f64>>| {
            let r_ac = if p.i2 > 0.0 {
                A * (p.v_dc + 2.0 * c.diode_drop_v) / p.i2
            } else {
                f64::INFINITY
            };
            v1.clear();
            v1.extend(energised.iter().map(|&i| {
                let own = Complex::new(pads[i].r_ohm, pads[i].reactance_ohm(omega)) * i1;
                let cross: f64 = energised
                    .iter()
                    .filter(|&&j| j != i)
                    .map(|&j| cross_h[i * n + j])
                    .sum();
                let reflected = if r_ac.is_finite() {
                    Complex::new(omega * omega * m_h[i].abs() * sum_m * i1, 0.0)
                        / (z2 + Complex::new(r_ac, 0.0))
                } else {
                    Complex::new(0.0, 0.0)
                };
                own + Complex::new(0.0, omega * cross * i1) + reflected
            }));
        };
        let mut p = self.point(omega * sum_m * i1, p_dem, z2);
        v1_at(i1, &p, v1);
        let mut v1_max = v1.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let mut voltage_limited = false;
        if v1_max > v1_limit {
            i1 *= v1_limit / v1_max;
            p = self.point(omega * sum_m * i1, p_dem, z2);
            v1_at(i1, &p, v1);
            v1_max = v1.iter().map(|v| v.norm()).fold(0.0, f64::max);
            voltage_limited = true;
        }
        let state = if ramp < i1_req.min(inv.current_limit_a) && !voltage_limited {
            PadState::Starting
        } else if voltage_limited || i1_req > inv.current_limit_a {
            PadState::Limited
        } else {
            PadState::On
        };
        for &i in energised {
            if self.states[i] != PadState::Starting || state != PadState::Starting {
                self.states[i] = state;
            }
        }
        self.mode = if p.limited {
            ChargerMode::InputLimited
        } else {
            mode
        };
        let i_dc = A * p.i2;
        let p_receiver = A * (p.v_dc + 2.0 * c.diode_drop_v) * p.i2;
        let loss_rx = p.i2 * p.i2 * rx.r_ohm;
        let loss_pads: f64 = energised.iter().map(|&i| i1 * i1 * pads[i].r_ohm).sum();
        let transfer = p_receiver + loss_rx;
        let p_pad = loss_pads + transfer;
        let loss_inv =
            energised.len() as f64 * (2.0 * inv.on_resistance_ohm * i1 * i1 + inv.fixed_loss_w);
        let p_battery = c.efficiency * p.p_dc;
        out = ChainSample {
            i1_a: i1,
            pad_state: self.states[best],
            v_dc_v: p.v_dc,
            charger_mode: self.mode,
            i_charge_a: if v_term > 0.0 {
                p_battery / v_term
            } else {
                0.0
            },
            p_bus_w: p_pad + loss_inv,
            loss_inverter_w: loss_inv,
            p_pad_w: p_pad,
            loss_pads_w: loss_pads,
            loss_receiver_w: loss_rx,
            p_receiver_w: p_receiver,
            loss_rectifier_w: p_receiver - p.v_dc * i_dc,
            p_dc_w: p.p_dc,
            loss_charger_w: p.p_dc - p_battery,
            p_battery_in_w: p_battery,
            v1_max_v: v1_max,
            p_inverter_out_w: v1.iter().map(|v| v.re * i1).sum(),
        };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse<T: serde::de::DeserializeOwned>(src: &str) -> T {
        toml::from_str(src).expect("the TOML form parses")
    }

    #[test]
    fn a_built_inverter_equals_its_minimal_toml() {
        assert_eq!(InverterSpec::new(), parse::<InverterSpec>(""));
        assert_eq!(
            InverterSpec::new()
                .with_bus_voltage_v(36.0)
                .with_current_limit_a(8.0)
                .with_on_resistance_ohm(0.01)
                .with_fixed_loss_w(2.0)
                .with_soft_start_s(0.1)
                .with_k_off(0.03),
            parse::<InverterSpec>(
                "bus_voltage_v = 36.0\ncurrent_limit_a = 8.0\non_resistance_ohm = 0.01\n\
                 fixed_loss_w = 2.0\nsoft_start_s = 0.1\nk_off = 0.03\n"
            )
        );
    }

    #[test]
    fn a_built_charger_equals_its_minimal_toml() {
        assert_eq!(ChargerSpec::new(), parse::<ChargerSpec>(""));
        assert_eq!(
            ChargerSpec::new()
                .with_dc_link_v(20.0)
                .with_dc_link_min_v(15.0)
                .with_diode_drop_v(0.4)
                .with_efficiency(0.9)
                .with_cc_current_a(3.0)
                .with_cv_cell_v(4.2)
                .with_termination_current_a(0.1)
                .with_recharge_cell_v(3.9),
            parse::<ChargerSpec>(
                "dc_link_v = 20.0\ndc_link_min_v = 15.0\ndiode_drop_v = 0.4\nefficiency = 0.9\n\
                 cc_current_a = 3.0\ncv_cell_v = 4.2\ntermination_current_a = 0.1\n\
                 recharge_cell_v = 3.9\n"
            )
        );
    }
}
