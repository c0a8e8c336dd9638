//! Collision groups: the world's static geometry and the vehicles (rotor rays see only the
//! static geometry).

use rapier3d::prelude::*;

/// Group of the world's static geometry (ground, boxes, pad housings).
pub(crate) const WORLD: Group = Group::GROUP_1;
/// Group of vehicle colliders.
pub(crate) const VEHICLE: Group = Group::GROUP_2;

/// Static colliders touch everything.
pub(crate) fn statics() -> InteractionGroups {
    InteractionGroups::new(WORLD, Group::ALL, InteractionTestMode::And)
}

/// Vehicle colliders touch the statics and other vehicles.
pub(crate) fn vehicles() -> InteractionGroups {
    InteractionGroups::new(VEHICLE, WORLD | VEHICLE, InteractionTestMode::And)
}
