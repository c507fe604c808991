//! `hafo`: the glue of hafo-rs. Re-exports the workspace crates and provides the HAFO G1 training
//! environment ([`env::HafoG1Env`], a [`hafo_ppo::VecEnv`] with exact checkpoint/resume of its state) and the
//! paper's simulation evaluation protocols ([`eval`]: Table 1 hand loads, Table 2 suspension, Figure 4
//! thrusts) for exported policies, the arm-motion library of the upper-body reference ([`motion`]: retargeted
//! motion files, resampled, feasibility-filtered, sampled per episode), and the robot standing under PD from its default pose ([`stand`]: the MuJoCo
//! comparison set-up), and the training variants of the paper's baselines ([`variant`]). [`report`] renders the protocols' results the way the paper shows them (markdown tables
//! beside the paper's numbers, PNG figures drawn with [`plot`]).

#![warn(missing_docs)]

pub use hafo_dynamics as dynamics;
pub use hafo_forces as forces;
pub use hafo_ik as ik;
pub use hafo_ppo as ppo;
pub use hafo_rewards as rewards;
pub use hafo_robots as robots;

pub mod deploy;
pub mod env;
pub mod error;
pub mod eval;
pub mod motion;
pub mod plot;
pub mod presets;
pub mod report;
pub mod stand;
pub mod variant;

pub use env::{HafoEnvConfig, HafoG1Env};
pub use error::HafoError;
