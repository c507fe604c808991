//! hafo-ppo (under construction)
