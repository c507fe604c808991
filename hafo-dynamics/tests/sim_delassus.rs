//! The Delassus matrix the step builds per row source (body twists, limit dofs) through the tree-sparse
//! factor equals the dense `J M̃⁻¹ Jᵀ`, and `tau_constraint = Jᵀ f`, on the standing G1 with its foot
//! contacts plus a violated joint limit.

mod sim_support;

use hafo_dynamics::sim::{step, ConeKind};
use nalgebra::DMatrix;
use sim_support::g1_sim;

fn check(cone: ConeKind) {
    let config = sim_support::config_with(0.005, cone);
    let (sm, mut sd, spec) = g1_sim(10.0, config);
    for _ in 0..60 {
        step(&sm, &mut sd).unwrap();
    }
    // Push the left knee past its lower limit so that a limit row joins the contact rows.
    let knee = spec
        .joints
        .iter()
        .find(|j| j.name == "left_knee_joint")
        .unwrap();
    sd.q[knee.idx_q] = sm.model.lower_position_limit()[knee.idx_q] - 0.01;
    step(&sm, &mut sd).unwrap();
    let n = sd.program.n;
    let nv = sm.model.nv;
    assert_eq!(sd.active_limits, 1);
    assert!(n > 12, "rows {n}");
    // Dense J (n × nv) from the step's rows, M̃ (the step's mass matrix with dt·K on its diagonal).
    let mut j = DMatrix::zeros(n, nv);
    let mut row = vec![0.0; nv];
    for i in 0..n {
        sd.constraint_row(&sm, i, &mut row).unwrap();
        j.row_mut(i).copy_from_slice(&row);
    }
    assert!(sd.constraint_row(&sm, n, &mut row).is_err());
    let m = sd.data.mass_matrix.clone();
    let minv = m.cholesky().expect("M̃ is SPD").inverse();
    let a = &j * &minv * j.transpose();
    let scale = a.amax();
    let mut worst: f64 = 0.0;
    for r in 0..n {
        for c in 0..n {
            let h = sd.program.h_at(r, c) - if r == c { sd.program.r[r] } else { 0.0 };
            worst = worst.max((h - a[(r, c)]).abs());
        }
    }
    eprintln!("{cone:?}: {n} rows, max |A_step - J M⁻¹ Jᵀ| = {worst:.2e} (max |A| {scale:.2e})");
    assert!(worst <= 1e-10 * scale, "{worst}");
    // Generalised constraint force.
    let f = nalgebra::DVector::from_column_slice(&sd.lambda);
    let tau = j.transpose() * f;
    let diff = (&tau - &sd.tau_constraint).amax();
    assert!(diff <= 1e-10 * tau.amax().max(1.0), "{diff}");
}

#[test]
fn delassus_matches_dense_elliptic() {
    check(ConeKind::Elliptic);
}

#[test]
fn delassus_matches_dense_pyramidal() {
    check(ConeKind::Pyramidal);
}
