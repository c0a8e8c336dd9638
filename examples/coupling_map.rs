//! Where charging works: the coupling map of the paper's coil pair at three gaps — k over the
//! pad's centre, how far off the axis k stays above a pad's on-threshold, and that area.
//! The recording draws the same map over every pad (`world/coils/<pad>/coupling_map`).
//!
//! `cargo run --release --example coupling_map`

use dronecoil::wpt::coil::Coil;
use dronecoil::wpt::map::CouplingMap;

fn main() -> Result<(), dronecoil::Error> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let tx = Coil::load(&root.join("models/coils/paper_tx.toml"))?;
    let rx = Coil::load(&root.join("models/coils/paper_rx.toml"))?;
    let k_on = 0.05; // worlds/quad_patrol.toml's coil.k_on
    let (n, half_width_m) = (41, 0.3);
    println!("  gap m   k centre   k ≥ {k_on} within   area cm²");
    for gap_m in [0.05, 0.10, 0.15] {
        let map = CouplingMap::build(&tx, &rx, gap_m, half_width_m, n);
        let centre = map.k[(n / 2) * n + n / 2];
        // Along +x from the centre, the last grid point above the threshold.
        let reach_m = (n / 2..n)
            .take_while(|&i| map.k[(n / 2) * n + i] >= k_on)
            .last()
            .map_or(0.0, |i| map.xy(i, n / 2)[0]);
        let cell_m2 = (2.0 * half_width_m / (n - 1) as f64).powi(2);
        let area_cm2 = map.k.iter().filter(|&&k| k >= k_on).count() as f64 * cell_m2 * 1e4;
        println!(
            "{gap_m:7.2} {centre:10.4} {:12.3} m {area_cm2:10.0}",
            reach_m
        );
    }
    Ok(())
}
