//! hafo-rewards (under construction)
