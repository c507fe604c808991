//! The contact solver's warm start ([`WarmStart`]): the only solver memory carried from one step to the
//! next, and its copy out of and back into a [`SimData`].

use super::data::SimData;

/// The contact solver's warm start: the previous step's contact impulses, keyed by contact identity. It is the
/// only solver memory carried between steps, so a checkpoint of `q`, `v`, `time`, the PD settings and this
/// resumes a simulation bit for bit ([`SimData::warm_start`], [`SimData::set_warm_start`]).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WarmStart {
    /// Contact keys.
    pub keys: Vec<u64>,
    /// Impulse components per contact (unused trailing entries are zero).
    pub values: Vec<[f64; 4]>,
}

impl SimData {
    /// A copy of the contact solver's warm start.
    #[must_use]
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            keys: self.warm_keys.clone(),
            values: self.warm_vals.clone(),
        }
    }

    /// Replaces the contact solver's warm start (e.g. from a checkpoint); entries beyond the shorter of the
    /// two vectors are dropped.
    pub fn set_warm_start(&mut self, w: &WarmStart) {
        let n = w.keys.len().min(w.values.len());
        self.warm_keys.clear();
        self.warm_keys.extend_from_slice(&w.keys[..n]);
        self.warm_vals.clear();
        self.warm_vals.extend_from_slice(&w.values[..n]);
    }
}
