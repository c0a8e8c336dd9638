//! The air a vehicle flies in: a world's `[wind]` — a mean wind with a profile in height, Dryden
//! turbulence after MIL-F-8785C's low-altitude form, and discrete 1 − cos gusts — and the
//! per-vehicle [`WindSampler`] that evaluates it at the vehicle's position every step.
//!
//! **Turbulence model** (MIL-F-8785C §3.7, low altitude, h < 1000 ft; h in ft, W20 the wind at
//! 20 ft): `σ_w = 0.1·W20`, `σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4`, `L_w = h`,
//! `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`. Axes: u along the mean wind, v across it
//! (horizontal), w vertical. The spectra are Dryden's: u first-order, v and w second-order,
//! `H_v(s) = σ_v·√(L_v/πV)·(1 + √3·(L_v/V)s)/(1 + (L_v/V)s)²`, whose autocorrelation is
//! `σ²(1 − ξ/2L)e^(−ξ/L)` (u: `σ²e^(−ξ/L)`).
//!
//! **What the model assumes at hover.** Dryden's filters turn a spatial field into time by
//! Taylor's frozen-turbulence hypothesis: the field is carried past the vehicle at the speed
//! `V` of the air relative to it. A hovering vehicle in a mean wind sees the field advected by
//! that wind, so `V = |mean wind − vehicle velocity|`, which the sampler uses — floored at
//! `MIN_CONVECTION_M_S`, since at V → 0 (still air, or a vehicle drifting with the wind) the
//! filters' time constants diverge and the specification says nothing. Below 10 ft, where the
//! specification also stops, σ and L are those of 10 ft (a drone over a pad flies at a few
//! centimetres: its turbulence is that of the lowest height the model covers). Each vehicle has
//! its own filters and stream (seeded from the world seed and its name): two vehicles side by side
//! see independent turbulence, which is the limit of separations beyond the scale lengths.

use crate::util::rng::{NoiseRng, noise_stream};
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;

/// Metres per foot.
const FT_M: f64 = 0.3048;
/// The lowest convection speed the shaping filters use, m/s.
pub(crate) const MIN_CONVECTION_M_S: f64 = 1.0;

/// `[wind]` of a world file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean wind speed at `reference_height_m`, m/s.
    #[serde(default)]
    pub speed_m_s: f64,
    /// Height above the ground of `speed_m_s`, m (default 6.096 m: 20 ft, the specification's W20).
    #[serde(default = "d_ref_height")]
    pub reference_height_m: f64,
    /// Direction the mean wind blows towards, measured from world +x about +z, rad.
    #[serde(default)]
    pub direction_rad: f64,
    /// How the mean wind varies with height.
    #[serde(default)]
    pub profile: Profile,
    /// Dryden turbulence: a preset (`"light"`, `"moderate"`, `"severe"`) or explicit values.
    #[serde(default)]
    pub turbulence: Option<Turbulence>,
    /// Discrete 1 − cos gusts (`[[wind.gust]]`).
    #[serde(default, rename = "gust")]
    pub gusts: Vec<Gust>,
}

fn d_ref_height() -> f64 {
    20.0 * FT_M
}

/// The mean wind's profile with height above the ground.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    /// The same speed at every height.
    Uniform,
    /// `V(h) = V_ref·(h/h_ref)^exponent` (1/7: open terrain).
    Power {
        /// The exponent.
        exponent: f64,
    },
    /// `V(h) = V_ref·ln(h/z0)/ln(h_ref/z0)`, zero below the roughness length.
    Log {
        /// Roughness length z0, m (0.03: open flat terrain).
        roughness_m: f64,
    },
}

impl Default for Profile {
    fn default() -> Self {
        Profile::Power {
            exponent: 1.0 / 7.0,
        }
    }
}

/// Turbulence intensity presets of MIL-F-8785C (W20 = 15, 30, 45 kt).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// W20 = 15 kt (7.7 m/s).
    Light,
    /// W20 = 30 kt (15.4 m/s).
    Moderate,
    /// W20 = 45 kt (23.1 m/s).
    Severe,
}

impl Preset {
    /// The preset's wind at 20 ft, m/s.
    pub fn w20_m_s(self) -> f64 {
        let kt = match self {
            Preset::Light => 15.0,
            Preset::Moderate => 30.0,
            Preset::Severe => 45.0,
        };
        kt * 1852.0 / 3600.0
    }
}

/// `turbulence` of `[wind]`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Turbulence {
    /// A preset of the specification.
    Preset(Preset),
    /// Explicit values.
    Explicit(TurbulenceValues),
}

/// Explicit turbulence: W20 or a preset (σ and L then follow the specification) and optional
/// overrides.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceValues {
    /// A preset's W20, instead of `w20_m_s`.
    #[serde(default)]
    pub preset: Option<Preset>,
    /// Wind speed at 20 ft that sets the intensities, m/s.
    #[serde(default)]
    pub w20_m_s: f64,
    /// Intensities `[σ_u, σ_v, σ_w]`, m/s, overriding the specification's.
    #[serde(default)]
    pub sigma_m_s: Option<[f64; 3]>,
    /// Scale lengths `[L_u, L_v, L_w]`, m, overriding the specification's.
    #[serde(default)]
    pub length_m: Option<[f64; 3]>,
    /// Multiplies the specification's intensities (a vehicle's envelope: a 2 kg quadrotor does
    /// not fly in the presets' 15–45 kt).
    #[serde(default = "d_one")]
    pub intensity_scale: f64,
}

fn d_one() -> f64 {
    1.0
}

/// One discrete gust: `v = A/2·(1 − cos(2π(t − t0)/duration))` for `t0 ≤ t ≤ t0 + duration`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gust {
    /// Start, s.
    pub t_s: f64,
    /// Whole duration of the bump, s.
    pub duration_s: f64,
    /// Peak velocity, world frame, m/s.
    pub amplitude_m_s: [f64; 3],
}

/// Turbulence intensities and scale lengths at one height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenParams {
    /// `[σ_u, σ_v, σ_w]`, m/s.
    pub sigma_m_s: [f64; 3],
    /// `[L_u, L_v, L_w]`, m.
    pub length_m: [f64; 3],
}

/// MIL-F-8785C's low-altitude intensities and scale lengths at `height_m` above the ground for
/// the wind `w20_m_s` at 20 ft (the height held within 10–1000 ft).
pub fn mil_f_8785c(height_m: f64, w20_m_s: f64) -> DrydenParams {
    let h_ft = (height_m / FT_M).clamp(10.0, 1000.0);
    let d = 0.177 + 0.000823 * h_ft;
    let sigma_w = 0.1 * w20_m_s;
    let sigma_uv = sigma_w / d.powf(0.4);
    let l_uv = h_ft / d.powf(1.2) * FT_M;
    DrydenParams {
        sigma_m_s: [sigma_uv, sigma_uv, sigma_w],
        length_m: [l_uv, l_uv, h_ft * FT_M],
    }
}

impl TurbulenceValues {
    fn params(&self, height_m: f64) -> DrydenParams {
        let w20 = self.preset.map_or(self.w20_m_s, Preset::w20_m_s);
        let mut p = mil_f_8785c(height_m, w20);
        p.sigma_m_s = p.sigma_m_s.map(|s| s * self.intensity_scale);
        if let Some(s) = self.sigma_m_s {
            p.sigma_m_s = s;
        }
        if let Some(l) = self.length_m {
            p.length_m = l;
        }
        p
    }
}

impl Turbulence {
    /// Intensities and scale lengths at `height_m`.
    pub(crate) fn params(&self, height_m: f64) -> DrydenParams {
        match *self {
            Turbulence::Preset(p) => mil_f_8785c(height_m, p.w20_m_s()),
            Turbulence::Explicit(v) => v.params(height_m),
        }
    }
}

impl WindSpec {
    /// The mean wind at `height_m` above the ground, world frame, m/s.
    pub fn mean_m_s(&self, height_m: f64) -> [f64; 3] {
        let h = height_m.max(0.0);
        let scale = match self.profile {
            Profile::Uniform => 1.0,
            Profile::Power { exponent } => (h / self.reference_height_m).powf(exponent),
            Profile::Log { roughness_m } => {
                if h <= roughness_m {
                    0.0
                } else {
                    (h / roughness_m).ln() / (self.reference_height_m / roughness_m).ln()
                }
            }
        };
        let v = self.speed_m_s * scale;
        let (s, c) = self.direction_rad.sin_cos();
        [v * c, v * s, 0.0]
    }

    /// The gusts' sum at `t_s`, m/s.
    pub(crate) fn gust_m_s(&self, t_s: f64) -> [f64; 3] {
        let mut g = [0.0; 3];
        for gust in &self.gusts {
            let u = (t_s - gust.t_s) / gust.duration_s;
            if (0.0..=1.0).contains(&u) {
                let f = 0.5 * (1.0 - (std::f64::consts::TAU * u).cos());
                for (gi, a) in g.iter_mut().zip(gust.amplitude_m_s) {
                    *gi += a * f;
                }
            }
        }
        g
    }

    /// Checks the values; returns the offending field and why.
    pub(crate) fn validate(&self) -> Result<(), (String, String)> {
        let bad = |f: &str, m: &str| Err((f.to_string(), m.to_string()));
        if !(self.speed_m_s.is_finite() && self.speed_m_s >= 0.0) {
            return bad("wind.speed_m_s", "must be finite and ≥ 0");
        }
        if !(self.reference_height_m.is_finite() && self.reference_height_m > 0.0) {
            return bad("wind.reference_height_m", "must be finite and > 0");
        }
        if !self.direction_rad.is_finite() {
            return bad("wind.direction_rad", "must be finite");
        }
        match self.profile {
            Profile::Power { exponent } if !(exponent.is_finite() && exponent >= 0.0) => {
                return bad("wind.profile.exponent", "must be finite and ≥ 0");
            }
            Profile::Log { roughness_m }
                if !(roughness_m > 0.0 && roughness_m < self.reference_height_m) =>
            {
                return bad(
                    "wind.profile.roughness_m",
                    "must be > 0 and below the reference height",
                );
            }
            _ => {}
        }
        if let Some(Turbulence::Explicit(t)) = &self.turbulence {
            if !(t.w20_m_s.is_finite() && t.w20_m_s >= 0.0) {
                return bad("wind.turbulence.w20_m_s", "must be finite and ≥ 0");
            }
            if !(t.intensity_scale.is_finite() && t.intensity_scale >= 0.0) {
                return bad("wind.turbulence.intensity_scale", "must be finite and ≥ 0");
            }
            if t.sigma_m_s
                .is_some_and(|s| s.iter().any(|x| !(x.is_finite() && *x >= 0.0)))
            {
                return bad("wind.turbulence.sigma_m_s", "each must be finite and ≥ 0");
            }
            if t.length_m
                .is_some_and(|s| s.iter().any(|x| !(x.is_finite() && *x > 0.0)))
            {
                return bad("wind.turbulence.length_m", "each must be finite and > 0");
            }
        }
        for (i, g) in self.gusts.iter().enumerate() {
            if !(g.duration_s.is_finite() && g.duration_s > 0.0) {
                return Err((
                    format!("wind.gust[{i}].duration_s"),
                    "must be finite and > 0".into(),
                ));
            }
            if !g.t_s.is_finite() || g.amplitude_m_s.iter().any(|a| !a.is_finite()) {
                return Err((format!("wind.gust[{i}]"), "values must be finite".into()));
            }
        }
        Ok(())
    }
}

/// The wind one vehicle feels: its own Dryden filters and noise stream.
#[derive(Debug, Clone)]
pub struct WindSampler {
    spec: WindSpec,
    /// u's state; v's and w's two states each.
    u: f64,
    v: [f64; 2],
    w: [f64; 2],
    rng: NoiseRng,
    started: bool,
}

/// The wind at a vehicle at one time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindSample {
    /// Total wind (mean + turbulence + gusts), world frame, m/s.
    pub total_m_s: [f64; 3],
    /// The turbulence alone, world frame, m/s.
    pub turbulence_m_s: [f64; 3],
    /// The turbulence in its own axes `[u, v, w]` (along the mean wind, across, vertical), m/s.
    pub turbulence_uvw_m_s: [f64; 3],
}

impl WindSampler {
    /// The sampler of `spec` for the vehicle `owner` in a world seeded `seed`.
    pub fn new(spec: &WindSpec, seed: u64, owner: &str) -> Self {
        Self {
            spec: spec.clone(),
            u: 0.0,
            v: [0.0; 2],
            w: [0.0; 2],
            rng: noise_stream(seed, owner, "wind/dryden"),
            started: false,
        }
    }

    /// The wind at `height_m` above the ground at `t_s`, for a vehicle moving at
    /// `velocity_m_s`, after advancing the turbulence by `dt_s`.
    pub fn sample(
        &mut self,
        t_s: f64,
        dt_s: f64,
        height_m: f64,
        velocity_m_s: [f64; 3],
    ) -> WindSample {
        let mean = self.spec.mean_m_s(height_m);
        let gust = self.spec.gust_m_s(t_s);
        let mut out = WindSample::default();
        if let Some(t) = self.spec.turbulence {
            let p = t.params(height_m);
            let rel = [
                mean[0] - velocity_m_s[0],
                mean[1] - velocity_m_s[1],
                mean[2] - velocity_m_s[2],
            ];
            let speed = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2])
                .sqrt()
                .max(MIN_CONVECTION_M_S);
            let uvw = self.advance(&p, speed, dt_s);
            // Turbulence axes: u along the mean wind's direction, v to its left, w up.
            let (s, c) = self.spec.direction_rad.sin_cos();
            out.turbulence_uvw_m_s = uvw;
            out.turbulence_m_s = [uvw[0] * c - uvw[1] * s, uvw[0] * s + uvw[1] * c, uvw[2]];
        }
        for k in 0..3 {
            out.total_m_s[k] = mean[k] + out.turbulence_m_s[k] + gust[k];
        }
        out
    }

    /// One step of the shaping filters at convection speed `speed_m_s`. The u filter is the
    /// exact discretisation of its first-order process; v and w are two first-order stages of
    /// the same time constant `T = L/V`, the first exact, the second integrated over the step
    /// (error of order dt/T), with output `σ√T·(√3·x1 + (1 − √3)·x2)`, whose transfer function is
    /// Dryden's and whose variance is σ².
    fn advance(&mut self, p: &DrydenParams, speed_m_s: f64, dt_s: f64) -> [f64; 3] {
        let mut n = [0.0; 3];
        for x in &mut n {
            *x = StandardNormal.sample(&mut self.rng);
        }
        let t_u = p.length_m[0] / speed_m_s;
        let a_u = (-dt_s / t_u).exp();
        if !self.started {
            // Start in the stationary distribution: no transient of the filters' own.
            self.u = p.sigma_m_s[0] * n[0];
            // v and w: x1 ~ N(0, 1/2T), x2 = x1/2 + N(0, 1/8T) (their stationary covariance).
            for (x, t) in [(&mut self.v, p.length_m[1]), (&mut self.w, p.length_m[2])] {
                let t = t / speed_m_s;
                let a: f64 = StandardNormal.sample(&mut self.rng);
                let b: f64 = StandardNormal.sample(&mut self.rng);
                x[0] = a / (2.0 * t).sqrt();
                x[1] = 0.5 * x[0] + b / (8.0 * t).sqrt();
            }
            self.started = true;
        } else {
            self.u = a_u * self.u + p.sigma_m_s[0] * (1.0 - a_u * a_u).sqrt() * n[0];
        }
        let second = |x: &mut [f64; 2], length_m: f64, sigma: f64, noise: f64| -> f64 {
            let t = length_m / speed_m_s;
            let a = (-dt_s / t).exp();
            x[0] = a * x[0] + ((1.0 - a * a) / (2.0 * t)).sqrt() * noise;
            x[1] = a * x[1] + (1.0 - a) * x[0];
            sigma * t.sqrt() * (3f64.sqrt() * x[0] + (1.0 - 3f64.sqrt()) * x[1])
        };
        let v = second(&mut self.v, p.length_m[1], p.sigma_m_s[1], n[1]);
        let w = second(&mut self.w, p.length_m[2], p.sigma_m_s[2], n[2]);
        [self.u, v, w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_specification_at_ten_feet_and_above() {
        // h = 100 ft, W20 = 30 kt: σ_w = 1.543 m/s, d = 0.2593, L_u = 100/d^1.2 ft.
        let p = mil_f_8785c(100.0 * FT_M, Preset::Moderate.w20_m_s());
        let d: f64 = 0.177 + 0.0823;
        assert!((p.sigma_m_s[2] - 1.5433).abs() < 1e-3);
        assert!((p.sigma_m_s[0] - 1.5433 / d.powf(0.4)).abs() < 1e-3);
        assert!((p.length_m[0] - 100.0 / d.powf(1.2) * FT_M).abs() < 1e-9);
        assert!((p.length_m[2] - 30.48).abs() < 1e-9);
        // Below 10 ft the values of 10 ft.
        assert_eq!(mil_f_8785c(0.2, 5.0), mil_f_8785c(10.0 * FT_M, 5.0));
    }

    #[test]
    fn profiles_meet_the_reference_speed_at_the_reference_height() {
        let mut w = WindSpec {
            speed_m_s: 4.0,
            reference_height_m: 10.0,
            direction_rad: std::f64::consts::FRAC_PI_2,
            profile: Profile::Log { roughness_m: 0.03 },
            turbulence: None,
            gusts: vec![Gust {
                t_s: 1.0,
                duration_s: 2.0,
                amplitude_m_s: [0.0, 0.0, -2.0],
            }],
        };
        let m = w.mean_m_s(10.0);
        assert!(m[0].abs() < 1e-12 && (m[1] - 4.0).abs() < 1e-12);
        assert_eq!(w.mean_m_s(0.01), [0.0, 0.0, 0.0]);
        w.profile = Profile::Power { exponent: 0.5 };
        assert!((w.mean_m_s(2.5)[1] - 2.0).abs() < 1e-12);
        assert_eq!(w.gust_m_s(0.5), [0.0; 3]);
        assert!((w.gust_m_s(2.0)[2] + 2.0).abs() < 1e-12);
        assert!(w.gust_m_s(3.0)[2].abs() < 1e-12);
    }
}
