//! Batched stepping of independent environments in parallel (rayon), allocation-free per step.
//!
//! Each environment has its own [`SimData`]; the [`SimModel`]s are shared (one for all) or one per
//! environment (e.g. domain-randomised copies). Environments never interact, so the result is bitwise
//! the same for any thread count and schedule.

use std::sync::Arc;

use rayon::prelude::*;

use super::error::{SimBuildError, StepError};
use super::step::{step, SimData, SimModel};

/// Many environments stepped together.
#[derive(Debug)]
pub struct Batch {
    models: Vec<Arc<SimModel>>,
    /// Per-environment state and buffers.
    pub envs: Vec<SimData>,
    /// Per-environment error of the last [`Batch::step`] (None when it stepped fine).
    pub errors: Vec<Option<StepError>>,
    pool: rayon::ThreadPool,
}

impl Batch {
    /// `n` environments of one shared model, stepped on `threads` threads.
    ///
    /// # Errors
    /// [`SimBuildError::BadSetting`] for zero environments/threads or a thread-pool failure.
    pub fn new(model: Arc<SimModel>, n: usize, threads: usize) -> Result<Self, SimBuildError> {
        Self::with_models(vec![model; n], threads)
    }

    /// One environment per model.
    ///
    /// # Errors
    /// [`SimBuildError::BadSetting`] for an empty list, zero threads or a thread-pool failure.
    pub fn with_models(models: Vec<Arc<SimModel>>, threads: usize) -> Result<Self, SimBuildError> {
        if models.is_empty() {
            return Err(SimBuildError::BadSetting {
                what: "environment count",
                value: 0.0,
            });
        }
        if threads == 0 {
            return Err(SimBuildError::BadSetting {
                what: "threads",
                value: 0.0,
            });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|_| SimBuildError::BadSetting {
                what: "threads",
                value: threads as f64,
            })?;
        let envs: Vec<SimData> = models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let mut d = SimData::new(m);
                d.env_index = i;
                d
            })
            .collect();
        let errors = vec![None; envs.len()];
        Ok(Self {
            models,
            envs,
            errors,
            pool,
        })
    }

    /// Number of environments.
    #[must_use]
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// True when empty (never, by construction).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The model of environment `i`.
    #[must_use]
    pub fn model(&self, i: usize) -> &Arc<SimModel> {
        &self.models[i]
    }

    /// Steps every environment once; returns the number that failed (their errors are in `errors`).
    /// A failed environment keeps the state where the error was detected; reset it before stepping it
    /// again. Equivalent to `step_n(1)`.
    pub fn step(&mut self) -> usize {
        self.step_n(1)
    }

    /// Steps every environment `n` times inside one entry into the thread pool; an environment that
    /// fails stops there for the rest of the call. Returns the number of failed environments.
    ///
    /// Stepping itself never allocates. Entering the pool from outside pushes one job on rayon's
    /// injector queue, which allocates a new queue block once every 63 entries: `step_n` with a
    /// larger `n` makes that amortised cost vanish (the counting-allocator test uses it).
    pub fn step_n(&mut self, n: usize) -> usize {
        let models = &self.models;
        let envs = &mut self.envs;
        let errors = &mut self.errors;
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(errors.par_iter_mut())
                .enumerate()
                .for_each(|(i, (env, err))| {
                    *err = None;
                    for _ in 0..n {
                        if let Err(e) = step(&models[i], env) {
                            *err = Some(e.with_env(i));
                            break;
                        }
                    }
                });
        });
        self.errors.iter().filter(|e| e.is_some()).count()
    }
}
