//! The rigid-body stages the step needs, in the world frame, writing the documented [`Data`] fields.
//!
//! `kinematics` writes `parent_from_body`, `world_from_body` and `joint_jacobians` (motion subspaces,
//! world origin, world axes); `mass_matrix` the CRBA `mass_matrix` (armature included); `bias_forces`
//! the `nle` = C(q,v)v + g(q) by RNEA; `factor` the tree-sparse `M = Lᵀ D L` into `mass_matrix_factor`
//! and `mass_matrix_factor_dinv`; `solve_in_place` solves with that factor. They take the step's
//! already computed kinematics where possible, so the step evaluates each quantity once.

use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};

use crate::joint::Axis;
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SE3};
use crate::Data;

/// Rotation matrix of a rotation by `angle` about a unit axis.
fn axis_rotation(axis: &Axis, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match axis {
        Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        other => {
            let a = other.vector();
            let k = crate::spatial::skew(&a);
            Matrix3::identity() + k * s + k * k * (1.0 - c)
        }
    }
}

/// Body placements and world motion subspaces at `q`.
pub fn kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    for (i, j) in model.joints().iter().enumerate().skip(1) {
        // Joint motion and placement in the parent.
        let motion = match &j.jtype {
            JointType::Revolute(axis) => {
                SE3::new(axis_rotation(axis, q[j.idx_q]), Vector3::zeros())
            }
            JointType::Prismatic(axis) => SE3::new(Matrix3::identity(), axis.vector() * q[j.idx_q]),
            JointType::FreeFlyer => {
                let iq = j.idx_q;
                let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[iq + 6],
                    q[iq + 3],
                    q[iq + 4],
                    q[iq + 5],
                ));
                SE3::new(
                    *quat.to_rotation_matrix().matrix(),
                    Vector3::new(q[iq], q[iq + 1], q[iq + 2]),
                )
            }
            JointType::Universe => SE3::identity(),
        };
        let pfb = j.placement.compose(&motion);
        let wfb = data.world_from_body[j.parent.0].compose(&pfb);
        data.parent_from_body[i] = pfb;
        data.world_from_body[i] = wfb;
        // Motion subspace columns at the world origin, world axes.
        let r = &wfb.rotation;
        let p = &wfb.translation;
        let mut set = |k: usize, lin: Vector3<f64>, ang: Vector3<f64>| {
            let mut col = data.joint_jacobians.column_mut(k);
            col[0] = lin.x;
            col[1] = lin.y;
            col[2] = lin.z;
            col[3] = ang.x;
            col[4] = ang.y;
            col[5] = ang.z;
        };
        match &j.jtype {
            JointType::Revolute(axis) => {
                let w = r * axis.vector();
                set(j.idx_v, p.cross(&w), w);
            }
            JointType::Prismatic(axis) => set(j.idx_v, r * axis.vector(), Vector3::zeros()),
            JointType::FreeFlyer => {
                for a in 0..3 {
                    let e = r.column(a).into_owned();
                    set(j.idx_v + a, e, Vector3::zeros());
                    set(j.idx_v + 3 + a, p.cross(&e), e);
                }
            }
            JointType::Universe => {}
        }
    }
}

/// Inertia of a body about the world origin in world axes: (mass, mass·com, rotational inertia at origin).
#[derive(Clone, Copy, Debug, Default)]
pub struct WorldInertia {
    m: f64,
    h: Vector3<f64>,
    i: Matrix3<f64>,
}

impl WorldInertia {
    fn of_body(model: &Model, data: &Data, b: usize) -> Self {
        let inr = &model.bodies()[b].inertia;
        let x = &data.world_from_body[b];
        let c = x.rotation * inr.com + x.translation;
        let ic = x.rotation * inr.rotational_inertia_at_com * x.rotation.transpose();
        let cx = crate::spatial::skew(&c);
        Self {
            m: inr.mass,
            h: c * inr.mass,
            i: ic - cx * cx * inr.mass,
        }
    }

    /// Spatial force I·V for V = (v, ω) at the world origin.
    #[inline]
    fn apply(&self, lin: &Vector3<f64>, ang: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (
            lin * self.m + ang.cross(&self.h),
            self.h.cross(lin) + self.i * ang,
        )
    }

    fn add(&mut self, o: &WorldInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }
}

/// Joint-space mass matrix by the composite rigid body algorithm (needs `kinematics`), armature added.
/// `composite` is a reusable buffer of composite inertias (one per joint after the call).
pub fn mass_matrix(model: &Model, data: &mut Data, composite: &mut Vec<WorldInertia>) {
    let nj = model.njoints();
    let nv = model.nv;
    // Composite inertias, leaves to root.
    composite.clear();
    for b in 0..nj {
        composite.push(if b == 0 {
            WorldInertia::default()
        } else {
            WorldInertia::of_body(model, data, b)
        });
    }
    for b in (1..nj).rev() {
        let parent = model.joints()[b].parent.0;
        if parent > 0 {
            let child = composite[b];
            composite[parent].add(&child);
        }
    }
    data.mass_matrix.fill(0.0);
    for b in (1..nj).rev() {
        let j = &model.joints()[b];
        let ic = composite[b];
        for a in 0..j.nv {
            let k = j.idx_v + a;
            let col = data.joint_jacobians.column(k);
            let (f, n) = ic.apply(
                &Vector3::new(col[0], col[1], col[2]),
                &Vector3::new(col[3], col[4], col[5]),
            );
            // M[k, l] = S_lᵀ (Ic S_k) for l = k and every ancestor dof.
            let mut l = Some(k);
            while let Some(li) = l {
                let s = data.joint_jacobians.column(li);
                let val =
                    s[0] * f.x + s[1] * f.y + s[2] * f.z + s[3] * n.x + s[4] * n.y + s[5] * n.z;
                data.mass_matrix[(k, li)] = val;
                data.mass_matrix[(li, k)] = val;
                l = model.dof_parent(li);
            }
        }
    }
    let arm = model.armature();
    for k in 0..nv {
        data.mass_matrix[(k, k)] += arm[k];
    }
}

/// Non-linear effects C(q, v) v + g(q) by RNEA in the world frame (needs `kinematics`), into `data.nle`.
pub fn bias_forces(model: &Model, data: &mut Data, _q: &DVector<f64>, v: &DVector<f64>) {
    let nj = model.njoints();
    let g = model.gravity;
    // Forward pass: world velocities and bias accelerations (gravity as a base acceleration −g).
    data.world_velocity[0] = Motion::zero();
    data.world_acceleration[0] = Motion::new(-g, Vector3::zeros());
    for b in 1..nj {
        let j = &model.joints()[b];
        let parent = j.parent.0;
        let mut sv = Motion::zero();
        for a in 0..j.nv {
            let k = j.idx_v + a;
            let col = data.joint_jacobians.column(k);
            sv += Motion::new(
                Vector3::new(col[0], col[1], col[2]),
                Vector3::new(col[3], col[4], col[5]),
            ) * v[k];
        }
        let vel = data.world_velocity[parent] + sv;
        let acc = data.world_acceleration[parent] + vel.cross(&sv);
        data.world_velocity[b] = vel;
        data.world_acceleration[b] = acc;
        // Body force f = I a + v ×* (I v), world frame at the origin.
        let inr = WorldInertia::of_body(model, data, b);
        let (fa, na) = inr.apply(&acc.linear, &acc.angular);
        let (fm, nm) = inr.apply(&vel.linear, &vel.angular);
        let f_lin = fa + vel.angular.cross(&fm);
        let f_ang = na + vel.linear.cross(&fm) + vel.angular.cross(&nm);
        data.body_force[b] = crate::spatial::Force::new(f_lin, f_ang);
    }
    // Backward pass: project on the motion subspaces and accumulate into parents.
    for b in (1..nj).rev() {
        let j = &model.joints()[b];
        let f = data.body_force[b];
        for a in 0..j.nv {
            let k = j.idx_v + a;
            let s = data.joint_jacobians.column(k);
            data.nle[k] = s[0] * f.linear.x
                + s[1] * f.linear.y
                + s[2] * f.linear.z
                + s[3] * f.angular.x
                + s[4] * f.angular.y
                + s[5] * f.angular.z;
        }
        let parent = j.parent.0;
        if parent > 0 {
            let pf = data.body_force[parent];
            data.body_force[parent] = pf + f;
        }
    }
}

/// Tree-sparse factorisation `M = Lᵀ D L` of `data.mass_matrix` (Featherstone's LTDL).
pub fn factor(model: &Model, data: &mut Data) {
    let nv = model.nv;
    let h = &mut data.mass_matrix_factor;
    h.copy_from(&data.mass_matrix);
    for k in (0..nv).rev() {
        let mut i = model.dof_parent(k);
        while let Some(ii) = i {
            let a = h[(k, ii)] / h[(k, k)];
            let mut j = Some(ii);
            while let Some(jj) = j {
                h[(ii, jj)] -= a * h[(k, jj)];
                j = model.dof_parent(jj);
            }
            h[(k, ii)] = a;
            i = model.dof_parent(ii);
        }
    }
    for k in 0..nv {
        data.mass_matrix_factor_dinv[k] = 1.0 / h[(k, k)];
    }
}

/// Solves `M x = b` in place with the factor (`x = L⁻¹ D⁻¹ L⁻ᵀ b`).
pub fn solve_in_place(model: &Model, data: &Data, x: &mut DVector<f64>) {
    let nv = model.nv;
    let h = &data.mass_matrix_factor;
    // Lᵀ y = b, leaves to root.
    for i in (0..nv).rev() {
        let xi = x[i];
        let mut j = model.dof_parent(i);
        while let Some(jj) = j {
            x[jj] -= h[(i, jj)] * xi;
            j = model.dof_parent(jj);
        }
    }
    // D⁻¹.
    for i in 0..nv {
        x[i] *= data.mass_matrix_factor_dinv[i];
    }
    // L x = y, root to leaves.
    for i in 0..nv {
        let mut j = model.dof_parent(i);
        let mut s = x[i];
        while let Some(jj) = j {
            s -= h[(i, jj)] * x[jj];
            j = model.dof_parent(jj);
        }
        x[i] = s;
    }
}

/// `y ← L⁻ᵀ y` restricted to a body's dof chain (leaf first), where `y` is a Jacobian row that is zero
/// off the chain. Used for the Delassus matrix `A = Yᵀ D⁻¹ Y`.
pub fn solve_lt_on_chain(data: &Data, chain: &[usize], y: &mut [f64], model: &Model) {
    let h = &data.mass_matrix_factor;
    for &i in chain {
        let yi = y[i];
        if yi == 0.0 {
            continue;
        }
        let mut j = model.dof_parent(i);
        while let Some(jj) = j {
            y[jj] -= h[(i, jj)] * yi;
            j = model.dof_parent(jj);
        }
    }
}

/// `q ← q ⊕ dt·v` on the configuration manifold (free flyer: right-multiplied SE3 exponential).
/// `_scratch` is unused space kept for API stability.
pub fn integrate_in_place(
    model: &Model,
    q: &mut DVector<f64>,
    v: &DVector<f64>,
    dt: f64,
    _scratch: &mut DVector<f64>,
) {
    for j in model.joints().iter().skip(1) {
        match j.jtype {
            JointType::FreeFlyer => {
                let (iq, iv) = (j.idx_q, j.idx_v);
                let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[iq + 6],
                    q[iq + 3],
                    q[iq + 4],
                    q[iq + 5],
                ));
                let pose = SE3::new(
                    *quat.to_rotation_matrix().matrix(),
                    Vector3::new(q[iq], q[iq + 1], q[iq + 2]),
                );
                let nu = Motion::new(
                    Vector3::new(v[iv], v[iv + 1], v[iv + 2]) * dt,
                    Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]) * dt,
                );
                let next = pose.compose(&SE3::exp6(&nu));
                let qn = UnitQuaternion::from_rotation_matrix(
                    &nalgebra::Rotation3::from_matrix_unchecked(next.rotation),
                );
                let c = qn.quaternion().coords;
                // Keep the quaternion's hemisphere continuous.
                let sign = if c.w * q[iq + 6] + c.x * q[iq + 3] + c.y * q[iq + 4] + c.z * q[iq + 5]
                    < 0.0
                {
                    -1.0
                } else {
                    1.0
                };
                q[iq] = next.translation.x;
                q[iq + 1] = next.translation.y;
                q[iq + 2] = next.translation.z;
                q[iq + 3] = sign * c.x;
                q[iq + 4] = sign * c.y;
                q[iq + 5] = sign * c.z;
                q[iq + 6] = sign * c.w;
            }
            JointType::Revolute(_) | JointType::Prismatic(_) => q[j.idx_q] += dt * v[j.idx_v],
            JointType::Universe => {}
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
