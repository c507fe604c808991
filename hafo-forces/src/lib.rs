//! hafo-forces (under construction)
