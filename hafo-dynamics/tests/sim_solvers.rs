//! The fast solver (active-set step, then PGS sweeps) and the PGS sweeps alone against the reference
//! (Clarabel) on the G1's contact programs, and the simulation-level agreement of the two.

mod sim_support;

use hafo_dynamics::sim::clarabel_solver::ClarabelContactSolver;
use hafo_dynamics::sim::contact::solve_pgs;
use hafo_dynamics::sim::{step, ConeKind, SimConfig, SolverKind};
use sim_support::g1_sim;

fn check_cone(cone: ConeKind) {
    let config = sim_support::config_with(0.005, cone);
    let (sm, mut sd, _) = g1_sim(10.0, config);
    let mut clarabel = ClarabelContactSolver::new(1e-10);
    let mut checked = 0;
    let mut exact = 0;
    let mut previous = Vec::new();
    for i in 0..200 {
        previous.clone_from(&sd.lambda);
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
        eprintln!("{cone:?} step {i}: rows {} objective fast {o_pgs:.9} clarabel {o_ref:.9}, max force diff {diff:.2e} of {fmax:.1} N, exact active set {}, sweeps {}", prog.n, sd.pgs_info.active_set, sd.pgs_info.sweeps);
        assert!(prog.is_feasible(&sd.lambda, 1e-9));
        assert!(
            o_pgs - o_ref <= 1e-6 * o_ref.abs().max(1.0),
            "objective fast {o_pgs} clarabel {o_ref}"
        );
        assert!(diff <= 1e-3 * fmax, "force difference {diff}");
        exact += usize::from(sd.pgs_info.active_set);
        // The sweeps alone (no active-set step), warm-started from the previous step's forces as the
        // step did before the active-set step existed: the same tolerances.
        let mut f_pgs = if previous.len() == prog.n {
            previous.clone()
        } else {
            vec![0.0; prog.n]
        };
        let info = solve_pgs(prog, &mut f_pgs, &sm.config.pgs);
        let o_sweeps = prog.objective(&f_pgs);
        let diff_sweeps = f_pgs
            .iter()
            .zip(&f_ref)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("    PGS sweeps only: objective {o_sweeps:.9}, max force diff {diff_sweeps:.2e}, sweeps {}", info.sweeps);
        assert!(prog.is_feasible(&f_pgs, 1e-9));
        assert!(o_sweeps - o_ref <= 1e-6 * o_ref.abs().max(1.0));
        assert!(
            diff_sweeps <= 1e-3 * fmax,
            "PGS force difference {diff_sweeps}"
        );
        checked += 1;
    }
    assert!(checked >= 5);
    // Standing, the contacts stick: the active-set step solves most programs exactly.
    assert!(exact >= checked / 2, "exact {exact} of {checked}");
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
