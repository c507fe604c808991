//! The shared, immutable part of a simulation: the model, its collision shapes, the environment, the
//! settings, the actuators and the buffer capacities every [`SimData`](super::SimData) is sized for.

use crate::ids::JointId;
use crate::model::{JointType, Model};
use crate::sim::actuator::PdControl;
use crate::sim::collision::{max_contacts, BodyShape, Environment, Shape};
use crate::sim::contact::ConeKind;
use crate::sim::error::SimBuildError;

use super::config::SimConfig;

/// One actuated velocity coordinate (every revolute or prismatic joint has one).
#[derive(Clone, Debug, PartialEq)]
pub struct Actuator {
    /// Joint name.
    pub name: String,
    /// The joint.
    pub joint: JointId,
    /// Index in q.
    pub idx_q: usize,
    /// Index in v.
    pub idx_v: usize,
}

/// Everything that is shared and immutable during stepping: model, shapes, environment, settings.
#[derive(Clone, Debug)]
pub struct SimModel {
    /// The rigid-body model.
    pub model: Model,
    /// Collision shapes on the robot's bodies.
    pub shapes: Vec<BodyShape>,
    /// The static environment.
    pub env: Environment,
    /// Settings.
    pub config: SimConfig,
    /// Actuators in model joint order.
    pub actuators: Vec<Actuator>,
    /// Default PD gains and targets copied into each new [`SimData`](super::SimData).
    pub default_pd: PdControl,
    /// Per body: its velocity coordinates and those of all its ancestors, leaf first.
    pub(crate) chains: Vec<Vec<usize>>,
    /// True when joint 1 is a free flyer.
    pub floating: bool,
    /// Most contacts the shapes can make with the environment.
    pub max_contacts: usize,
    /// Most constraint rows (contacts and joint limits).
    pub max_rows: usize,
    /// Most row sources (bodies with shapes, plus one per actuator for its limit).
    pub(crate) max_sources: usize,
    /// Most chain dofs summed over the sources.
    pub(crate) max_source_dofs: usize,
}

impl SimModel {
    /// A simulation of `model` in `env`; the model's primitive collision geometries become shapes with
    /// friction `mu` (meshes are skipped: add them with [`SimModel::with_shape`] as convex hulls).
    ///
    /// # Errors
    /// Invalid settings, environment or shapes.
    pub fn new(
        model: Model,
        env: Environment,
        config: SimConfig,
        mu: f64,
    ) -> Result<Self, SimBuildError> {
        config.validate()?;
        env.validate()?;
        let mut shapes = Vec::new();
        for g in &model.collisions {
            if g.body.0 == 0 {
                continue;
            }
            let shape = match &g.geometry {
                crate::geometry::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                crate::geometry::Geometry::Box { half_extents } => Shape::Box {
                    half_extents: *half_extents,
                },
                crate::geometry::Geometry::Capsule {
                    radius,
                    half_length,
                } => Shape::Capsule {
                    radius: *radius,
                    half_length: *half_length,
                },
                crate::geometry::Geometry::Cylinder {
                    radius,
                    half_length,
                } => Shape::Cylinder {
                    radius: *radius,
                    half_length: *half_length,
                },
                crate::geometry::Geometry::Mesh { .. } => continue,
            };
            shape.validate(&g.name)?;
            shapes.push(BodyShape {
                name: g.name.clone(),
                body: g.body,
                body_from_geom: g.body_from_geom,
                shape,
                friction: mu,
            });
        }
        // Actuators and dof chains.
        let mut actuators = Vec::new();
        for (j, joint) in model.joints().iter().enumerate().skip(1) {
            if matches!(
                joint.jtype,
                JointType::Revolute(_) | JointType::Prismatic(_)
            ) {
                actuators.push(Actuator {
                    name: joint.name.clone(),
                    joint: JointId(j),
                    idx_q: joint.idx_q,
                    idx_v: joint.idx_v,
                });
            }
        }
        let mut chains = vec![Vec::new(); model.njoints()];
        for (b, chain) in chains.iter_mut().enumerate().skip(1) {
            let joint = &model.joints()[b];
            let mut k = Some(joint.idx_v + joint.nv - 1);
            while let Some(i) = k {
                chain.push(i);
                k = model.dof_parent(i);
            }
        }
        let floating =
            model.njoints() > 1 && matches!(model.joints()[1].jtype, JointType::FreeFlyer);
        let n = actuators.len();
        let mut sm = Self {
            model,
            shapes: Vec::new(),
            env,
            config,
            actuators,
            default_pd: PdControl::zeros(n),
            chains,
            floating,
            max_contacts: 0,
            max_rows: 0,
            max_sources: 0,
            max_source_dofs: 0,
        };
        sm.shapes = shapes;
        sm.resize_capacity();
        Ok(sm)
    }

    fn resize_capacity(&mut self) {
        self.max_contacts = max_contacts(&self.shapes, &self.env);
        let per_contact = match self.config.contact.cone {
            ConeKind::Elliptic => 3,
            ConeKind::Pyramidal => 4,
        };
        self.max_rows = self.max_contacts * per_contact + self.actuators.len();
        // Row sources: each body with a shape, and each actuator's limit.
        let mut bodies: Vec<usize> = self.shapes.iter().map(|s| s.body.0).collect();
        bodies.sort_unstable();
        bodies.dedup();
        self.max_sources = bodies.len() + self.actuators.len();
        self.max_source_dofs = bodies.iter().map(|&b| self.chains[b].len()).sum::<usize>()
            + self
                .actuators
                .iter()
                .map(|a| self.chains[a.joint.0].len())
                .sum::<usize>();
    }

    /// Adds a collision shape on a body.
    ///
    /// # Errors
    /// An unknown body or a bad shape.
    pub fn with_shape(mut self, shape: BodyShape) -> Result<Self, SimBuildError> {
        if shape.body.0 == 0 || shape.body.0 >= self.model.njoints() {
            return Err(SimBuildError::BadBody(shape.body.0));
        }
        shape.shape.validate(&shape.name)?;
        self.shapes.push(shape);
        self.resize_capacity();
        Ok(self)
    }

    /// Keeps only the shapes for which `keep` is true.
    #[must_use]
    pub fn retain_shapes(mut self, keep: impl Fn(&BodyShape) -> bool) -> Self {
        self.shapes.retain(|s| keep(s));
        self.resize_capacity();
        self
    }

    /// Index of the actuator of a joint.
    #[must_use]
    pub fn actuator_index(&self, joint_name: &str) -> Option<usize> {
        self.actuators.iter().position(|a| a.name == joint_name)
    }

    /// Sets default PD gains of a joint's actuator.
    ///
    /// # Errors
    /// Unknown joint or non-finite/negative gains.
    pub fn set_gains(&mut self, joint_name: &str, kp: f64, kd: f64) -> Result<(), SimBuildError> {
        let i = self
            .actuator_index(joint_name)
            .ok_or_else(|| SimBuildError::UnknownName {
                what: "actuated joint",
                name: joint_name.to_string(),
            })?;
        if !(kp.is_finite() && kp >= 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "kp",
                value: kp,
            });
        }
        if !(kd.is_finite() && kd >= 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "kd",
                value: kd,
            });
        }
        self.default_pd.kp[i] = kp;
        self.default_pd.kd[i] = kd;
        Ok(())
    }

    /// Sets the default position target of a joint's actuator.
    ///
    /// # Errors
    /// Unknown joint or non-finite target.
    pub fn set_default_target(&mut self, joint_name: &str, q: f64) -> Result<(), SimBuildError> {
        let i = self
            .actuator_index(joint_name)
            .ok_or_else(|| SimBuildError::UnknownName {
                what: "actuated joint",
                name: joint_name.to_string(),
            })?;
        if !q.is_finite() {
            return Err(SimBuildError::BadSetting {
                what: "q_target",
                value: q,
            });
        }
        self.default_pd.q_target[i] = q;
        Ok(())
    }

    /// Name of the body that owns velocity coordinate `k` (for error messages).
    #[must_use]
    pub fn body_name_of_dof(&self, k: usize) -> &str {
        let j = self
            .model
            .joints()
            .iter()
            .position(|j| j.nv > 0 && k >= j.idx_v && k < j.idx_v + j.nv)
            .unwrap_or(0);
        &self.model.bodies()[j].name
    }

    /// Name of the body that owns configuration coordinate `k`.
    #[must_use]
    pub fn body_name_of_q(&self, k: usize) -> &str {
        let j = self
            .model
            .joints()
            .iter()
            .position(|j| j.nq > 0 && k >= j.idx_q && k < j.idx_q + j.nq)
            .unwrap_or(0);
        &self.model.bodies()[j].name
    }
}
