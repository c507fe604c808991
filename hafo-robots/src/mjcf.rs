//! MuJoCo MJCF export of a simulation set-up: the robot as our simulator steps it, written so that MuJoCo
//! steps the same physical system.
//!
//! [`to_mjcf`] writes a [`SimModel`] (a built model, the collision shapes the simulator uses, the static
//! environment, the step settings and the default PD set-up) as one self-contained MJCF document:
//!
//! * `<option>`: the time step, the integrator of [`MjcfOptions`] (Euler by default), the friction cone and
//!   `impratio` of the simulator's contact parameters, gravity;
//! * `<default>`: every geom gets the contact `solref`/`solimp` of the simulator and `condim` 3 (sliding
//!   friction only, as our contact model); every robot geom has `contype` 1 / `conaffinity` 0 and the
//!   environment `contype` 0 / `conaffinity` 1, so the robot collides with the environment only (our simulator
//!   has no self-collision); joint limits get the same `solreflimit`/`solimplimit` (our limits use the contact
//!   parameters);
//! * the body tree of the model, one `<body>` per moving body (fixed links are merged, as in the model),
//!   placed by its joint placement, with the merged inertia as `<inertial pos mass fullinertia>`, its joint
//!   (`freejoint` for a free-flyer root, `hinge` for revolute and continuous, `slide` for prismatic) with axis,
//!   `range` + `limited`, `armature`, `damping` and `frictionloss` when non-zero, its collision shapes
//!   (sphere, box, capsule, cylinder; a convex hull as an inline `<mesh vertex>`) with their friction, and a
//!   `<site>` at every merged link's frame (e.g. `left_rubber_hand`);
//! * the environment's planes (`plane` geoms) and static boxes;
//! * one `motor` actuator per actuated joint, named after the joint, `gear` 1, `ctrlrange` = ± the model's
//!   effort limit, so that a harness computes the PD law itself;
//! * the default PD set-up as `<custom>` numerics `hafo_kp`, `hafo_kd`, `hafo_q_target` (one entry per
//!   actuator, in actuator order) and a `home` keyframe (root at `(0, 0, base_height)`, upright, joints at
//!   their PD targets).
//!
//! Left out: visual geometry and meshes (none are in the repository), sensors, joint velocity limits
//! (MuJoCo has none), collision meshes the simulator skips, and the PD law itself (MuJoCo's own `position`
//! actuators clip and integrate differently; `python/mujoco_fall.py` applies our law step by step). The
//! model's Coulomb joint friction is written as `frictionloss`, but our step does not model it: it is zero
//! for both built-in robots.
//!
//! ```
//! use hafo_dynamics::sim::{shapes::g1_extra_shapes, Environment, SimConfig, SimModel};
//! use hafo_robots::mjcf::{to_mjcf, MjcfOptions};
//!
//! let g1 = hafo_robots::g1_29dof();
//! let mut sim = SimModel::new(g1.model.clone(), Environment::flat_ground(1.0), SimConfig::default(), 1.0)
//!     .unwrap();
//! for s in g1_extra_shapes(&sim.model, 1.0) {
//!     sim = sim.with_shape(s).unwrap();
//! }
//! let xml = to_mjcf(&sim, &MjcfOptions::default()).unwrap();
//! assert!(xml.contains(r#"<option timestep="0.005" integrator="Euler""#));
//! assert_eq!(xml.matches("<motor name=").count(), 29);
//! ```

use std::collections::HashSet;
use std::fmt::Write as _;

use hafo_dynamics::sim::{BodyShape, ConeKind, ContactParams, Shape, SimModel};
use hafo_dynamics::{FrameKind, JointKind, Model, SE3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::error::RobotError;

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

/// Options of [`to_mjcf`] that a [`SimModel`] does not carry.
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

/// The error for an element that cannot be written.
fn unwritable(what: impl Into<String>, reason: impl Into<String>) -> RobotError {
    RobotError::Mjcf {
        what: what.into(),
        reason: reason.into(),
    }
}

/// A finite number as MuJoCo reads it: the shortest decimal that parses back to the same `f64`.
fn num(what: &str, x: f64) -> Result<String, RobotError> {
    if !x.is_finite() {
        return Err(unwritable(what, format!("{x} is not finite")));
    }
    // `-0` reads fine but is noise in a file.
    Ok(if x == 0.0 { "0".into() } else { format!("{x}") })
}

/// Numbers separated by spaces.
fn nums(what: &str, xs: &[f64]) -> Result<String, RobotError> {
    let parts: Result<Vec<String>, RobotError> = xs.iter().map(|&x| num(what, x)).collect();
    Ok(parts?.join(" "))
}

/// A rotation as MuJoCo's `quat` (w x y z, w ≥ 0), or `None` for the exact identity.
fn quat(what: &str, r: &Matrix3<f64>) -> Result<Option<String>, RobotError> {
    if *r == Matrix3::identity() {
        return Ok(None);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    Ok(Some(nums(what, &[s * q.w, s * q.i, s * q.j, s * q.k])?))
}

/// `pos` and `quat` attributes of a placement (zeros and the identity left out).
fn placement_attrs(what: &str, x: &SE3) -> Result<String, RobotError> {
    let mut out = String::new();
    if x.translation != Vector3::zeros() {
        let _ = write!(out, r#" pos="{}""#, nums(what, x.translation.as_slice())?);
    }
    if let Some(q) = quat(what, &x.rotation)? {
        let _ = write!(out, r#" quat="{q}""#);
    }
    Ok(out)
}

/// Escapes a name for an attribute value.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Appends one line at an indentation depth.
fn line(out: &mut String, depth: usize, text: &str) {
    for _ in 0..depth {
        out.push_str("  ");
    }
    out.push_str(text);
    out.push('\n');
}

/// `solref` and `solimp` values of the contact parameters.
fn solver_params(c: &ContactParams) -> Result<(String, String), RobotError> {
    let s = &c.solimp;
    Ok((
        nums("solref", &[c.solref.timeconst, c.solref.dampratio])?,
        nums("solimp", &[s.dmin, s.dmax, s.width, s.midpoint, s.power])?,
    ))
}

/// Every moving body's children (joint indices, model order).
fn children(model: &Model) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); model.njoints()];
    for (j, joint) in model.joints().iter().enumerate().skip(1) {
        out[joint.parent.0].push(j);
    }
    out
}

/// The bodies in MJCF document order (depth first, children in model order): MuJoCo's qpos and dof order.
fn document_order(kids: &[Vec<usize>]) -> Vec<usize> {
    let mut order = Vec::new();
    let mut stack: Vec<usize> = kids[0].iter().rev().copied().collect();
    while let Some(b) = stack.pop() {
        order.push(b);
        stack.extend(kids[b].iter().rev());
    }
    order
}

/// One collision shape as a `<geom>` (a convex hull also adds its `<mesh>` to `assets`).
fn geom(shape: &BodyShape, assets: &mut Vec<String>) -> Result<String, RobotError> {
    let what = format!("shape `{}`", shape.name);
    let (kind, size) = match &shape.shape {
        Shape::Sphere { radius } => ("sphere", nums(&what, &[*radius])?),
        Shape::Box { half_extents } => ("box", nums(&what, half_extents.as_slice())?),
        Shape::Capsule {
            radius,
            half_length,
        } => ("capsule", nums(&what, &[*radius, *half_length])?),
        Shape::Cylinder {
            radius,
            half_length,
        } => ("cylinder", nums(&what, &[*radius, *half_length])?),
        Shape::ConvexHull { vertices } => {
            let coords: Vec<f64> = vertices
                .iter()
                .flat_map(|p| p.coords.iter().copied())
                .collect();
            let mesh = format!("{}_hull", shape.name);
            assets.push(format!(
                r#"<mesh name="{}" vertex="{}"/>"#,
                esc(&mesh),
                nums(&what, &coords)?
            ));
            ("mesh", esc(&mesh))
        }
    };
    let size_attr = if kind == "mesh" {
        format!(r#"mesh="{size}""#)
    } else {
        format!(r#"size="{size}""#)
    };
    Ok(format!(
        r#"<geom name="{}" type="{kind}" {size_attr}{} friction="{} 0 0"/>"#,
        esc(&shape.name),
        placement_attrs(&what, &shape.body_from_geom)?,
        num(&what, shape.friction)?,
    ))
}

/// Everything [`write_body`] needs besides the body.
struct Tree<'a> {
    sim: &'a SimModel,
    kids: Vec<Vec<usize>>,
    options: &'a MjcfOptions,
    assets: Vec<String>,
}

/// Writes body `b` (its inertia, joint, geoms, sites and children) at `depth`.
fn write_body(
    t: &mut Tree<'_>,
    b: usize,
    depth: usize,
    out: &mut String,
) -> Result<(), RobotError> {
    let sim = t.sim;
    let model = &sim.model;
    let joint = &model.joints()[b];
    let body = &model.bodies()[b];
    let what = format!("body `{}`", body.name);
    // Placement: a free-flyer root starts at (0, 0, base_height); MuJoCo's free joint moves the body itself.
    let mut placement = joint.placement;
    if matches!(joint.kind, JointKind::FreeFlyer) {
        if joint.parent.0 != 0 || placement != SE3::identity() {
            return Err(unwritable(
                format!("free-flyer joint `{}`", joint.name),
                "MuJoCo's free joint needs a top-level body with an identity placement",
            ));
        }
        placement.translation.z = t.options.base_height;
    }
    line(
        out,
        depth,
        &format!(
            r#"<body name="{}"{}>"#,
            esc(&body.name),
            placement_attrs(&what, &placement)?
        ),
    );
    let inner = depth + 1;
    // Inertia: mass at the centre of mass, full rotational inertia about it (MuJoCo's order xx yy zz xy xz yz).
    let inertia = &body.inertia;
    if inertia.mass > 0.0 {
        let i = &inertia.rotational_inertia_at_com;
        line(
            out,
            inner,
            &format!(
                r#"<inertial pos="{}" mass="{}" fullinertia="{}"/>"#,
                nums(&what, inertia.com.as_slice())?,
                num(&what, inertia.mass)?,
                nums(
                    &what,
                    &[
                        i[(0, 0)],
                        i[(1, 1)],
                        i[(2, 2)],
                        i[(0, 1)],
                        i[(0, 2)],
                        i[(1, 2)]
                    ]
                )?
            ),
        );
    }
    // Joint: axis, limits and passive dynamics.
    let jwhat = format!("joint `{}`", joint.name);
    let (kind, axis) = match &joint.kind {
        JointKind::FreeFlyer => ("free", None),
        JointKind::Revolute { axis } | JointKind::Continuous { axis } => ("hinge", Some(axis)),
        JointKind::Prismatic { axis } => ("slide", Some(axis)),
    };
    match axis {
        None => line(
            out,
            inner,
            &format!(r#"<freejoint name="{}"/>"#, esc(&joint.name)),
        ),
        Some(axis) => {
            let mut attrs = format!(
                r#"<joint name="{}" type="{kind}" axis="{}""#,
                esc(&joint.name),
                nums(&jwhat, axis.as_slice())?
            );
            let (lo, hi) = (joint.limits.lower, joint.limits.upper);
            if sim.config.joint_limits && lo.is_finite() && hi.is_finite() {
                let _ = write!(
                    attrs,
                    r#" limited="true" range="{}""#,
                    nums(&jwhat, &[lo, hi])?
                );
            } else {
                attrs.push_str(r#" limited="false""#);
            }
            let d = &joint.dynamics;
            for (name, value) in [
                ("armature", d.armature),
                ("damping", d.damping),
                ("frictionloss", d.friction),
            ] {
                if value != 0.0 {
                    let _ = write!(attrs, r#" {name}="{}""#, num(&jwhat, value)?);
                }
            }
            attrs.push_str("/>");
            line(out, inner, &attrs);
        }
    }
    // Collision shapes on this body, in the simulator's order.
    for shape in sim.shapes.iter().filter(|s| s.body.0 == b) {
        line(out, inner, &geom(shape, &mut t.assets)?);
    }
    // Sites at the frames of the links merged into this body.
    for frame in model.frames() {
        if frame.body.0 == b && frame.kind == FrameKind::Body && frame.name != body.name {
            line(
                out,
                inner,
                &format!(
                    r#"<site name="{}"{}/>"#,
                    esc(&frame.name),
                    placement_attrs(&format!("frame `{}`", frame.name), &frame.placement)?
                ),
            );
        }
    }
    // Children.
    let kids = t.kids[b].clone();
    for c in kids {
        write_body(t, c, inner, out)?;
    }
    line(out, depth, "</body>");
    Ok(())
}

/// Rejects a name used twice among the elements of one MuJoCo type (MuJoCo refuses such a file).
fn check_unique<'a>(what: &str, names: impl Iterator<Item = &'a str>) -> Result<(), RobotError> {
    let mut seen = HashSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(unwritable(
                format!("{what} `{n}`"),
                "the name is used twice",
            ));
        }
    }
    Ok(())
}

/// Writes the simulation set-up `sim` as a MuJoCo MJCF document (see the module docs for what it holds).
///
/// # Errors
/// [`RobotError::Mjcf`] naming the element when a value is not finite (e.g. `base_height`), a name repeats
/// among geoms or sites, or a free-flyer joint is not a top-level joint with an identity placement.
pub fn to_mjcf(sim: &SimModel, options: &MjcfOptions) -> Result<String, RobotError> {
    let model = &sim.model;
    num("option base_height", options.base_height)?;
    check_unique(
        "body",
        model.bodies().iter().skip(1).map(|b| b.name.as_str()),
    )?;
    check_unique("geom", sim.shapes.iter().map(|s| s.name.as_str()))?;
    check_unique(
        "site",
        model
            .frames()
            .iter()
            .filter(|f| f.kind == FrameKind::Body && f.body.0 != 0)
            .filter(|f| f.name != model.bodies()[f.body.0].name)
            .map(|f| f.name.as_str()),
    )?;
    let cfg = &sim.config;
    let (solref, solimp) = solver_params(&cfg.contact)?;
    let name = options.model_name.as_deref().unwrap_or(&model.name);
    let mut out = String::new();
    line(&mut out, 0, &format!(r#"<mujoco model="{}">"#, esc(name)));
    line(
        &mut out,
        1,
        "<!-- Written by hafo-robots (mjcf::to_mjcf) from a hafo-dynamics simulation set-up. The PD law is \
         not in the file: motors take torques; hafo_kp / hafo_kd / hafo_q_target give the default PD set-up \
         per actuator (python/mujoco_fall.py applies it). -->",
    );
    // Compiler and physics options.
    line(
        &mut out,
        1,
        r#"<compiler angle="radian" inertiafromgeom="false" autolimits="false"/>"#,
    );
    let cone = match cfg.contact.cone {
        ConeKind::Elliptic => "elliptic",
        ConeKind::Pyramidal => "pyramidal",
    };
    line(
        &mut out,
        1,
        &format!(
            r#"<option timestep="{}" integrator="{}" cone="{cone}" impratio="{}" gravity="{}"/>"#,
            num("option timestep", cfg.dt)?,
            options.integrator.mjcf_name(),
            num("option impratio", cfg.contact.impratio)?,
            nums("option gravity", model.gravity.as_slice())?,
        ),
    );
    // Defaults: our contact and limit parameters; robot geoms collide with the environment only.
    line(&mut out, 1, "<default>");
    line(
        &mut out,
        2,
        &format!(r#"<joint solreflimit="{solref}" solimplimit="{solimp}"/>"#),
    );
    line(
        &mut out,
        2,
        &format!(
            r#"<geom contype="1" conaffinity="0" condim="3" margin="0" solref="{solref}" solimp="{solimp}"/>"#
        ),
    );
    line(&mut out, 2, r#"<motor gear="1"/>"#);
    line(&mut out, 1, "</default>");
    // World: the environment, then the robot's body tree.
    let mut tree = Tree {
        sim,
        kids: children(model),
        options,
        assets: Vec::new(),
    };
    let mut world = String::new();
    for (i, p) in sim.env.planes.iter().enumerate() {
        let what = format!("plane {i}");
        let n = p.normal.normalize();
        let rot = Rotation3::rotation_between(&Vector3::z(), &n).unwrap_or_else(|| {
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let x = SE3::new(*rot.matrix(), n * p.offset);
        let plane_name = if i == 0 {
            "floor".to_string()
        } else {
            format!("plane_{i}")
        };
        line(
            &mut world,
            2,
            &format!(
                r#"<geom name="{plane_name}" type="plane" size="0 0 1"{} contype="0" conaffinity="1" friction="{} 0 0"/>"#,
                placement_attrs(&what, &x)?,
                num(&what, p.friction)?
            ),
        );
    }
    for (i, b) in sim.env.boxes.iter().enumerate() {
        let what = format!("static box {i}");
        line(
            &mut world,
            2,
            &format!(
                r#"<geom name="box_{i}" type="box" size="{}"{} contype="0" conaffinity="1" friction="{} 0 0"/>"#,
                nums(&what, b.half_extents.as_slice())?,
                placement_attrs(&what, &b.world_from_box)?,
                num(&what, b.friction)?
            ),
        );
    }
    let roots = tree.kids[0].clone();
    for b in roots {
        write_body(&mut tree, b, 2, &mut world)?;
    }
    if !tree.assets.is_empty() {
        line(&mut out, 1, "<asset>");
        for a in &tree.assets {
            line(&mut out, 2, a);
        }
        line(&mut out, 1, "</asset>");
    }
    line(&mut out, 1, "<worldbody>");
    out.push_str(&world);
    line(&mut out, 1, "</worldbody>");
    // Actuators: one torque motor per actuated joint, clipped at the effort limit.
    let effort = model.effort_limit();
    line(&mut out, 1, "<actuator>");
    for a in &sim.actuators {
        let e = effort[a.idx_v];
        let range = if e.is_finite() {
            format!(
                r#" ctrllimited="true" ctrlrange="{}""#,
                nums(&format!("actuator `{}`", a.name), &[-e, e])?
            )
        } else {
            r#" ctrllimited="false""#.to_string()
        };
        line(
            &mut out,
            2,
            &format!(r#"<motor name="{0}" joint="{0}"{range}/>"#, esc(&a.name)),
        );
    }
    line(&mut out, 1, "</actuator>");
    // The default PD set-up, per actuator.
    let pd = &sim.default_pd;
    line(&mut out, 1, "<custom>");
    for (key, values) in [
        ("hafo_kp", &pd.kp),
        ("hafo_kd", &pd.kd),
        ("hafo_q_target", &pd.q_target),
    ] {
        if !values.is_empty() {
            line(
                &mut out,
                2,
                &format!(
                    r#"<numeric name="{key}" data="{}"/>"#,
                    nums(&format!("custom {key}"), values)?
                ),
            );
        }
    }
    line(&mut out, 1, "</custom>");
    // The home keyframe, in MuJoCo's qpos order (document order of the bodies).
    let mut qpos = Vec::with_capacity(model.nq);
    for b in document_order(&tree.kids) {
        let joint = &model.joints()[b];
        match joint.kind {
            JointKind::FreeFlyer => {
                qpos.extend_from_slice(&[0.0, 0.0, options.base_height, 1.0, 0.0, 0.0, 0.0])
            }
            _ => qpos.push(
                sim.actuators
                    .iter()
                    .position(|a| a.joint.0 == b)
                    .map_or(0.0, |a| pd.q_target[a]),
            ),
        }
    }
    line(&mut out, 1, "<keyframe>");
    line(
        &mut out,
        2,
        &format!(
            r#"<key name="home" qpos="{}"/>"#,
            nums("keyframe home", &qpos)?
        ),
    );
    line(&mut out, 1, "</keyframe>");
    line(&mut out, 0, "</mujoco>");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hafo_dynamics::sim::{shapes::g1_extra_shapes, Environment, SimConfig};

    /// The G1 as our examples simulate it: foot spheres, shoulder cylinders and our primitive shapes.
    fn g1_sim() -> SimModel {
        let g1 = crate::g1_29dof();
        let mut sim = SimModel::new(
            g1.model.clone(),
            Environment::flat_ground(1.0),
            SimConfig::default(),
            1.0,
        )
        .unwrap();
        for s in g1_extra_shapes(&sim.model, 1.0) {
            sim = sim.with_shape(s).unwrap();
        }
        for j in &g1.joints {
            let g = j.comparison_gains;
            sim.set_gains(&j.name, g.kp, g.kd).unwrap();
            sim.set_default_target(&j.name, j.default_position).unwrap();
        }
        sim
    }

    /// One element of a parsed document: its tag, attributes and children.
    #[derive(Debug)]
    struct Element {
        tag: String,
        attrs: Vec<(String, String)>,
        children: Vec<Element>,
    }

    impl Element {
        fn attr(&self, name: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.as_str())
        }

        fn numbers(&self, name: &str) -> Vec<f64> {
            self.attr(name)
                .map(|v| v.split_whitespace().map(|x| x.parse().unwrap()).collect())
                .unwrap_or_default()
        }

        fn all<'a>(&'a self, tag: &str, out: &mut Vec<&'a Element>) {
            if self.tag == tag {
                out.push(self);
            }
            for c in &self.children {
                c.all(tag, out);
            }
        }

        fn child(&self, tag: &str) -> Option<&Element> {
            self.children.iter().find(|c| c.tag == tag)
        }
    }

    /// A tiny XML reader for the exporter's own output (elements, double-quoted attributes, comments):
    /// panics on anything malformed, such as an unclosed or mismatched tag.
    fn parse(xml: &str) -> Element {
        let mut stack = vec![Element {
            tag: "#document".into(),
            attrs: vec![],
            children: vec![],
        }];
        let mut rest = xml;
        while let Some(start) = rest.find('<') {
            assert!(
                rest[..start].trim().is_empty(),
                "text outside tags: {}",
                &rest[..start]
            );
            rest = &rest[start..];
            if let Some(r) = rest.strip_prefix("<!--") {
                let end = r.find("-->").expect("unterminated comment");
                rest = &r[end + 3..];
                continue;
            }
            let end = rest.find('>').expect("unterminated tag");
            let tag = &rest[1..end];
            rest = &rest[end + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let done = stack.pop().unwrap();
                assert_eq!(done.tag, name, "mismatched closing tag");
                stack.last_mut().unwrap().children.push(done);
                continue;
            }
            let self_closing = tag.ends_with('/');
            let tag = tag.trim_end_matches('/');
            let (name, mut attrs_text) = tag.split_once(' ').unwrap_or((tag, ""));
            let mut attrs = Vec::new();
            loop {
                attrs_text = attrs_text.trim_start();
                if attrs_text.is_empty() {
                    break;
                }
                let (key, after) = attrs_text
                    .split_once("=\"")
                    .expect("attribute without value");
                let (value, after) = after.split_once('"').expect("unterminated attribute");
                assert!(
                    !attrs.iter().any(|(k, _)| k == key),
                    "repeated attribute {key}"
                );
                attrs.push((key.trim().to_string(), value.to_string()));
                attrs_text = after;
            }
            let e = Element {
                tag: name.to_string(),
                attrs,
                children: vec![],
            };
            if self_closing {
                stack.last_mut().unwrap().children.push(e);
            } else {
                stack.push(e);
            }
        }
        assert!(rest.trim().is_empty());
        assert_eq!(stack.len(), 1, "unclosed elements");
        let mut doc = stack.pop().unwrap();
        assert_eq!(doc.children.len(), 1, "one root element");
        doc.children.pop().unwrap()
    }

    fn quat_matrix(q: &[f64]) -> Matrix3<f64> {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        *q.to_rotation_matrix().matrix()
    }

    #[test]
    fn g1_export_parses_back_with_every_body_joint_and_shape_once() {
        let sim = g1_sim();
        let xml = to_mjcf(&sim, &MjcfOptions::default()).unwrap();
        let root = parse(&xml);
        assert_eq!(root.tag, "mujoco");
        assert_eq!(root.attr("model"), Some("g1_29dof_rev_1_0"));
        let mut bodies = vec![];
        root.all("body", &mut bodies);
        let model = &sim.model;
        assert_eq!(bodies.len(), model.njoints() - 1);
        for b in model.bodies().iter().skip(1) {
            let n = bodies
                .iter()
                .filter(|e| e.attr("name") == Some(&b.name))
                .count();
            assert_eq!(n, 1, "body {}", b.name);
        }
        let mut joints = vec![];
        root.all("joint", &mut joints);
        let mut free = vec![];
        root.all("freejoint", &mut free);
        assert_eq!(free.len(), 1);
        assert_eq!(free[0].attr("name"), Some("root_joint"));
        // The <default> joint plus one per hinge.
        assert_eq!(joints.len(), 1 + 29);
        for name in model.joint_names().skip(1) {
            let n = joints
                .iter()
                .filter(|e| e.attr("name") == Some(name))
                .count();
            assert_eq!(n, 1, "joint {name}");
        }
        let mut geoms = vec![];
        root.all("geom", &mut geoms);
        // The default geom, the floor and every simulator shape.
        assert_eq!(geoms.len(), 2 + sim.shapes.len());
        for s in &sim.shapes {
            assert_eq!(
                geoms
                    .iter()
                    .filter(|g| g.attr("name") == Some(&s.name))
                    .count(),
                1,
                "{}",
                s.name
            );
        }
        let mut motors = vec![];
        root.all("motor", &mut motors);
        assert_eq!(motors.len(), 1 + 29);
        let mut sites = vec![];
        root.all("site", &mut sites);
        assert!(sites
            .iter()
            .any(|s| s.attr("name") == Some("left_rubber_hand")));
    }

    #[test]
    fn g1_export_keeps_masses_inertias_placements_limits_and_efforts() {
        let sim = g1_sim();
        let model = &sim.model;
        let root = parse(&to_mjcf(&sim, &MjcfOptions::default()).unwrap());
        let mut bodies = vec![];
        root.all("body", &mut bodies);
        // Masses sum to the model's total mass (every link merged into its body).
        let total: f64 = bodies
            .iter()
            .map(|b| b.child("inertial").unwrap().numbers("mass")[0])
            .sum();
        assert!((total - model.total_mass()).abs() < 1e-12, "{total}");
        assert!((total - 33.34114202).abs() < 1e-9);
        for (j, joint) in model.joints().iter().enumerate().skip(1) {
            let body = &model.bodies()[j];
            let e = bodies
                .iter()
                .find(|e| e.attr("name") == Some(&body.name))
                .unwrap();
            // Placement in the parent body (the free-flyer root at the base height).
            let pos = e.numbers("pos");
            let pos = if pos.is_empty() { vec![0.0; 3] } else { pos };
            let mut expected = joint.placement.translation;
            if j == 1 {
                expected.z = 0.8;
            }
            assert_eq!(Vector3::from_column_slice(&pos), expected, "{}", body.name);
            let q = e.numbers("quat");
            let r = if q.is_empty() {
                Matrix3::identity()
            } else {
                quat_matrix(&q)
            };
            assert!(
                (r - joint.placement.rotation).abs().max() < 1e-15,
                "{}",
                body.name
            );
            // Inertia, exactly as the model's.
            let inertial = e.child("inertial").unwrap();
            assert_eq!(inertial.numbers("mass")[0], body.inertia.mass);
            assert_eq!(inertial.numbers("pos"), body.inertia.com.as_slice());
            let i = &body.inertia.rotational_inertia_at_com;
            assert_eq!(
                inertial.numbers("fullinertia"),
                vec![
                    i[(0, 0)],
                    i[(1, 1)],
                    i[(2, 2)],
                    i[(0, 1)],
                    i[(0, 2)],
                    i[(1, 2)]
                ]
            );
            if j == 1 {
                continue;
            }
            // Joint axis and limits.
            let je = e.child("joint").unwrap();
            assert_eq!(je.attr("name"), Some(joint.name.as_str()));
            assert_eq!(je.attr("limited"), Some("true"));
            assert_eq!(
                je.numbers("range"),
                vec![joint.limits.lower, joint.limits.upper]
            );
            let JointKind::Revolute { axis } = &joint.kind else {
                panic!("G1 joints are revolute");
            };
            assert_eq!(je.numbers("axis"), axis.as_slice());
            assert_eq!(je.attr("armature"), None, "no armature in the built-in G1");
        }
        // Motors: gear 1 by default, ctrlrange = effort limit.
        let mut motors = vec![];
        root.all("motor", &mut motors);
        for a in &sim.actuators {
            let m = motors
                .iter()
                .find(|m| m.attr("name") == Some(&a.name))
                .unwrap();
            assert_eq!(m.attr("joint"), Some(a.name.as_str()));
            let e = model.effort_limit()[a.idx_v];
            assert_eq!(m.numbers("ctrlrange"), vec![-e, e]);
        }
    }

    #[test]
    fn shapes_options_pd_and_keyframe_follow_the_simulator() {
        let mut sim = g1_sim();
        sim.config.dt = 0.002;
        sim.config.contact.cone = ConeKind::Pyramidal;
        let knee = sim.model.joint_id("left_knee_joint").unwrap();
        sim.model.set_armature(knee, 0.01).unwrap();
        let options = MjcfOptions::default()
            .with_integrator(MjcfIntegrator::ImplicitFast)
            .with_base_height(0.75);
        let root = parse(&to_mjcf(&sim, &options).unwrap());
        let opt = root.child("option").unwrap();
        assert_eq!(opt.attr("timestep"), Some("0.002"));
        assert_eq!(opt.attr("integrator"), Some("implicitfast"));
        assert_eq!(opt.attr("cone"), Some("pyramidal"));
        assert_eq!(opt.numbers("gravity"), vec![0.0, 0.0, -9.81]);
        let defaults = root.child("default").unwrap();
        let g = defaults.child("geom").unwrap();
        assert_eq!(g.numbers("solref"), vec![0.02, 1.0]);
        assert_eq!(g.numbers("solimp"), vec![0.9, 0.95, 0.001, 0.5, 2.0]);
        assert_eq!(
            (g.attr("contype"), g.attr("conaffinity")),
            (Some("1"), Some("0"))
        );
        let mut joints = vec![];
        root.all("joint", &mut joints);
        let k = joints
            .iter()
            .find(|j| j.attr("name") == Some("left_knee_joint"))
            .unwrap();
        assert_eq!(k.numbers("armature"), vec![0.01]);
        // Foot spheres where the simulator has them; the capsules of our extra shapes with their sizes.
        let mut geoms = vec![];
        root.all("geom", &mut geoms);
        let floor = geoms
            .iter()
            .find(|g| g.attr("name") == Some("floor"))
            .unwrap();
        assert_eq!(floor.attr("type"), Some("plane"));
        assert_eq!(
            (floor.attr("contype"), floor.attr("conaffinity")),
            (Some("0"), Some("1"))
        );
        for s in &sim.shapes {
            let e = geoms
                .iter()
                .find(|g| g.attr("name") == Some(&s.name))
                .unwrap();
            let (kind, size) = match &s.shape {
                Shape::Sphere { radius } => ("sphere", vec![*radius]),
                Shape::Capsule {
                    radius,
                    half_length,
                } => ("capsule", vec![*radius, *half_length]),
                Shape::Cylinder {
                    radius,
                    half_length,
                } => ("cylinder", vec![*radius, *half_length]),
                Shape::Box { half_extents } => ("box", half_extents.as_slice().to_vec()),
                Shape::ConvexHull { .. } => unreachable!("no hull on the G1"),
            };
            assert_eq!(e.attr("type"), Some(kind), "{}", s.name);
            assert_eq!(e.numbers("size"), size, "{}", s.name);
            assert_eq!(e.numbers("friction"), vec![1.0, 0.0, 0.0]);
            let pos = e.numbers("pos");
            if !pos.is_empty() {
                assert_eq!(pos, s.body_from_geom.translation.as_slice(), "{}", s.name);
            }
        }
        let foot = geoms
            .iter()
            .find(|g| g.attr("name") == Some("left_ankle_roll_link_0"))
            .unwrap();
        assert_eq!(foot.numbers("pos"), vec![-0.05, 0.025, -0.03]);
        // PD set-up per actuator and the keyframe in MuJoCo's qpos order (G1: document order = model order).
        let custom = root.child("custom").unwrap();
        let kp = custom
            .children
            .iter()
            .find(|c| c.attr("name") == Some("hafo_kp"))
            .unwrap();
        assert_eq!(kp.numbers("data"), sim.default_pd.kp);
        let key = root.child("keyframe").unwrap().child("key").unwrap();
        let qpos = key.numbers("qpos");
        assert_eq!(qpos.len(), sim.model.nq);
        assert_eq!(&qpos[..7], &[0.0, 0.0, 0.75, 1.0, 0.0, 0.0, 0.0]);
        for (a, act) in sim.actuators.iter().enumerate() {
            assert_eq!(qpos[act.idx_q], sim.default_pd.q_target[a]);
        }
    }

    #[test]
    fn h1_2_exports_with_its_hands_and_keyframe_in_document_order() {
        let h1 = crate::h1_2();
        let sim = SimModel::new(
            h1.model.clone(),
            Environment::flat_ground(1.0),
            SimConfig::default(),
            1.0,
        )
        .unwrap();
        let xml = to_mjcf(
            &sim,
            &MjcfOptions::default().with_base_height(h1.default_base_height),
        )
        .unwrap();
        let root = parse(&xml);
        let mut bodies = vec![];
        root.all("body", &mut bodies);
        assert_eq!(bodies.len(), sim.model.njoints() - 1);
        let total: f64 = bodies
            .iter()
            .map(|b| b.child("inertial").map_or(0.0, |i| i.numbers("mass")[0]))
            .sum();
        assert!((total - sim.model.total_mass()).abs() < 1e-9, "{total}");
        let mut motors = vec![];
        root.all("motor", &mut motors);
        assert_eq!(motors.len(), 1 + 51);
        // Parent-child nesting is the model's.
        fn check(e: &Element, parent: usize, model: &Model) {
            for c in e.children.iter().filter(|c| c.tag == "body") {
                let b = model.body_id(c.attr("name").unwrap()).unwrap();
                assert_eq!(model.joints()[b.0].parent.0, parent);
                check(c, b.0, model);
            }
        }
        check(root.child("worldbody").unwrap(), 0, &sim.model);
        let key = root.child("keyframe").unwrap().child("key").unwrap();
        assert_eq!(key.numbers("qpos").len(), sim.model.nq);
    }

    #[test]
    fn bad_values_and_names_are_named() {
        let sim = g1_sim();
        let e = to_mjcf(&sim, &MjcfOptions::default().with_base_height(f64::NAN)).unwrap_err();
        assert!(matches!(e, RobotError::Mjcf { .. }), "{e:?}");
        assert!(e.to_string().contains("base_height"), "{e}");
        let mut twice = sim.clone();
        let copy = twice.shapes[0].clone();
        twice.shapes.push(copy);
        let e = to_mjcf(&twice, &MjcfOptions::default()).unwrap_err();
        assert!(e.to_string().contains("left_ankle_roll_link_0"), "{e}");
        assert!(e.to_string().contains("twice"), "{e}");
    }

    #[test]
    fn names_are_escaped() {
        assert_eq!(esc(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
        assert_eq!(num("x", -0.0).unwrap(), "0");
        assert_eq!(num("x", 1e-7).unwrap().parse::<f64>().unwrap(), 1e-7);
        assert!(num("x", f64::INFINITY).is_err());
    }
}
