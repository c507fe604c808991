//! hafo-dynamics (under construction)
