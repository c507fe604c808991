//! The two rigid-body stages of the step that the crate's algorithms do not provide in the form the step
//! needs; everything else (placements, motion subspaces, CRBA, the LTDL factor and its solves, manifold
//! integration) is the crate's own ([`crate::crba`], [`crate::ltdl_factor`], [`crate::integrate`], ...).
//!
//! * [`bias_forces`]: C(q, v) v + g(q) by a world-frame RNEA that starts from the placements and world
//!   motion subspaces [`crate::crba`] has just written. [`crate::nonlinear_effects`] computes the same
//!   vector in body frames but recomputes every placement first (a whole forward-kinematics pass); the
//!   step already has them, and it also needs the world twist of every body (contact-row velocities),
//!   which this pass yields on the way.
//! * [`dexp_inv_correct`]: the RK4 stage-velocity map of the free flyer (no counterpart in the crate).

use nalgebra::{DVector, Matrix6xX, Vector3};

use crate::model::{JointType, Model};
use crate::spatial::{Force, Motion, OriginInertia, SE3};

/// Column `k` of a `6 × nv` matrix of spatial vectors as a [`Motion`].
#[inline(always)]
pub(crate) fn jac_column(jac: &Matrix6xX<f64>, k: usize) -> Motion {
    let c = &jac.as_slice()[6 * k..6 * k + 6];
    Motion::new(
        Vector3::new(c[0], c[1], c[2]),
        Vector3::new(c[3], c[4], c[5]),
    )
}

/// The joint twist `Σ S_k v_k` of joint `j` (world origin, world axes).
#[inline(always)]
fn joint_twist(jac: &Matrix6xX<f64>, j: &crate::model::Joint, v: &[f64]) -> Motion {
    let mut sv = Motion::zero();
    for (k, vk) in v.iter().enumerate().skip(j.idx_v).take(j.nv) {
        sv += jac_column(jac, k) * *vk;
    }
    sv
}

/// Work buffers of [`bias_forces`] (one entry per joint, the world included).
#[derive(Clone, Debug)]
pub(crate) struct BiasScratch {
    /// Velocity-product accelerations minus gravity, world frame at the world origin.
    acc: Vec<Motion>,
    /// Subtree forces, world frame at the world origin.
    force: Vec<Force>,
}

impl BiasScratch {
    pub(crate) fn new(njoints: usize) -> Self {
        Self {
            acc: vec![Motion::zero(); njoints],
            force: vec![Force::zero(); njoints],
        }
    }
}

/// Body world twists (world origin, world axes) at `v` from the world motion subspaces `jac`, into `vel`.
pub(crate) fn world_twists(model: &Model, jac: &Matrix6xX<f64>, v: &[f64], vel: &mut [Motion]) {
    vel[0] = Motion::zero();
    for (b, j) in model.joints().iter().enumerate().skip(1) {
        vel[b] = vel[j.parent.0] + joint_twist(jac, j, v);
    }
}

/// Non-linear effects `C(q, v) v + g(q)` into `nle` (`[nv]`), from the placements `world_from_body` and
/// the world motion subspaces `jac` of the current q (as written by [`crate::crba`]).
///
/// Writes the world twist of every body into `vel` (`[njoints]`, world origin and axes).
pub(crate) fn bias_forces(
    model: &Model,
    world_from_body: &[SE3],
    jac: &Matrix6xX<f64>,
    v: &[f64],
    vel: &mut [Motion],
    scratch: &mut BiasScratch,
    nle: &mut DVector<f64>,
) {
    let bodies = model.bodies();
    // Forward: world twists, velocity-product accelerations (gravity as an upward base acceleration)
    // and the force each body needs, f = I a + v ×* (I v), all about the world origin.
    vel[0] = Motion::zero();
    scratch.acc[0] = Motion::new(-model.gravity, Vector3::zeros());
    for (b, j) in model.joints().iter().enumerate().skip(1) {
        let p = j.parent.0;
        let sv = joint_twist(jac, j, v);
        let w = vel[p] + sv;
        let a = scratch.acc[p] + w.cross(&sv);
        let inertia = OriginInertia::from_inertia(&bodies[b].inertia, &world_from_body[b]);
        scratch.force[b] = inertia.mul_motion(&a) + w.cross_force(&inertia.mul_motion(&w));
        vel[b] = w;
        scratch.acc[b] = a;
    }
    // Backward: project each subtree force on its joint's subspace and pass it to the parent.
    let out = nle.as_mut_slice();
    for (b, j) in model.joints().iter().enumerate().skip(1).rev() {
        let f = scratch.force[b];
        for (k, o) in out.iter_mut().enumerate().skip(j.idx_v).take(j.nv) {
            *o = jac_column(jac, k).dot(&f);
        }
        if j.parent.0 > 0 {
            scratch.force[j.parent.0] += f;
        }
    }
}

/// Maps the free-flyer part of a body twist `v` to the tangent space at the step start:
/// `v ← dexp⁻¹(−ξ) v ≈ v + ½ ad_ξ v + (1/12) ad_ξ² v` with `ξ = h·xi_rate` (body twists are
/// right-trivialised: q = q0·exp(ξ) gives v = dexp(−ξ) ξ̇); enough for 4th order.
pub fn dexp_inv_correct(model: &Model, xi_rate: &DVector<f64>, h: f64, v: &mut DVector<f64>) {
    let ad = |rho: &Vector3<f64>, phi: &Vector3<f64>, u: &Vector3<f64>, w: &Vector3<f64>| {
        (phi.cross(u) + rho.cross(w), phi.cross(w))
    };
    for j in model.joints().iter().skip(1) {
        if !matches!(j.jtype, JointType::FreeFlyer) {
            continue;
        }
        let i = j.idx_v;
        let rho = Vector3::new(xi_rate[i], xi_rate[i + 1], xi_rate[i + 2]) * h;
        let phi = Vector3::new(xi_rate[i + 3], xi_rate[i + 4], xi_rate[i + 5]) * h;
        let u = Vector3::new(v[i], v[i + 1], v[i + 2]);
        let w = Vector3::new(v[i + 3], v[i + 4], v[i + 5]);
        let (a1, b1) = ad(&rho, &phi, &u, &w);
        let (a2, b2) = ad(&rho, &phi, &a1, &b1);
        let lin = u + a1 * 0.5 + a2 / 12.0;
        let ang = w + b1 * 0.5 + b2 / 12.0;
        for k in 0..3 {
            v[i + k] = lin[k];
            v[i + 3 + k] = ang[k];
        }
    }
}
