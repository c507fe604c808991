//! The G1's zero-action fall: MuJoCo on our exported MJCF falls when our simulator does, within 0.15 s, at
//! dt 0.005 and dt 0.002 (`docs/sim2sim.md`).
//!
//! Both sides run `hafo::stand`'s set-up (the one of `examples/g1_stand.rs`): pelvis at 0.8 m at rest in the
//! default pose, MuJoCo-comparison gains, torques clipped at the effort limits, the time of the first pelvis
//! height below 0.5 m. Our side steps it here; the MuJoCo side is `python/mujoco_fall.py` on the file
//! `hafo_robots::mjcf::to_mjcf` writes from the very same `SimModel`, and, when `../shared/robots` sits beside
//! the clone, on Unitree's own MJCF with the PD set-up taken from ours (its meshes are missing, so it collides
//! through its foot spheres and shoulder cylinders only; the fall happens before anything else touches).
//!
//! The Python side needs mujoco (`python/requirements.txt`); `.ci/run` installs it into a virtual environment
//! and points `HAFO_PYTHON` at its interpreter. Without `HAFO_PYTHON` the test still writes and checks the MJCF
//! files and our fall times, says loudly that MuJoCo was not run, and fails when `CI` is set.

use std::path::{Path, PathBuf};
use std::process::Command;

use hafo::robots::mjcf::{to_mjcf, MjcfOptions};
use hafo::stand::{initial_state, run, sim_model, StandSetup};

/// Largest allowed |MuJoCo − ours| (s).
const TOLERANCE_S: f64 = 0.15;

/// Runs `python/mujoco_fall.py` with `args` and returns its `fell_at_s`.
fn mujoco_fall_time(python: &str, args: &[&str]) -> f64 {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/mujoco_fall.py");
    let out = Command::new(python)
        .arg(&script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("could not run {python}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "mujoco_fall.py {args:?} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    let value = stdout
        .lines()
        .find_map(|l| l.strip_prefix("fell_at_s "))
        .unwrap_or_else(|| {
            panic!("no fell_at_s in the output of mujoco_fall.py {args:?}:\n{stdout}")
        });
    value.parse().unwrap_or_else(|_| {
        panic!("MuJoCo's G1 did not fall (fell_at_s {value}) for {args:?}:\n{stdout}\n{stderr}")
    })
}

/// Unitree's G1 MJCF beside the clone, if there.
fn unitree_mjcf() -> Option<PathBuf> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/robots/g1/g1_29dof_rev_1_0.xml");
    if path.is_file() {
        Some(path)
    } else {
        println!(
            "SKIPPED: {} not found (../shared is absent); MuJoCo on Unitree's MJCF not run",
            path.display()
        );
        None
    }
}

/// Exports the G1 set-up at `dt` into `dir` and returns (the file, our fall time).
fn ours(dt: f64, dir: &Path) -> (PathBuf, f64) {
    let spec = hafo::robots::g1_29dof();
    let setup = StandSetup {
        dt,
        ..StandSetup::default()
    };
    let sim = sim_model(&spec, &setup).unwrap();
    let xml = to_mjcf(
        &sim,
        &MjcfOptions::default().with_base_height(spec.default_base_height),
    )
    .unwrap();
    assert_eq!(xml.matches("<motor name=").count(), 29);
    assert!(xml.contains(&format!(r#"<option timestep="{dt}""#)));
    let file = dir.join(format!("g1_dt{dt}.xml"));
    std::fs::write(&file, xml).unwrap();
    let mut sd = initial_state(&spec, &sim);
    let report = run(&sim, &mut sd, 3.0, None).unwrap();
    let fell = report
        .fell_at_s
        .expect("our G1 falls under the comparison gains");
    (file, fell)
}

#[test]
fn g1_zero_action_fall_time_in_mujoco_matches_ours() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mujoco_fall_time");
    std::fs::create_dir_all(&dir).unwrap();
    let python = std::env::var("HAFO_PYTHON").ok();
    let unitree = unitree_mjcf();
    for dt in [0.005, 0.002] {
        let (file, our_fall) = ours(dt, &dir);
        println!("dt {dt}: ours fell_at_s {our_fall:.3}");
        // A standing robot falls in about a second (docs/contact.md: 1.10 s); guards the set-up itself.
        assert!((0.8..1.5).contains(&our_fall), "{our_fall}");
        let Some(python) = python.as_deref() else {
            continue;
        };
        let file_arg = file.to_str().unwrap();
        let theirs = mujoco_fall_time(python, &[file_arg]);
        println!("dt {dt}: MuJoCo on our MJCF fell_at_s {theirs:.3}");
        assert!(
            (theirs - our_fall).abs() <= TOLERANCE_S,
            "dt {dt}: MuJoCo falls at {theirs} s on our MJCF, we at {our_fall} s"
        );
        if let Some(unitree) = &unitree {
            let dt_text = dt.to_string();
            let args = [
                unitree.to_str().unwrap(),
                "--pd-from",
                file_arg,
                "--dt",
                &dt_text,
            ];
            let theirs = mujoco_fall_time(python, &args);
            println!("dt {dt}: MuJoCo on Unitree's MJCF fell_at_s {theirs:.3}");
            assert!(
                (theirs - our_fall).abs() <= TOLERANCE_S,
                "dt {dt}: MuJoCo falls at {theirs} s on Unitree's MJCF, we at {our_fall} s"
            );
        }
    }
    if python.is_none() {
        eprintln!(
            "!!! HAFO_PYTHON is not set: MuJoCo was NOT run (only the MJCF files were written and our fall \
             times checked). Set HAFO_PYTHON to a Python with `pip install -r python/requirements.txt`."
        );
        assert!(
            std::env::var("CI").is_err(),
            "CI must run the MuJoCo fall-time check: .ci/run sets HAFO_PYTHON"
        );
    }
}
