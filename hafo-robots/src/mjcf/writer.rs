//! [`to_mjcf`]: checks the names and values MuJoCo would refuse, then writes the document in order — the
//! header (compiler, `<option>`, the `<default>`s carrying the contact and limit parameters), the
//! environment's planes and boxes, the body tree, the meshes, the motors, the PD numerics and the `home`
//! keyframe.

use std::collections::HashSet;

use hafo_dynamics::sim::{ConeKind, ContactParams, SimModel};
use hafo_dynamics::{FrameKind, JointKind, SE3};
use nalgebra::{Rotation3, Vector3};

use crate::error::RobotError;

use super::body::{children, document_order, write_body, Tree};
use super::options::MjcfOptions;
use super::text::{esc, line, num, nums, placement_attrs, unwritable};

/// `solref` and `solimp` values of the contact parameters.
fn solver_params(c: &ContactParams) -> Result<(String, String), RobotError> {
    let s = &c.solimp;
    Ok((
        nums("solref", &[c.solref.timeconst, c.solref.dampratio])?,
        nums("solimp", &[s.dmin, s.dmax, s.width, s.midpoint, s.power])?,
    ))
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
