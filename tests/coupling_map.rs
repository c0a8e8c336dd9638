//! The coupling map a recording draws over each pad (|k| of a level receiver at the world's
//! target gap over a grid) against independent integrals: Maxwell's closed form for coaxial
//! circles at the centre, the Neumann double integral over polygons off it.

mod common;

#[test]
fn coupling_map_matches_maxwell_at_the_centre_and_neumann_off_it() {
    use dronecoil::wpt::coil::{Coil, Turn};
    use dronecoil::wpt::inductance::{circle_polyline, maxwell_coaxial, neumann_polylines};
    let root = common::root();
    let tx = Coil::load(&root.join("models/coils/paper_tx.toml")).unwrap();
    let rx = Coil::load(&root.join("models/coils/paper_rx.toml")).unwrap();
    let (gap, n) = (0.1, 21);
    let map = dronecoil::wpt::map::CouplingMap::build(&tx, &rx, gap, 0.3, n);
    let l = (tx.inductance_h * rx.inductance_h).sqrt();
    let circles = |c: &Coil| -> Vec<(f64, f64)> {
        c.turns
            .iter()
            .map(|t| match *t {
                Turn::Circle { radius_m, z_m } => (radius_m, z_m),
                _ => panic!("the paper's coils are circular"),
            })
            .collect()
    };
    // Centre: Maxwell's closed form for coaxial circles, summed over the turn pairs.
    let centre: f64 = circles(&tx)
        .iter()
        .flat_map(|&(ra, za)| {
            circles(&rx)
                .into_iter()
                .map(move |(rb, zb)| maxwell_coaxial(ra, rb, gap + zb - za))
        })
        .sum::<f64>()
        / l;
    let k_centre = map.k[(n / 2) * n + n / 2];
    assert!(
        (k_centre / centre.abs() - 1.0).abs() < 1e-9,
        "{k_centre} vs {centre}"
    );
    // Off the axis: the Neumann double integral over polygons of each turn pair.
    for (i, j) in [(12, 13), (14, 10), (17, 3)] {
        let [x, y] = map.xy(i, j);
        let mut m = 0.0;
        for (ra, za) in circles(&tx) {
            let a = circle_polyline(ra, za, 720);
            for (rb, zb) in circles(&rx) {
                let b: Vec<_> = circle_polyline(rb, zb, 720)
                    .into_iter()
                    .map(|p| p + rapier3d::na::Vector3::new(x, y, gap))
                    .collect();
                m += neumann_polylines(&a, &b);
            }
        }
        let k = map.k[j * n + i];
        assert!(
            (k - (m / l).abs()).abs() < 2e-4 * centre.abs(),
            "({x:.2}, {y:.2}): map {k}, Neumann {}",
            m / l
        );
    }
    // The peak is over the centre, and the grid is symmetric under (x, y) → (−x, −y).
    assert_eq!(map.k_max(), k_centre);
    for j in 0..n {
        for i in 0..n {
            let d = map.k[j * n + i] - map.k[(n - 1 - j) * n + (n - 1 - i)];
            assert!(d.abs() <= 1e-9 * k_centre, "({i}, {j})");
        }
    }
}
