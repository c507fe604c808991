//! `mass_matrix_inverse_from_q` on the built-in G1 (free flyer, fixed base) and H1-2 at the states of the
//! Pinocchio reference files (`hafo-robots/tests/data/*_pinocchio.json`): it inverts Pinocchio's mass matrix
//! and equals `crba` + `ltdl_factor` + `mass_matrix_inverse`.

use hafo_dynamics::*;
use hafo_robots::reference::{IndexMap, Reference};
use hafo_robots::LoadOptions;
use nalgebra::DMatrix;
use std::path::PathBuf;

fn reference(file: &str) -> Reference {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../hafo-robots/tests/data")
        .join(file);
    Reference::from_file(path).unwrap()
}

fn check(model: &Model, file: &str) {
    let reference = reference(file);
    let map = IndexMap::new(model, &reference).unwrap();
    let nv = model.nv;
    let mut data = Data::new(model);
    assert!(!reference.samples.is_empty());
    for (s, sample) in reference.samples.iter().enumerate() {
        let q = map.q_to_ours(&sample.q);
        mass_matrix_inverse_from_q(model, &mut data, q.as_slice()).unwrap();
        let inv = data.mass_matrix_inverse.clone();
        // Pinocchio's M in our dof order.
        let mut m = DMatrix::zeros(nv, nv);
        for (i, row) in sample.mass_matrix.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                m[(map.v[i], map.v[j])] = x;
            }
        }
        let identity = (&m * &inv - DMatrix::identity(nv, nv)).amax();
        assert!(
            identity < 1e-8,
            "{file} sample {s}: M_pinocchio · M⁻¹ - I = {identity:e}"
        );
        let pin_inv = m.cholesky().unwrap().inverse();
        let err = (&inv - &pin_inv).amax() / pin_inv.amax();
        assert!(
            err < 1e-8,
            "{file} sample {s}: vs inverse of Pinocchio's M, relative {err:e}"
        );
        // Against the three-step path on the same q.
        crba(model, &mut data, q.as_slice()).unwrap();
        ltdl_factor(model, &mut data).unwrap();
        mass_matrix_inverse(model, &mut data).unwrap();
        let three = &data.mass_matrix_inverse;
        let err = (&inv - three).amax() / three.amax();
        assert!(
            err < 1e-10,
            "{file} sample {s}: vs crba + factor + inverse, relative {err:e}"
        );
        // Both triangles written (exactly mirrored on the direct path; the fallback's column solves of a
        // non-depth-first model such as the H1-2 agree to rounding).
        let asym = (&inv - inv.transpose()).amax() / inv.amax();
        assert!(asym < 1e-12, "{file} sample {s}: asymmetry {asym:e}");
    }
}

#[test]
fn g1_free_flyer_minverse_matches_pinocchio() {
    check(&hafo_robots::g1_29dof().model, "g1_pinocchio.json");
}

#[test]
fn g1_fixed_base_minverse_matches_pinocchio() {
    let g1 = hafo_robots::g1_29dof_with(&LoadOptions::fixed_base()).unwrap();
    check(&g1.model, "g1_fixed_pinocchio.json");
}

#[test]
fn h1_2_minverse_matches_pinocchio() {
    check(&hafo_robots::h1_2().model, "h1_2_pinocchio.json");
}
