//! The fast solver (PGS) against the reference (Clarabel) on the G1's contact programs, and the
//! simulation-level agreement of the two.

mod sim_support;

use hafo_dynamics::sim::clarabel_solver::ClarabelContactSolver;
use hafo_dynamics::sim::{step, ConeKind, ContactParams, SimConfig, SolverKind};
use sim_support::g1_sim;

fn check_cone(cone: ConeKind) {
    let config = SimConfig {
        dt: 0.005,
        contact: ContactParams {
            cone,
            ..ContactParams::default()
        },
        ..SimConfig::default()
    };
    let (sm, mut sd, _) = g1_sim(10.0, config);
    let mut clarabel = ClarabelContactSolver::new(1e-10);
    let mut checked = 0;
    for i in 0..200 {
        step(&sm, &mut sd).unwrap();
        if i % 20 != 19 || sd.program.n == 0 {
            continue;
        }
        // The program of this step, solved by both.
        let prog = &sd.program;
        let mut f_ref = vec![0.0; prog.n];
        clarabel.solve(prog, &mut f_ref).unwrap();
        let (o_pgs, o_ref) = (prog.objective(&sd.lambda), prog.objective(&f_ref));
        let fmax = f_ref.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let diff = sd
            .lambda
            .iter()
            .zip(&f_ref)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("{cone:?} step {i}: rows {} objective pgs {o_pgs:.9} clarabel {o_ref:.9}, max force diff {diff:.2e} of {fmax:.1} N, sweeps {}", prog.n, sd.pgs_info.sweeps);
        assert!(prog.is_feasible(&sd.lambda, 1e-9));
        assert!(
            o_pgs - o_ref <= 1e-6 * o_ref.abs().max(1.0),
            "objective pgs {o_pgs} clarabel {o_ref}"
        );
        assert!(diff <= 1e-3 * fmax, "force difference {diff}");
        checked += 1;
    }
    assert!(checked >= 5);
}

#[test]
fn pgs_matches_clarabel_on_g1_elliptic() {
    check_cone(ConeKind::Elliptic);
}

#[test]
fn pgs_matches_clarabel_on_g1_pyramidal() {
    check_cone(ConeKind::Pyramidal);
}

#[test]
fn clarabel_stepping_tracks_pgs_stepping() {
    let mut z = Vec::new();
    for solver in [SolverKind::Pgs, SolverKind::Clarabel] {
        let config = SimConfig {
            dt: 0.005,
            solver,
            ..SimConfig::default()
        };
        let (sm, mut sd, _) = g1_sim(10.0, config);
        for _ in 0..200 {
            step(&sm, &mut sd).unwrap();
        }
        z.push(sd.q.clone());
    }
    let diff = (&z[0] - &z[1]).amax();
    eprintln!("1 s of standing: max |q_pgs - q_clarabel| = {diff:.2e}");
    assert!(diff < 1e-4, "{diff}");
}
