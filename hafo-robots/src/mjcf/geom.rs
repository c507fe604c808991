//! One collision shape as a `<geom>` (a convex hull as an inline `<mesh>` asset).

use hafo_dynamics::sim::{BodyShape, Shape};

use crate::error::RobotError;

use super::text::{esc, num, nums, placement_attrs};

/// One collision shape as a `<geom>` (a convex hull also adds its `<mesh>` to `assets`).
pub(super) fn geom(shape: &BodyShape, assets: &mut Vec<String>) -> Result<String, RobotError> {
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
