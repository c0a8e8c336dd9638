//! The transmitter's tabulated vector potential against the exact mutual inductance, at the
//! poses the pose table cannot reduce: a receiver tilted out of the plane of its offset.

use dronecoil::wpt::coil::{Coil, mutual, table_coordinates};
use dronecoil::wpt::field::{FieldTable, ReceiverPoints};
use rapier3d::na::{Isometry3, Translation3, UnitQuaternion};
use std::path::Path;

fn coils() -> (Coil, Coil) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    (
        Coil::load(&root.join("models/coils/paper_tx.toml")).expect("tx"),
        Coil::load(&root.join("models/coils/paper_rx.toml")).expect("rx"),
    )
}

/// A receiver at `gap`, offset along x, rolled about x and pitched about y, yawed.
fn pose(gap: f64, x: f64, y: f64, roll: f64, pitch: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, gap),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

#[test]
fn out_of_plane_tilts_match_the_exact_integral_within_1e_5_of_the_aligned_coupling() {
    let (tx, rx) = coils();
    let field = FieldTable::build(&tx, 1.1).expect("circular transmitter");
    let points = ReceiverPoints::of(&rx);
    let mut worst = 0.0_f64;
    let mut checked = 0;
    for gap in [0.05, 0.07, 0.1, 0.15, 0.25] {
        let aligned = mutual(&tx, &rx, &pose(gap, 0.0, 0.0, 0.0, 0.0, 0.0));
        for (x, y) in [
            (0.0, 0.0),
            (0.05, 0.0),
            (0.12, 0.03),
            (0.0, 0.2),
            (0.3, -0.1),
        ] {
            for (roll, pitch) in [(0.1, 0.0), (0.05, -0.08), (-0.3, 0.2), (0.0, 0.25)] {
                let rel = pose(gap, x, y, roll, pitch, 0.7);
                let exact = mutual(&tx, &rx, &rel);
                let tabulated = field.mutual(&points, &rel).expect("inside the grid");
                let err = (tabulated - exact).abs() / aligned.abs();
                worst = worst.max(err);
                checked += 1;
                assert!(
                    err < 1e-5,
                    "gap {gap}, ({x}, {y}), roll {roll}, pitch {pitch}: {tabulated:.6e} vs exact \
                     {exact:.6e} ({err:.2e} of the aligned M)"
                );
            }
        }
    }
    assert_eq!(checked, 100);
    eprintln!("worst error {worst:.2e} of the aligned coupling");
}

#[test]
fn the_poses_it_serves_are_the_ones_the_pose_table_refuses() {
    // A roll with an offset along x tilts the normal out of the offset's plane.
    let rel = pose(0.1, 0.05, 0.0, 0.1, 0.0, 0.0);
    assert!(table_coordinates(&rel).is_none());
    // The same pose in the table's plane is reducible.
    assert!(table_coordinates(&pose(0.1, 0.05, 0.0, 0.0, 0.1, 0.0)).is_some());
}

#[test]
fn a_point_below_the_grid_falls_back_and_the_field_is_zero_on_the_axis() {
    let (tx, rx) = coils();
    let field = FieldTable::build(&tx, 0.5).expect("circular transmitter");
    let points = ReceiverPoints::of(&rx);
    // Receiver plane 1 cm above the transmitter's: below the grid's 2 cm floor.
    assert!(
        field
            .mutual(&points, &pose(0.01, 0.0, 0.0, 0.0, 0.0, 0.0))
            .is_none()
    );
    // Beyond the grid's reach.
    assert!(
        field
            .mutual(&points, &pose(0.1, 0.6, 0.0, 0.0, 0.0, 0.0))
            .is_none()
    );
    assert_eq!(field.a_phi(0.0, 0.1), Some(0.0));
    // Odd in ρ near the axis, linear: A(2h) ≈ 2·A(h).
    let (a1, a2) = (
        field.a_phi(0.001, 0.1).expect("in"),
        field.a_phi(0.002, 0.1).expect("in"),
    );
    assert!((a2 / a1 - 2.0).abs() < 1e-3, "{a1} {a2}");
}
