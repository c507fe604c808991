//! [`Data`]: every buffer the algorithms read and write, so that they never allocate.
//!
//! Each field says its shape (`njoints` counts the world placeholder, so body `i` is at index `i`) and
//! which algorithm writes it. Fields written by one algorithm are only valid after that algorithm ran
//! on the current state. Scratch fields used internally are `pub(crate)`.

use crate::model::Model;
use crate::spatial::{Force, Motion, OriginInertia, SE3};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3, Vector6};

/// Work buffers and results of the algorithms for one [`Model`]. Create with [`Data::new`].
#[derive(Clone, Debug)]
pub struct Data {
    // ---- positions: forward_kinematics, frames, rnea, crba, aba, center_of_mass, energies ----
    /// `[njoints]` `parent_from_body` = joint placement · joint motion(q) (Pinocchio `liMi`).
    /// Written by every algorithm that takes q.
    pub parent_from_body: Vec<SE3>,
    /// `[njoints]` `world_from_body` (Pinocchio `oMi`). Written by every algorithm that takes q.
    pub world_from_body: Vec<SE3>,
    /// `[nframes]` `world_from_frame` (Pinocchio `oMf`). Written by `update_frame_placements`,
    /// `frames_forward_kinematics`.
    pub world_from_frame: Vec<SE3>,

    // ---- velocities and accelerations: forward_kinematics (v, a), rnea, aba, kinetic_energy ----
    /// `[njoints]` body twist in the body frame (Pinocchio LOCAL `v`). Written by forward_kinematics
    /// with v, rnea, nonlinear_effects, aba, kinetic_energy.
    pub body_velocity: Vec<Motion>,
    /// `[njoints]` body spatial acceleration in the body frame, gravity NOT included (Pinocchio `a`).
    /// Written by forward_kinematics with a and by aba.
    pub body_acceleration: Vec<Motion>,
    /// `[njoints]` body spatial acceleration minus gravity, body frame (Pinocchio `a_gf`). Written by rnea.
    pub body_acceleration_gravity: Vec<Motion>,
    /// `[njoints]` spatial force transmitted by joint `i` to body `i`, in body frame `i` (Pinocchio `f`).
    /// Written by rnea (gravity and motion of the whole subtree included).
    pub body_force: Vec<Force>,

    // ---- joint-space results ----
    /// `[nv]` joint torques/base wrench. Written by rnea.
    pub tau: DVector<f64>,
    /// `[nv]` generalised gravity g(q). Written by generalized_gravity.
    pub gravity_torque: DVector<f64>,
    /// `[nv]` non-linear effects C(q,v)v + g(q). Written by nonlinear_effects.
    pub nle: DVector<f64>,
    /// `[nv]` joint accelerations. Written by aba.
    pub ddq: DVector<f64>,
    /// `[nv × nv]` joint-space mass matrix, full symmetric, armature on the diagonal. Written by crba.
    pub mass_matrix: DMatrix<f64>,
    /// `[nv × nv]` tree-sparse factor of the mass matrix `M = Lᵀ D L` (`L` unit lower triangular):
    /// entry `(k, i)`, `i` an ancestor dof of `k`, holds `L[k][i]`; `(k, k)` holds `D[k]`; other entries
    /// are meaningless. Written by `ltdl_factor`.
    pub mass_matrix_factor: DMatrix<f64>,
    /// `[nv]` the inverse of D of the factor. Written by `ltdl_factor`.
    pub mass_matrix_factor_dinv: DVector<f64>,
    /// `[nv × nv]` inverse of the mass matrix, both triangles. Written by `mass_matrix_inverse` and
    /// `mass_matrix_inverse_from_q`.
    pub mass_matrix_inverse: DMatrix<f64>,
    /// `[nv]` solution of the last `ltdl_solve` / scratch. Written by `ltdl_solve`.
    pub solve_buffer: DVector<f64>,

    // ---- Jacobians ----
    /// `[6 × nv]` joint motion subspaces in the world frame (Pinocchio `data.J`, WORLD convention):
    /// column k is the spatial velocity (world origin, world axes) produced by a unit rate of dof k.
    /// Written by compute_joint_jacobians (all columns), by crba and aba (all columns), by
    /// frame_jacobian (support columns only).
    pub joint_jacobians: Matrix6xX<f64>,
    /// `[6 × nv]` the last frame Jacobian asked for. Written by frame_jacobian / get_frame_jacobian.
    pub frame_jacobian: Matrix6xX<f64>,

    // ---- centre of mass ----
    /// Whole-body centre of mass in the world frame (m). Written by center_of_mass, jacobian_center_of_mass.
    pub com: Vector3<f64>,
    /// `[njoints]` centre of mass of the subtree rooted at body `i`, world frame (index 0 = whole body).
    /// Written by center_of_mass, jacobian_center_of_mass.
    pub subtree_com: Vec<Vector3<f64>>,
    /// `[njoints]` mass of the subtree rooted at body `i` (index 0 = total). Written by center_of_mass.
    pub subtree_mass: Vec<f64>,
    /// `[3 × nv]` Jacobian of the whole-body centre of mass, world frame. Written by jacobian_center_of_mass.
    pub com_jacobian: Matrix3xX<f64>,

    // ---- energies ----
    /// Kinetic energy ½ vᵀ M v (J). Written by kinetic_energy.
    pub kinetic_energy: f64,
    /// Potential energy -Σ mᵢ g·cᵢ (J), zero at z = 0. Written by potential_energy.
    pub potential_energy: f64,

    // ---- scratch (internal) ----
    /// `[njoints]` body inertias in the world frame (crba composite inertias, aba).
    pub(crate) world_inertia: Vec<OriginInertia>,
    /// `[njoints]` articulated-body inertias, world frame (aba).
    pub(crate) articulated_inertia: Vec<Matrix6<f64>>,
    /// `[njoints]` articulated bias forces, world frame (aba).
    pub(crate) articulated_bias: Vec<Vector6<f64>>,
    /// `[njoints]` world spatial velocities (aba).
    pub(crate) world_velocity: Vec<Motion>,
    /// `[njoints]` world spatial accelerations / velocity-product terms (aba).
    pub(crate) world_acceleration: Vec<Motion>,
    /// `[njoints]` `U = IA S` (first nv columns used) (aba).
    pub(crate) aba_u: Vec<Matrix6<f64>>,
    /// `[njoints]` `D⁻¹ = (Sᵀ IA S)⁻¹` (top-left nv × nv used) (aba).
    pub(crate) aba_dinv: Vec<Matrix6<f64>>,
    /// `[nv]` `u = τ - Sᵀ pA` (aba).
    pub(crate) aba_uvec: DVector<f64>,
    /// `[nv × nv]` columns of `L⁻¹` (mass_matrix_inverse).
    pub(crate) inverse_scratch: DMatrix<f64>,
    /// Packed rows of the factor along each dof's chain to the root (ltdl_factor).
    pub(crate) factor_packed: Vec<f64>,
    /// `[6 × nv]` bias forces of the unit-torque columns, six rows of nv (mass_matrix_inverse_from_q).
    pub(crate) minv_force: Vec<f64>,
    /// `[depth × 6 × nv]` accelerations of the unit-torque columns, one `6 × nv` block (six rows of nv)
    /// per tree depth (mass_matrix_inverse_from_q).
    pub(crate) minv_accel: Vec<f64>,
    /// `[njoints]` `U D⁻¹` (first nv columns used) (mass_matrix_inverse_from_q).
    pub(crate) minv_ud: Vec<Matrix6<f64>>,
}

impl Data {
    /// Buffers sized for `model`, zero-initialised (placements at identity).
    pub fn new(model: &Model) -> Self {
        let nj = model.njoints();
        let nv = model.nv;
        let depth = model.supports.iter().map(Vec::len).max().unwrap_or(0);
        Self {
            parent_from_body: vec![SE3::identity(); nj],
            world_from_body: vec![SE3::identity(); nj],
            world_from_frame: vec![SE3::identity(); model.nframes()],
            body_velocity: vec![Motion::zero(); nj],
            body_acceleration: vec![Motion::zero(); nj],
            body_acceleration_gravity: vec![Motion::zero(); nj],
            body_force: vec![Force::zero(); nj],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            gravity_torque: DVector::zeros(nv),
            ddq: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            mass_matrix_factor: DMatrix::zeros(nv, nv),
            mass_matrix_factor_dinv: DVector::zeros(nv),
            mass_matrix_inverse: DMatrix::zeros(nv, nv),
            solve_buffer: DVector::zeros(nv),
            joint_jacobians: Matrix6xX::zeros(nv),
            frame_jacobian: Matrix6xX::zeros(nv),
            com: Vector3::zeros(),
            subtree_com: vec![Vector3::zeros(); nj],
            subtree_mass: vec![0.0; nj],
            com_jacobian: Matrix3xX::zeros(nv),
            kinetic_energy: 0.0,
            potential_energy: 0.0,
            world_inertia: vec![OriginInertia::default(); nj],
            articulated_inertia: vec![Matrix6::zeros(); nj],
            articulated_bias: vec![Vector6::zeros(); nj],
            world_velocity: vec![Motion::zero(); nj],
            world_acceleration: vec![Motion::zero(); nj],
            aba_u: vec![Matrix6::zeros(); nj],
            aba_dinv: vec![Matrix6::zeros(); nj],
            aba_uvec: DVector::zeros(nv),
            inverse_scratch: DMatrix::zeros(nv, nv),
            factor_packed: vec![0.0; model.dof_chain.len()],
            minv_force: vec![0.0; 6 * nv],
            minv_accel: vec![0.0; depth * 6 * nv],
            minv_ud: vec![Matrix6::zeros(); nj],
        }
    }
}
