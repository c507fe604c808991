//! hafo-robots (under construction)
