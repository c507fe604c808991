//! Monitoring of a running [`HafoG1Env`] beyond its observations and metrics (`examples/soak.rs`).

use super::HafoG1Env;
use crate::error::HafoError;

/// What [`HafoG1Env::contact_extremes`] reports of one environment's last physics step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactExtremes {
    /// Contacts found.
    pub contacts: usize,
    /// Deepest penetration of a contact (m; 0 without contacts).
    pub max_penetration: f64,
    /// The body (index in the model's [`bodies`](hafo_dynamics::Model::bodies)) of the deepest contact.
    pub deepest_body: Option<usize>,
    /// Largest normal force of one contact (N; 0 without contacts).
    pub max_normal_force: f64,
}

impl HafoG1Env {
    /// The contacts of environment `i` at its last physics step (the last of the last policy step's
    /// substeps; after a reset, still those of the step before it): how many, the deepest penetration and the
    /// largest normal force of one contact.
    ///
    /// # Errors
    /// [`HafoError::BadEnvIndex`].
    pub fn contact_extremes(&self, i: usize) -> Result<ContactExtremes, HafoError> {
        let sd = &self.env(i)?.sd;
        // The largest value, NaN if there is one (f64::max would hide it).
        let largest = |m: f64, x: f64| if x.is_nan() || x > m { x } else { m };
        let deepest =
            sd.contacts
                .iter()
                .fold(None::<&hafo_dynamics::sim::Contact>, |m, c| match m {
                    Some(d) if !(c.depth.is_nan() || c.depth > d.depth) => Some(d),
                    _ => Some(c),
                });
        Ok(ContactExtremes {
            contacts: sd.contacts.len(),
            max_penetration: deepest.map_or(0.0, |c| c.depth),
            deepest_body: deepest.map(|c| c.body.0),
            max_normal_force: sd
                .contact_forces
                .iter()
                .map(|f| f.normal)
                .fold(0.0, largest),
        })
    }
}
