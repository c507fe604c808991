//! Trains one agent to drive a point mass to random targets:
//! `cargo run --release -p hafo-ppo --example point_mass [-- --iterations N --threads N --log-dir DIR]`.

mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::run(false)
}
