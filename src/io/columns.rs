//! The column tables of `timeseries.csv`, one per vehicle type plus the navigation, per-rotor
//! and link blocks, and a vehicle's [`Layout`] over them. A header and its rows — in the CSV, in
//! `metrics.json`'s final state, in the Python package's `state()` — all come from these
//! tables, so they cannot drift apart.

use crate::sim::vehicle::nav::NavSample;
use crate::sim::{BenchSample, MultirotorSample, RotorSample, SampleRef, Vehicle};
use crate::wpt::charger::ChainSample;
use crate::wpt::link::LinkSample;

/// How a column is printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `{:.6}` (time).
    Time,
    /// `{:.6e}`.
    Float,
    /// `{:.9e}` (slowly varying integrals).
    Precise,
    /// An integer or a flag (0/1).
    Int,
}

/// One column: its name, format and getter.
pub struct Column<S> {
    /// Header name.
    pub name: &'static str,
    /// Print format.
    pub format: Format,
    /// The value of a sample.
    pub get: fn(&S) -> f64,
}

macro_rules! col {
    ($name:literal, $fmt:ident, |$s:ident| $e:expr) => {
        Column {
            name: $name,
            format: Format::$fmt,
            get: |$s| $e,
        }
    };
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// The bench's columns.
pub const BENCH: &[Column<BenchSample>] = &[
    col!("t_s", Time, |s| s.t_s),
    col!("z_m", Float, |s| s.z_m),
    col!("z_ref_m", Float, |s| s.z_ref_m),
    col!("pitch_rad", Float, |s| s.pitch_rad),
    col!("pitch_ref_rad", Float, |s| s.pitch_ref_rad),
    col!("z_est_m", Float, |s| s.z_est_m),
    col!("pitch_est_rad", Float, |s| s.pitch_est_rad),
    col!("z_obs_m", Float, |s| s.z_obs_m),
    col!("pitch_obs_rad", Float, |s| s.pitch_obs_rad),
];

/// The multirotor's columns.
pub const MULTIROTOR: &[Column<MultirotorSample>] = &[
    col!("t_s", Time, |s| s.t_s),
    col!("x_m", Float, |s| s.position_m[0]),
    col!("y_m", Float, |s| s.position_m[1]),
    col!("z_m", Float, |s| s.position_m[2]),
    col!("x_ref_m", Float, |s| s.position_ref_m[0]),
    col!("y_ref_m", Float, |s| s.position_ref_m[1]),
    col!("z_ref_m", Float, |s| s.position_ref_m[2]),
    col!("vx_m_s", Float, |s| s.velocity_m_s[0]),
    col!("vy_m_s", Float, |s| s.velocity_m_s[1]),
    col!("vz_m_s", Float, |s| s.velocity_m_s[2]),
    col!("roll_rad", Float, |s| s.rpy_rad[0]),
    col!("pitch_rad", Float, |s| s.rpy_rad[1]),
    col!("yaw_rad", Float, |s| s.rpy_rad[2]),
    col!("yaw_ref_rad", Float, |s| s.yaw_ref_rad),
    col!("p_rad_s", Float, |s| s.rates_rad_s[0]),
    col!("q_rad_s", Float, |s| s.rates_rad_s[1]),
    col!("r_rad_s", Float, |s| s.rates_rad_s[2]),
    col!("height_m", Float, |s| s.height_m),
    col!("z_plane_m", Float, |s| s.z_plane_m),
    col!("z_est_m", Float, |s| s.z_est_m),
    col!("roll_est_rad", Float, |s| s.roll_est_rad),
    col!("pitch_est_rad", Float, |s| s.pitch_est_rad),
    col!("in_ge", Int, |s| flag(s.in_ge)),
    col!("fb_estimate", Int, |s| flag(s.fb_estimate)),
    col!("lap", Int, |s| f64::from(s.lap)),
    col!("p_draw_w", Float, |s| s.power_draw_w),
    col!("battery_current_a", Float, |s| s.battery_current_a),
    col!("discharged_ah", Precise, |s| s.discharged_ah),
    col!("soc", Float, |s| s.soc),
    col!("battery_v", Float, |s| s.battery_v),
    col!("wind_x_m_s", Float, |s| s.wind_m_s[0]),
    col!("wind_y_m_s", Float, |s| s.wind_m_s[1]),
    col!("wind_z_m_s", Float, |s| s.wind_m_s[2]),
    col!("downwash_m_s", Float, |s| s.downwash_m_s),
    col!("airspeed_m_s", Float, |s| s.airspeed_m_s),
];

/// A multirotor's navigation sensors (measured, beside the truth of [`MULTIROTOR`]) and filter,
/// when it carries them.
pub const NAV: &[Column<NavSample>] = &[
    col!("imu_p_rad_s", Float, |n| n.gyro_rad_s[0]),
    col!("imu_q_rad_s", Float, |n| n.gyro_rad_s[1]),
    col!("imu_r_rad_s", Float, |n| n.gyro_rad_s[2]),
    col!("imu_fx_m_s2", Float, |n| n.accel_m_s2[0]),
    col!("imu_fy_m_s2", Float, |n| n.accel_m_s2[1]),
    col!("imu_fz_m_s2", Float, |n| n.accel_m_s2[2]),
    col!("fx_m_s2", Float, |n| n.specific_force_m_s2[0]),
    col!("fy_m_s2", Float, |n| n.specific_force_m_s2[1]),
    col!("fz_m_s2", Float, |n| n.specific_force_m_s2[2]),
    col!("baro_z_m", Float, |n| n.baro_m),
    col!("range_m", Float, |n| n.range_m),
    col!("range_valid", Int, |n| flag(n.range_valid)),
    col!("gnss_x_m", Float, |n| n.gnss_m[0]),
    col!("gnss_y_m", Float, |n| n.gnss_m[1]),
    col!("gnss_z_m", Float, |n| n.gnss_m[2]),
    col!("gnss_outage", Int, |n| flag(n.gnss_outage)),
    col!("ekf_x_m", Float, |n| n.ekf_position_m[0]),
    col!("ekf_y_m", Float, |n| n.ekf_position_m[1]),
    col!("ekf_z_m", Float, |n| n.ekf_position_m[2]),
    col!("ekf_vx_m_s", Float, |n| n.ekf_velocity_m_s[0]),
    col!("ekf_vy_m_s", Float, |n| n.ekf_velocity_m_s[1]),
    col!("ekf_vz_m_s", Float, |n| n.ekf_velocity_m_s[2]),
    col!("ekf_roll_rad", Float, |n| n.ekf_rpy_rad[0]),
    col!("ekf_pitch_rad", Float, |n| n.ekf_rpy_rad[1]),
    col!("ekf_yaw_rad", Float, |n| n.ekf_rpy_rad[2]),
    col!("ekf_bgx_rad_s", Float, |n| n.ekf_gyro_bias_rad_s[0]),
    col!("ekf_bgy_rad_s", Float, |n| n.ekf_gyro_bias_rad_s[1]),
    col!("ekf_bgz_rad_s", Float, |n| n.ekf_gyro_bias_rad_s[2]),
    col!("ekf_bax_m_s2", Float, |n| n.ekf_accel_bias_m_s2[0]),
    col!("ekf_bay_m_s2", Float, |n| n.ekf_accel_bias_m_s2[1]),
    col!("ekf_baz_m_s2", Float, |n| n.ekf_accel_bias_m_s2[2]),
    col!("ekf_z_std_m", Float, |n| n.ekf_position_std_m[2]),
    col!("ekf_nees", Float, |n| n.ekf_nees),
    col!("ekf_untrusted", Int, |n| f64::from(n.ekf_untrusted)),
    col!("ekf_currents_fused", Int, |n| flag(n.ekf_currents_fused)),
];

/// Each rotor's columns, as `rotor{i}_{name}`.
pub const ROTOR: &[Column<RotorSample>] = &[
    col!("height_m", Float, |r| r.height_m),
    col!("omega_rad_s", Float, |r| r.omega_rad_s),
    col!("omega_ref_rad_s", Float, |r| r.omega_ref_rad_s),
    col!("thrust_n", Float, |r| r.thrust_n),
    col!("thrust_ref_n", Float, |r| r.thrust_ref_n),
    col!("ge_factor", Float, |r| r.ge_factor),
    col!("current_a", Float, |r| r.current_a),
    col!("current_meas_a", Float, |r| r.current_meas_a),
    col!("thrust_req_n", Float, |r| r.thrust_req_n),
    col!("current_ratio", Float, |r| r.current_ratio),
    col!("height_est_m", Float, |r| r.height_est_m),
    col!("est_saturated", Int, |r| flag(r.est_saturated)),
];

/// The link's columns, for a vehicle with a receiver.
pub const LINK: &[Column<LinkSample>] = &[
    col!("k", Float, |l| l.k.abs()),
    col!("m_sign", Int, |l| if l.mutual_h < 0.0 { -1.0 } else { 1.0 }),
    col!("mutual_h", Float, |l| l.mutual_h),
    col!("gap_m", Float, |l| l.gap_m),
    col!("eta", Float, |l| l.power.efficiency),
    col!("p_received_w", Float, |l| l.power.load_w),
    col!("p_input_w", Float, |l| l.power.input_w),
    col!("pads_energised", Int, |l| f64::from(l.energised)),
];

/// The regulated chain's columns, for a receiver on a regulated link (`[coil.inverter]`).
pub const CHAIN: &[Column<ChainSample>] = &[
    col!("i1_a", Float, |c| c.i1_a),
    col!("pad_state", Int, |c| f64::from(c.pad_state.code())),
    col!("v_dc_v", Float, |c| c.v_dc_v),
    col!("charger_mode", Int, |c| f64::from(c.charger_mode.code())),
    col!("i_charge_a", Float, |c| c.i_charge_a),
    col!("p_bus_w", Float, |c| c.p_bus_w),
    col!("p_pad_w", Float, |c| c.p_pad_w),
    col!("p_receiver_w", Float, |c| c.p_receiver_w),
    col!("p_dc_w", Float, |c| c.p_dc_w),
    col!("p_battery_in_w", Float, |c| c.p_battery_in_w),
    col!("battery_soc", Float, |c| c.battery_soc),
    col!("battery_v", Float, |c| c.battery_v),
];

/// The columns of one vehicle's rows: its type's block, `rotor{i}_…` for each rotor, the link's
/// and the regulated chain's blocks when it has them. A chain column whose name the vehicle's
/// own block already has (a multirotor's `battery_v`) is left out, so every name is unique.
#[derive(Debug, Clone)]
pub struct Layout {
    names: Vec<String>,
    formats: Vec<Format>,
    nav: bool,
    link: bool,
    chain: bool,
    chain_keep: Vec<bool>,
}

impl Layout {
    /// The layout of `vehicle`'s rows.
    pub fn of(vehicle: &Vehicle) -> Self {
        let link = vehicle.link().is_some();
        let chain = vehicle.link().is_some_and(|l| l.chain.is_some());
        let mut names: Vec<String> = Vec::new();
        let mut formats = Vec::new();
        let mut push = |n: String, f: Format| {
            names.push(n);
            formats.push(f);
        };
        match vehicle.sample() {
            SampleRef::Bench(_) => BENCH.iter().for_each(|c| push(c.name.into(), c.format)),
            SampleRef::Multirotor(_) => MULTIROTOR
                .iter()
                .for_each(|c| push(c.name.into(), c.format)),
        }
        let nav = matches!(vehicle.sample(), SampleRef::Multirotor(s) if s.nav.is_some());
        if nav {
            NAV.iter().for_each(|c| push(c.name.into(), c.format));
        }
        for i in 1..=vehicle.rotors().len() {
            ROTOR
                .iter()
                .for_each(|c| push(format!("rotor{i}_{}", c.name), c.format));
        }
        if link {
            LINK.iter().for_each(|c| push(c.name.into(), c.format));
        }
        let mut chain_keep = vec![false; CHAIN.len()];
        if chain {
            for (keep, c) in chain_keep.iter_mut().zip(CHAIN) {
                *keep = !names.iter().any(|n| n == c.name);
                if *keep {
                    names.push(c.name.into());
                    formats.push(c.format);
                }
            }
        }
        Self {
            names,
            formats,
            nav,
            link,
            chain,
            chain_keep,
        }
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// How each column is printed, in order.
    pub fn formats(&self) -> &[Format] {
        &self.formats
    }

    /// Calls `f` with each column's value of `vehicle`'s current sample, in order (nothing
    /// allocated). `vehicle` must be the one the layout was made for.
    pub fn visit(&self, vehicle: &Vehicle, mut f: impl FnMut(f64)) {
        fn block<S>(cols: &[Column<S>], s: &S, f: &mut impl FnMut(f64)) {
            cols.iter().for_each(|c| f((c.get)(s)));
        }
        match vehicle.sample() {
            SampleRef::Bench(s) => block(BENCH, s, &mut f),
            SampleRef::Multirotor(s) => {
                block(MULTIROTOR, s, &mut f);
                if self.nav {
                    block(NAV, &s.nav.unwrap_or_default(), &mut f);
                }
            }
        }
        for r in vehicle.rotors() {
            block(ROTOR, r, &mut f);
        }
        if self.link {
            block(LINK, &vehicle.link().copied().unwrap_or_default(), &mut f);
        }
        if self.chain {
            let c = vehicle.link().and_then(|l| l.chain).unwrap_or_default();
            for (col, keep) in CHAIN.iter().zip(&self.chain_keep) {
                if *keep {
                    f((col.get)(&c));
                }
            }
        }
    }

    /// The current sample of `vehicle` as (name, value) pairs, in order.
    pub fn values(&self, vehicle: &Vehicle) -> Vec<(String, f64)> {
        let mut out = Vec::with_capacity(self.names.len());
        let mut names = self.names.iter();
        self.visit(vehicle, |v| {
            if let Some(n) = names.next() {
                out.push((n.clone(), v));
            }
        });
        out
    }
}
