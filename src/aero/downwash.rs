//! Downwash between vehicles: the wake of a vehicle above blows down on the one below.
//!
//! **Model.** Momentum theory gives the fully contracted wake of a hovering rotor system of
//! thrust T and disc area A a velocity `2v_i`, `v_i = √(T/2ρA)`. Downstream the wake is taken
//! as a turbulent round jet (Pope, *Turbulent Flows*, 2000, §5.1): self-similar, its axial
//! momentum flux conserved, spreading linearly. With a Gaussian profile
//! `u(r) = U_c·exp(−r²/b²)` the momentum flux `ρ∫u²dA = ρπU_c²b²/2 = T` gives
//! `U_c = √(2T/ρπb²)`; at `b = R_eff = √(A/π)` that is exactly `2v_i`, so the jet starts from
//! the momentum-theory wake at the vehicle and spreads as `b = R_eff + 0.113·Δz` (Pope's
//! spreading rate 0.094 for the half-velocity radius, which is 0.833·b).
//!
//! The wake is taken straight down along gravity from the upper vehicle's centre (a tilted
//! vehicle's or a wind-blown wake's deflection is not modelled) and is felt only within
//! `MAX_DROP_M` below it and 3b of its axis. The lower vehicle feels the wake's velocity at
//! its centre as part of the air it flies in, so its rotors lose thrust through their axial
//! inflow and its body through drag (`crate::aero::drag`).

/// Depth below a vehicle beyond which its wake is ignored, m.
pub(crate) const MAX_DROP_M: f64 = 8.0;
/// Growth of the Gaussian wake radius per metre of depth.
pub const SPREAD: f64 = 0.113;

/// One vehicle's wake source: where it is and what it pushes down.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Wake {
    /// The vehicle's centre (of its rotor hubs), m.
    pub position_m: [f64; 3],
    /// Its total thrust, N.
    pub thrust_n: f64,
    /// Radius of a disc of its rotors' total area, m.
    pub radius_m: f64,
}

impl Wake {
    /// How far to the side the wake reaches at most, m.
    pub(crate) fn max_reach_m(radius_m: f64) -> f64 {
        3.0 * (radius_m + SPREAD * MAX_DROP_M)
    }

    /// The wake's downward velocity at `at_m` (≥ 0; zero above the source or out of reach)
    /// in air of density `rho_kg_m3`, m/s.
    pub(crate) fn velocity_down_m_s(&self, at_m: [f64; 3], rho_kg_m3: f64) -> f64 {
        let dz = self.position_m[2] - at_m[2];
        if !(dz > 0.0 && dz < MAX_DROP_M) || self.thrust_n <= 0.0 {
            return 0.0;
        }
        let b = self.radius_m + SPREAD * dz;
        let dx = at_m[0] - self.position_m[0];
        let dy = at_m[1] - self.position_m[1];
        let r2 = dx * dx + dy * dy;
        if r2 > 9.0 * b * b {
            return 0.0;
        }
        let u_c = (2.0 * self.thrust_n / (rho_kg_m3 * std::f64::consts::PI * b * b)).sqrt();
        u_c * (-r2 / (b * b)).exp()
    }
}

/// The downward velocity at `at_m` of every wake in `wakes` but number `own`, in air of density
/// `rho_kg_m3`: the sum over the sources within `reach_m` in x (the largest
/// [`Wake::max_reach_m`]), found by a window search of `order` (the wakes' indices sorted by x),
/// m/s.
pub(crate) fn downwash_at(
    wakes: &[Wake],
    order: &[u32],
    own: usize,
    at_m: [f64; 3],
    rho_kg_m3: f64,
    reach_m: f64,
) -> f64 {
    let reach = reach_m;
    let x = |i: &u32| wakes[*i as usize].position_m[0];
    let from = order.partition_point(|i| x(i) < at_m[0] - reach);
    let mut sum = 0.0;
    for i in &order[from..] {
        if x(i) > at_m[0] + reach {
            break;
        }
        if *i as usize != own {
            sum += wakes[*i as usize].velocity_down_m_s(at_m, rho_kg_m3);
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jet_starts_from_momentum_theory_and_conserves_momentum() {
        let rho = 1.225;
        let area = 4.0 * std::f64::consts::PI * 0.1524f64.powi(2);
        let w = Wake {
            position_m: [0.0, 0.0, 5.0],
            thrust_n: 19.62,
            radius_m: (area / std::f64::consts::PI).sqrt(),
        };
        let v_i = (19.62 / (2.0 * rho * area)).sqrt();
        // Just below the source: twice the induced velocity on the axis.
        assert!((w.velocity_down_m_s([0.0, 0.0, 5.0 - 1e-9], rho) - 2.0 * v_i).abs() < 1e-6);
        // Momentum flux 2 m below, by the midpoint rule over the profile: the thrust.
        let b = w.radius_m + SPREAD * 2.0;
        let (n, r_max) = (4000, 3.0 * b);
        let dr = r_max / n as f64;
        let flux: f64 = (0..n)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                let u = w.velocity_down_m_s([r, 0.0, 3.0], rho);
                rho * u * u * 2.0 * std::f64::consts::PI * r * dr
            })
            .sum();
        assert!((flux / 19.62 - 1.0).abs() < 1e-3, "{flux}");
        // Nothing above the source or beside it beyond its reach.
        assert_eq!(w.velocity_down_m_s([0.0, 0.0, 6.0], rho), 0.0);
        assert_eq!(w.velocity_down_m_s([3.0, 0.0, 4.0], rho), 0.0);
    }
}
