//! Trains two cooperating agents (one per force axis, both rewarded on the joint distance):
//! `cargo run --release -p hafo-ppo --example coop_point_mass [-- --iterations N --threads N --log-dir DIR]`.

mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run(true)
}
