//! hafo-ik (under construction)
