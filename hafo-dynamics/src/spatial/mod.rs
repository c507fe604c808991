//! Spatial algebra: rigid transforms ([`SE3`]), spatial motion and force vectors ([`Motion`], [`Force`]),
//! rigid-body spatial inertias ([`Inertia`]) and the exponential/logarithm maps of SO(3) and SE(3).
//!
//! Spatial vectors are ordered `[linear; angular]` (Pinocchio order). A transform named `a_from_b` maps
//! coordinates of frame `b` into frame `a`: `p_a = R p_b + t`. Motions transform with `act` (b → a) and
//! `act_inv` (a → b); forces transform with `act_force` / `act_inv_force`, so that power is frame
//! invariant: `⟨M.act(m), M.act_force(f)⟩ = ⟨m, f⟩`.

mod force;
mod inertia;
mod motion;
mod se3;
mod so3;

pub use force::Force;
pub use inertia::{Inertia, OriginInertia};
pub use motion::Motion;
pub use se3::SE3;
pub use so3::{exp3, log3, skew};
