//! Options of the export that a simulation set-up does not carry: MuJoCo's integrator, the free-flyer
//! root's height and the model name.

/// MuJoCo's integrator for the exported model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MjcfIntegrator {
    /// `Euler`: semi-implicit Euler (velocity first, then position with the new velocity) with joint damping
    /// integrated implicitly — the scheme of our step, whose PD damping is implicit too. The default.
    #[default]
    Euler,
    /// `implicitfast`: implicit in the velocity derivatives of passive and actuator forces (Coriolis terms
    /// left out). With `motor` actuators those derivatives are the joint damping alone, so it steps as Euler.
    ImplicitFast,
}

impl MjcfIntegrator {
    /// The attribute value MuJoCo reads.
    pub fn mjcf_name(self) -> &'static str {
        match self {
            MjcfIntegrator::Euler => "Euler",
            MjcfIntegrator::ImplicitFast => "implicitfast",
        }
    }
}

/// Options of [`to_mjcf`](super::to_mjcf) that a [`SimModel`](hafo_dynamics::sim::SimModel) does not carry.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfOptions {
    /// MuJoCo's integrator (default [`MjcfIntegrator::Euler`]).
    pub integrator: MjcfIntegrator,
    /// Height of a free-flyer root in the MJCF body placement and the `home` keyframe (m; default 0.8, the
    /// G1's standing height; use [`RobotSpec::default_base_height`](crate::RobotSpec) for another robot).
    pub base_height: f64,
    /// The `<mujoco model>` name (default: the model's name).
    pub model_name: Option<String>,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        Self {
            integrator: MjcfIntegrator::Euler,
            base_height: 0.8,
            model_name: None,
        }
    }
}

impl MjcfOptions {
    /// Sets the integrator.
    ///
    /// ```
    /// use hafo_robots::mjcf::{MjcfIntegrator, MjcfOptions};
    /// let o = MjcfOptions::default().with_integrator(MjcfIntegrator::ImplicitFast);
    /// assert_eq!(o.integrator.mjcf_name(), "implicitfast");
    /// ```
    #[must_use]
    pub fn with_integrator(mut self, integrator: MjcfIntegrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// Sets the free-flyer root's height.
    ///
    /// ```
    /// use hafo_robots::mjcf::MjcfOptions;
    /// let h1 = hafo_robots::h1_2();
    /// let o = MjcfOptions::default().with_base_height(h1.default_base_height);
    /// assert_eq!(o.base_height, h1.default_base_height);
    /// ```
    #[must_use]
    pub fn with_base_height(mut self, base_height: f64) -> Self {
        self.base_height = base_height;
        self
    }

    /// Sets the model name.
    ///
    /// ```
    /// use hafo_robots::mjcf::MjcfOptions;
    /// let o = MjcfOptions::default().with_model_name("g1");
    /// assert_eq!(o.model_name.as_deref(), Some("g1"));
    /// ```
    #[must_use]
    pub fn with_model_name(mut self, name: impl Into<String>) -> Self {
        self.model_name = Some(name.into());
        self
    }
}
