//! The robot's body tree: one `<body>` per moving body with its inertia, joint, collision geoms, sites and
//! children, in MuJoCo's document order.

use std::fmt::Write as _;

use hafo_dynamics::sim::SimModel;
use hafo_dynamics::{FrameKind, JointKind, Model, SE3};

use crate::error::RobotError;

use super::geom::geom;
use super::options::MjcfOptions;
use super::text::{esc, line, num, nums, placement_attrs, unwritable};

/// Every moving body's children (joint indices, model order).
pub(super) fn children(model: &Model) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); model.njoints()];
    for (j, joint) in model.joints().iter().enumerate().skip(1) {
        out[joint.parent.0].push(j);
    }
    out
}

/// The bodies in MJCF document order (depth first, children in model order): MuJoCo's qpos and dof order.
pub(super) fn document_order(kids: &[Vec<usize>]) -> Vec<usize> {
    let mut order = Vec::new();
    let mut stack: Vec<usize> = kids[0].iter().rev().copied().collect();
    while let Some(b) = stack.pop() {
        order.push(b);
        stack.extend(kids[b].iter().rev());
    }
    order
}

/// Everything [`write_body`] needs besides the body.
pub(super) struct Tree<'a> {
    pub(super) sim: &'a SimModel,
    pub(super) kids: Vec<Vec<usize>>,
    pub(super) options: &'a MjcfOptions,
    pub(super) assets: Vec<String>,
}

/// Writes body `b` (its inertia, joint, geoms, sites and children) at `depth`.
pub(super) fn write_body(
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
