//! `hafo`: the glue of hafo-rs. Re-exports the workspace crates.
pub use hafo_dynamics as dynamics;
pub use hafo_forces as forces;
pub use hafo_ik as ik;
pub use hafo_ppo as ppo;
pub use hafo_rewards as rewards;
pub use hafo_robots as robots;
