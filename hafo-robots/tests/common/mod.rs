//! Paths shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The crate's copy of the Pinocchio reference files.
pub fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file)
}

/// A URDF under `../../shared/robots/` (beside the clone), or `None` with a printed message when that folder
/// is absent (the URDF-based tests then skip; the built-in-based ones always run).
pub fn shared_urdf(relative: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/robots")
        .join(relative);
    if path.is_file() {
        Some(path)
    } else {
        println!(
            "SKIPPED: {} not found (../shared is absent); URDF-based check not run",
            path.display()
        );
        None
    }
}

pub const G1_URDF: &str = "g1/g1_29dof_rev_1_0.urdf";
pub const H1_2_URDF: &str = "h1_2/h1_2.urdf";

/// How many times more cases the mutation tests run: 10 when the environment variable `HAFO_LONG_TESTS` is set
/// (to anything but `0` or nothing), 1 otherwise (CI).
pub fn long_factor() -> u32 {
    match std::env::var("HAFO_LONG_TESTS") {
        Ok(v) if !v.is_empty() && v != "0" => 10,
        _ => 1,
    }
}
