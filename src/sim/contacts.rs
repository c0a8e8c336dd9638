//! Contacts that involve a vehicle, as events: when two owners (vehicles, or a vehicle and a
//! static collider) start touching, how long they touch, and the impulse the contact carried
//! (the contact force summed over the steps of the episode, times dt). An owner has several
//! colliders; one episode lasts while any pair of their colliders touches. The run goes on:
//! a landing is a contact, not a divergence.
//!
//! The handler keeps raw owner tags (collider `user_data`) behind a mutex; nothing is
//! allocated on a step without a new contact.

use rapier3d::prelude::*;
use serde::Serialize;
use std::sync::Mutex;

/// A contact episode between two owners, with their names.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactEvent {
    /// When it started, s.
    pub t_s: f64,
    /// One owner (a vehicle's name).
    pub a: String,
    /// The other (a vehicle's name, or a static collider's: `ground`, a static box, `pad1
    /// housing`).
    pub b: String,
    /// The impulse it carried, N·s.
    pub impulse_n_s: f64,
    /// The largest total contact force of one step, N.
    pub max_force_n: f64,
    /// When it ended, s (none: still touching).
    pub end_t_s: Option<f64>,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct RawEvent {
    pub(crate) t_s: f64,
    pub(crate) a: u128,
    pub(crate) b: u128,
    pub(crate) impulse_n_s: f64,
    pub(crate) max_force_n: f64,
    pub(crate) end_t_s: Option<f64>,
    /// Collider pairs of the two owners in contact now.
    touching: u32,
}

#[derive(Debug, Default)]
struct Inner {
    t_s: f64,
    events: Vec<RawEvent>,
}

/// The event handler of a simulation's physics step.
#[derive(Debug, Default)]
pub(crate) struct Contacts {
    inner: Mutex<Inner>,
}

fn owners(colliders: &ColliderSet, h1: ColliderHandle, h2: ColliderHandle) -> Option<(u128, u128)> {
    let a = colliders.get(h1)?.user_data;
    let b = colliders.get(h2)?.user_data;
    // Vehicle tags are small; statics carry a high bit. Order the pair so that it is stable.
    Some(if a <= b { (a, b) } else { (b, a) })
}

impl Contacts {
    /// Sets the time the next step's events are stamped with (its end).
    pub(crate) fn set_time(&mut self, t_s: f64) {
        if let Ok(i) = self.inner.get_mut() {
            i.t_s = t_s;
        }
    }

    /// The episodes so far.
    pub(crate) fn events(&self) -> Vec<RawEvent> {
        self.inner
            .lock()
            .map(|i| i.events.clone())
            .unwrap_or_default()
    }

    /// Episodes so far.
    pub(crate) fn count(&self) -> usize {
        self.inner.lock().map_or(0, |i| i.events.len())
    }
}

impl EventHandler for Contacts {
    fn handle_collision_event(
        &self,
        _bodies: &RigidBodySet,
        colliders: &ColliderSet,
        event: CollisionEvent,
        _contact_pair: Option<&ContactPair>,
    ) {
        let Some((a, b)) = owners(colliders, event.collider1(), event.collider2()) else {
            return;
        };
        if a == b {
            return;
        }
        let Ok(mut inner) = self.inner.lock() else {
            return;
        };
        let t = inner.t_s;
        let open = inner
            .events
            .iter_mut()
            .rev()
            .find(|e| e.a == a && e.b == b && e.end_t_s.is_none());
        match (event.started(), open) {
            (true, Some(e)) => e.touching += 1,
            (true, None) => inner.events.push(RawEvent {
                t_s: t,
                a,
                b,
                impulse_n_s: 0.0,
                max_force_n: 0.0,
                end_t_s: None,
                touching: 1,
            }),
            (false, Some(e)) => {
                e.touching = e.touching.saturating_sub(1);
                if e.touching == 0 {
                    e.end_t_s = Some(t);
                }
            }
            (false, None) => {}
        }
    }

    fn handle_contact_force_event(
        &self,
        dt: Real,
        _bodies: &RigidBodySet,
        colliders: &ColliderSet,
        contact_pair: &ContactPair,
        total_force_magnitude: Real,
    ) {
        let Some((a, b)) = owners(colliders, contact_pair.collider1, contact_pair.collider2) else {
            return;
        };
        let Ok(mut inner) = self.inner.lock() else {
            return;
        };
        if let Some(e) = inner
            .events
            .iter_mut()
            .rev()
            .find(|e| e.a == a && e.b == b && e.end_t_s.is_none())
        {
            let f = total_force_magnitude as f64;
            e.impulse_n_s += f * dt as f64;
            e.max_force_n = e.max_force_n.max(f);
        }
    }

    fn handle_soft_body_tear_event(&self, _soft_bodies: &SoftBodySet, _event: &SoftBodyTearEvent) {}
}
