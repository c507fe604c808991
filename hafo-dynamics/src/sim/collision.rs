//! Narrow phase: robot collision shapes against the static environment (ground plane, static boxes).
//!
//! Plane contacts are computed by our own closed-form routines (sphere, capsule, box, cylinder, convex
//! hull). They do not go through parry because parry 0.25.3's `query::contact(ball, halfspace)` with the
//! ball first reports a wrong depth (see the regression test `ball_first_halfspace_bug_is_avoided`).
//! Contacts against static boxes use `parry3d_f64::query::contact`, which returns one point per pair.
//!
//! Conventions: the contact `normal` is a world-frame unit vector pointing from the environment into the
//! robot body (the direction in which the normal force pushes the body); `depth > 0` means penetration;
//! the contact `point` lies midway between the two surfaces, as in MuJoCo.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder};

use crate::ids::BodyId;
use crate::spatial::SE3;

use super::error::SimBuildError;

/// Largest number of contact points one shape can make with one environment item.
pub const MAX_POINTS_PER_PAIR: usize = 4;

/// A collision shape in the frame of its geometry (`body_from_geom` places it on the body).
#[derive(Clone, Debug)]
pub enum Shape {
    /// Sphere centred at the geometry origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Box centred at the geometry origin, axis aligned in the geometry frame.
    Box {
        /// Half sizes along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// Capsule along the local z axis: a segment of length `2·half_length` swept by a sphere.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half length of the axis segment (m).
        half_length: f64,
    },
    /// Cylinder along the local z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length along z (m).
        half_length: f64,
    },
    /// Convex hull of a point cloud (in the geometry frame); `vertices` are the hull's vertices.
    ConvexHull {
        /// Vertices of the hull (geometry frame).
        vertices: Vec<Point3<f64>>,
    },
}

impl Shape {
    /// Convex hull of the given points (e.g. the vertices of a mesh, already scaled).
    ///
    /// # Errors
    /// [`SimBuildError::DegenerateHull`] when the points span no volume or are not finite.
    pub fn convex_hull(points: &[Point3<f64>]) -> Result<Shape, SimBuildError> {
        if points.len() < 4
            || points
                .iter()
                .any(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(SimBuildError::DegenerateHull {
                points: points.len(),
            });
        }
        let poly =
            ConvexPolyhedron::from_convex_hull(points).ok_or(SimBuildError::DegenerateHull {
                points: points.len(),
            })?;
        Ok(Shape::ConvexHull {
            vertices: poly.points().to_vec(),
        })
    }

    /// Number of contact points this shape can make with one environment item.
    #[must_use]
    pub fn max_points(&self) -> usize {
        match self {
            Shape::Sphere { .. } => 1,
            Shape::Capsule { .. } => 2,
            Shape::Box { .. } | Shape::Cylinder { .. } | Shape::ConvexHull { .. } => {
                MAX_POINTS_PER_PAIR
            }
        }
    }

    /// Checks that every size is finite and positive.
    ///
    /// # Errors
    /// [`SimBuildError::BadShape`] naming the offending value.
    pub fn validate(&self, name: &str) -> Result<(), SimBuildError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let bad = |what: &'static str, value: f64| SimBuildError::BadShape {
            name: name.to_string(),
            what,
            value,
        };
        match self {
            Shape::Sphere { radius } => {
                if ok(*radius) {
                    Ok(())
                } else {
                    Err(bad("radius", *radius))
                }
            }
            Shape::Box { half_extents } => {
                for &h in half_extents.iter() {
                    if !ok(h) {
                        return Err(bad("half_extent", h));
                    }
                }
                Ok(())
            }
            Shape::Capsule {
                radius,
                half_length,
            }
            | Shape::Cylinder {
                radius,
                half_length,
            } => {
                if !ok(*radius) {
                    return Err(bad("radius", *radius));
                }
                if !(half_length.is_finite() && *half_length >= 0.0) {
                    return Err(bad("half_length", *half_length));
                }
                Ok(())
            }
            Shape::ConvexHull { vertices } => {
                if vertices.len() < 4 {
                    return Err(bad("vertex_count", vertices.len() as f64));
                }
                Ok(())
            }
        }
    }
}

/// A collision shape attached to a moving body of the model.
#[derive(Clone, Debug)]
pub struct BodyShape {
    /// Name (for error messages and readouts).
    pub name: String,
    /// The moving body that carries the shape.
    pub body: BodyId,
    /// Placement of the shape in the body frame.
    pub body_from_geom: SE3,
    /// The shape.
    pub shape: Shape,
    /// Sliding friction coefficient of the shape (the pair uses the larger of the two, as MuJoCo).
    pub friction: f64,
}

/// An infinite plane `normal · x = offset` with the free half-space on the side of `normal`.
#[derive(Clone, Debug)]
pub struct Plane {
    /// Unit normal (world frame), pointing out of the ground.
    pub normal: Vector3<f64>,
    /// Offset along the normal (m): the plane contains `offset · normal`.
    pub offset: f64,
    /// Sliding friction coefficient.
    pub friction: f64,
}

impl Plane {
    /// Horizontal ground at height `z` with friction `mu`.
    #[must_use]
    pub fn ground(z: f64, mu: f64) -> Self {
        Self {
            normal: Vector3::z(),
            offset: z,
            friction: mu,
        }
    }

    /// A plane through the origin tilted by `angle` about the world y axis (an incline rising towards −x).
    #[must_use]
    pub fn incline_about_y(angle: f64, mu: f64) -> Self {
        Self {
            normal: Vector3::new(angle.sin(), 0.0, angle.cos()),
            offset: 0.0,
            friction: mu,
        }
    }
}

/// A static (immovable) box in the world, e.g. a platform.
#[derive(Clone, Debug)]
pub struct StaticBox {
    /// Placement of the box centre in the world.
    pub world_from_box: SE3,
    /// Half sizes (m).
    pub half_extents: Vector3<f64>,
    /// Sliding friction coefficient.
    pub friction: f64,
}

/// The static world the robot collides with.
#[derive(Clone, Debug, Default)]
pub struct Environment {
    /// Planes (usually one ground plane).
    pub planes: Vec<Plane>,
    /// Static boxes.
    pub boxes: Vec<StaticBox>,
}

impl Environment {
    /// A flat ground at z = 0 with friction `mu` and nothing else.
    #[must_use]
    pub fn flat_ground(mu: f64) -> Self {
        Self {
            planes: vec![Plane::ground(0.0, mu)],
            boxes: Vec::new(),
        }
    }

    /// Number of environment items (planes, then boxes).
    #[must_use]
    pub fn len(&self) -> usize {
        self.planes.len() + self.boxes.len()
    }

    /// True when there is nothing to collide with.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks normals, sizes and frictions.
    ///
    /// # Errors
    /// [`SimBuildError::BadEnvironment`] naming the item and value.
    pub fn validate(&self) -> Result<(), SimBuildError> {
        for (i, p) in self.planes.iter().enumerate() {
            let n = p.normal.norm();
            if !(n.is_finite() && (n - 1.0).abs() < 1e-9) {
                return Err(SimBuildError::BadEnvironment {
                    item: i,
                    what: "plane normal norm",
                    value: n,
                });
            }
            if !p.offset.is_finite() {
                return Err(SimBuildError::BadEnvironment {
                    item: i,
                    what: "plane offset",
                    value: p.offset,
                });
            }
            if !(p.friction.is_finite() && p.friction >= 0.0) {
                return Err(SimBuildError::BadEnvironment {
                    item: i,
                    what: "friction",
                    value: p.friction,
                });
            }
        }
        for (k, b) in self.boxes.iter().enumerate() {
            let i = self.planes.len() + k;
            for &h in b.half_extents.iter() {
                if !(h.is_finite() && h > 0.0) {
                    return Err(SimBuildError::BadEnvironment {
                        item: i,
                        what: "box half extent",
                        value: h,
                    });
                }
            }
            if !(b.friction.is_finite() && b.friction >= 0.0) {
                return Err(SimBuildError::BadEnvironment {
                    item: i,
                    what: "friction",
                    value: b.friction,
                });
            }
        }
        Ok(())
    }
}

/// One contact point between a robot shape and an environment item.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Contact point in the world frame (midway between the surfaces).
    pub point: Vector3<f64>,
    /// Unit normal in the world frame, from the environment into the robot body.
    pub normal: Vector3<f64>,
    /// Penetration depth (m), positive when the shapes overlap.
    pub depth: f64,
    /// The robot body that carries the shape.
    pub body: BodyId,
    /// The other body: always `BodyId(0)` (the world) for environment contacts.
    pub other: BodyId,
    /// Sliding friction coefficient of the pair.
    pub friction: f64,
    /// Index of the robot shape in the simulation's shape list.
    pub shape: usize,
    /// Index of the environment item (planes first, then boxes).
    pub item: usize,
    /// Index of the point within the pair (0..MAX_POINTS_PER_PAIR), for warm starts.
    pub sub: usize,
}

impl Contact {
    /// A key that identifies the same contact across steps (for warm starts).
    #[must_use]
    pub fn key(&self) -> u64 {
        ((self.shape as u64) << 24) | ((self.item as u64) << 4) | self.sub as u64
    }
}

/// Converts our rigid transform to a parry/nalgebra isometry.
#[must_use]
pub fn se3_to_isometry(x: &SE3) -> Isometry3<f64> {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(x.rotation);
    Isometry3::from_parts(
        Translation3::from(x.translation),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// Candidate point with its signed distance, used to keep the deepest points.
#[derive(Clone, Copy)]
struct Candidate {
    point: Vector3<f64>,
    dist: f64,
}

/// Keeps up to `MAX_POINTS_PER_PAIR` candidates with the smallest (most negative) distances.
struct Deepest {
    items: [Candidate; MAX_POINTS_PER_PAIR],
    len: usize,
}

impl Deepest {
    fn new() -> Self {
        Self {
            items: [Candidate {
                point: Vector3::zeros(),
                dist: 0.0,
            }; MAX_POINTS_PER_PAIR],
            len: 0,
        }
    }

    /// Offers a surface point at signed distance `dist` (negative = penetrating).
    fn offer(&mut self, point: Vector3<f64>, dist: f64) {
        if dist >= 0.0 {
            return;
        }
        let c = Candidate { point, dist };
        if self.len < MAX_POINTS_PER_PAIR {
            self.items[self.len] = c;
            self.len += 1;
            return;
        }
        // Replace the shallowest kept point if the new one is deeper.
        let (mut worst, mut worst_d) = (0, self.items[0].dist);
        for (i, it) in self.items.iter().enumerate().skip(1) {
            if it.dist > worst_d {
                worst = i;
                worst_d = it.dist;
            }
        }
        if dist < worst_d {
            self.items[worst] = c;
        }
    }
}

/// Signed distance of a point to a plane (positive on the free side).
#[inline]
fn plane_dist(plane: &Plane, p: &Vector3<f64>) -> f64 {
    plane.normal.dot(p) - plane.offset
}

/// Contacts of one shape (placed at `world_from_geom`) with a plane; calls `emit(point, depth, sub)`.
///
/// Each emitted point is midway between the shape surface and the plane.
pub fn shape_plane(
    shape: &Shape,
    world_from_geom: &SE3,
    plane: &Plane,
    mut emit: impl FnMut(Vector3<f64>, f64, usize),
) {
    let n = plane.normal;
    let r = &world_from_geom.rotation;
    let c = world_from_geom.translation;
    let axis = r.column(2).into_owned();
    match shape {
        // Sphere: one point below the centre.
        Shape::Sphere { radius } => {
            let dist = plane_dist(plane, &c) - radius;
            if dist < 0.0 {
                emit(c - n * (radius + 0.5 * dist), -dist, 0);
            }
        }
        // Capsule: the two end spheres.
        Shape::Capsule {
            radius,
            half_length,
        } => {
            for (sub, s) in [-1.0, 1.0].into_iter().enumerate() {
                let e = c + axis * (s * half_length);
                let dist = plane_dist(plane, &e) - radius;
                if dist < 0.0 {
                    emit(e - n * (radius + 0.5 * dist), -dist, sub);
                }
            }
        }
        // Box: the deepest penetrating corners.
        Shape::Box { half_extents } => {
            let mut keep = Deepest::new();
            for i in 0..8 {
                let local = Vector3::new(
                    if i & 1 == 0 {
                        -half_extents.x
                    } else {
                        half_extents.x
                    },
                    if i & 2 == 0 {
                        -half_extents.y
                    } else {
                        half_extents.y
                    },
                    if i & 4 == 0 {
                        -half_extents.z
                    } else {
                        half_extents.z
                    },
                );
                let p = c + r * local;
                keep.offer(p, plane_dist(plane, &p));
            }
            emit_deepest(&keep, &n, &mut emit);
        }
        // Cylinder: four rim points per cap, starting at the rim point deepest along −n.
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let mut keep = Deepest::new();
            let (u, w) = rim_directions(&axis, &n, r);
            for s in [-1.0, 1.0] {
                let cap = c + axis * (s * half_length);
                for (du, dw) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
                    let p = cap + (u * du + w * dw) * *radius;
                    keep.offer(p, plane_dist(plane, &p));
                }
            }
            emit_deepest(&keep, &n, &mut emit);
        }
        // Convex hull: the deepest penetrating vertices.
        Shape::ConvexHull { vertices } => {
            let mut keep = Deepest::new();
            for v in vertices {
                let p = c + r * v.coords;
                keep.offer(p, plane_dist(plane, &p));
            }
            emit_deepest(&keep, &n, &mut emit);
        }
    }
}

/// Two unit vectors spanning the cap plane of a cylinder; `u` points towards the plane (deepest rim point).
fn rim_directions(
    axis: &Vector3<f64>,
    n: &Vector3<f64>,
    r: &Matrix3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let down = -n + axis * axis.dot(n);
    let u = if down.norm() > 1e-9 {
        down.normalize()
    } else {
        r.column(0).into_owned()
    };
    let w = axis.cross(&u);
    (u, w)
}

/// Emits the kept points shifted half their depth towards the plane, in a deterministic order.
fn emit_deepest(keep: &Deepest, n: &Vector3<f64>, emit: &mut impl FnMut(Vector3<f64>, f64, usize)) {
    for (sub, it) in keep.items[..keep.len].iter().enumerate() {
        emit(it.point - n * (0.5 * it.dist), -it.dist, sub);
    }
}

/// Contact of one shape with a static box through parry (one point); calls `emit(point, normal, depth)`.
pub fn shape_box(
    shape: &Shape,
    world_from_geom: &SE3,
    b: &StaticBox,
    mut emit: impl FnMut(Vector3<f64>, Vector3<f64>, f64),
) {
    let pos_geom = se3_to_isometry(world_from_geom);
    let pos_box = se3_to_isometry(&b.world_from_box);
    let cuboid = Cuboid::new(b.half_extents);
    // The box goes first: parry's normal1 then points from the box into the robot shape.
    let result = match shape {
        Shape::Sphere { radius } => {
            parry3d_f64::query::contact(&pos_box, &cuboid, &pos_geom, &Ball::new(*radius), 0.0)
        }
        Shape::Box { half_extents } => parry3d_f64::query::contact(
            &pos_box,
            &cuboid,
            &pos_geom,
            &Cuboid::new(*half_extents),
            0.0,
        ),
        Shape::Capsule {
            radius,
            half_length,
        } => parry3d_f64::query::contact(
            &pos_box,
            &cuboid,
            &pos_geom,
            &Capsule::new_z(*half_length, *radius),
            0.0,
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            // parry's cylinder is along y: rotate it onto our z axis.
            let to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
            parry3d_f64::query::contact(
                &pos_box,
                &cuboid,
                &(pos_geom * to_z),
                &Cylinder::new(*half_length, *radius),
                0.0,
            )
        }
        Shape::ConvexHull { vertices } => match ConvexPolyhedron::from_convex_hull(vertices) {
            Some(poly) => parry3d_f64::query::contact(&pos_box, &cuboid, &pos_geom, &poly, 0.0),
            None => Ok(None),
        },
    };
    if let Ok(Some(c)) = result {
        if c.dist < 0.0 {
            let point = 0.5 * (c.point1.coords + c.point2.coords);
            emit(point, c.normal1.into_inner(), -c.dist);
        }
    }
}

/// Runs the narrow phase of every shape against every environment item, appending to `out`.
///
/// `world_from_body(b)` gives the current placement of body `b`. `out` is cleared first; it never grows
/// beyond its capacity when that capacity is at least [`max_contacts`].
pub fn collide(
    shapes: &[BodyShape],
    env: &Environment,
    world_from_body: impl Fn(BodyId) -> SE3,
    out: &mut Vec<Contact>,
) {
    out.clear();
    for (si, s) in shapes.iter().enumerate() {
        let world_from_geom = world_from_body(s.body).compose(&s.body_from_geom);
        for (pi, plane) in env.planes.iter().enumerate() {
            let mu = s.friction.max(plane.friction);
            shape_plane(&s.shape, &world_from_geom, plane, |point, depth, sub| {
                out.push(Contact {
                    point,
                    normal: plane.normal,
                    depth,
                    body: s.body,
                    other: BodyId(0),
                    friction: mu,
                    shape: si,
                    item: pi,
                    sub,
                });
            });
        }
        for (bi, b) in env.boxes.iter().enumerate() {
            let mu = s.friction.max(b.friction);
            let item = env.planes.len() + bi;
            shape_box(&s.shape, &world_from_geom, b, |point, normal, depth| {
                out.push(Contact {
                    point,
                    normal,
                    depth,
                    body: s.body,
                    other: BodyId(0),
                    friction: mu,
                    shape: si,
                    item,
                    sub: 0,
                });
            });
        }
    }
}

/// Upper bound on the number of contacts [`collide`] can produce.
#[must_use]
pub fn max_contacts(shapes: &[BodyShape], env: &Environment) -> usize {
    shapes
        .iter()
        .map(|s| s.shape.max_points() * env.planes.len() + env.boxes.len())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(z: f64) -> SE3 {
        SE3::new(Matrix3::identity(), Vector3::new(0.3, -0.2, z))
    }

    fn plane_contacts(shape: &Shape, x: &SE3, plane: &Plane) -> Vec<(Vector3<f64>, f64)> {
        let mut v = Vec::new();
        shape_plane(shape, x, plane, |p, d, _| v.push((p, d)));
        v
    }

    #[test]
    fn sphere_plane_depth_and_point() {
        let s = Shape::Sphere { radius: 0.1 };
        let g = Plane::ground(0.0, 1.0);
        assert!(plane_contacts(&s, &at(0.1001), &g).is_empty());
        let c = plane_contacts(&s, &at(0.09), &g);
        assert_eq!(c.len(), 1);
        assert!((c[0].1 - 0.01).abs() < 1e-15);
        assert!((c[0].0 - Vector3::new(0.3, -0.2, -0.005)).norm() < 1e-15);
    }

    /// parry 0.25.3 reports a 0.505 m penetration for a 0.005 m ball 0.495 m above a half-space when the
    /// ball is passed first. Our sphere-plane routine must report no contact, and parry's distance agrees.
    #[test]
    fn ball_first_halfspace_bug_is_avoided() {
        use parry3d_f64::shape::HalfSpace;
        let ball = Ball::new(0.005);
        let hs = HalfSpace::new(Vector3::z_axis());
        let pos_ball = Isometry3::translation(0.0, 0.0, 0.5);
        let pos_hs = Isometry3::identity();
        let d = parry3d_f64::query::distance(&pos_ball, &ball, &pos_hs, &hs).unwrap();
        assert!((d - 0.495).abs() < 1e-12);
        let ours = plane_contacts(
            &Shape::Sphere { radius: 0.005 },
            &at(0.5),
            &Plane::ground(0.0, 1.0),
        );
        assert!(
            ours.is_empty(),
            "sphere 0.495 m above the plane must not touch it"
        );
        // Document the upstream behaviour: if parry is ever fixed this branch simply stops mattering.
        let buggy = parry3d_f64::query::contact(&pos_ball, &ball, &pos_hs, &hs, 0.0).unwrap();
        if let Some(c) = buggy {
            assert!(
                c.dist < 0.0,
                "known parry bug: ball-first contact reports penetration {}",
                c.dist
            );
        }
    }

    #[test]
    fn capsule_lying_gives_two_points() {
        let rot =
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
        let x = SE3::new(*rot.matrix(), Vector3::new(0.0, 0.0, 0.045));
        let c = plane_contacts(
            &Shape::Capsule {
                radius: 0.05,
                half_length: 0.2,
            },
            &x,
            &Plane::ground(0.0, 1.0),
        );
        assert_eq!(c.len(), 2);
        for (p, d) in c {
            assert!((d - 0.005).abs() < 1e-12);
            assert!((p.x.abs() - 0.2).abs() < 1e-12);
        }
    }

    #[test]
    fn box_flat_gives_four_corners() {
        let s = Shape::Box {
            half_extents: Vector3::new(0.1, 0.2, 0.3),
        };
        let c = plane_contacts(&s, &at(0.299), &Plane::ground(0.0, 1.0));
        assert_eq!(c.len(), 4);
        for (p, d) in &c {
            assert!((d - 0.001).abs() < 1e-12);
            assert!((p.z + 0.0005).abs() < 1e-12);
        }
    }

    #[test]
    fn cylinder_upright_and_lying() {
        let s = Shape::Cylinder {
            radius: 0.05,
            half_length: 0.1,
        };
        let up = plane_contacts(&s, &at(0.099), &Plane::ground(0.0, 1.0));
        assert_eq!(up.len(), 4);
        let rot =
            nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let lying = plane_contacts(
            &s,
            &SE3::new(*rot.matrix(), Vector3::new(0.0, 0.0, 0.049)),
            &Plane::ground(0.0, 1.0),
        );
        assert_eq!(lying.len(), 2);
        for (_, d) in lying {
            assert!((d - 0.001).abs() < 1e-12);
        }
    }

    #[test]
    fn convex_hull_of_cube_points_matches_box() {
        let mut pts = Vec::new();
        for i in 0..8 {
            pts.push(Point3::new(
                if i & 1 == 0 { -0.1 } else { 0.1 },
                if i & 2 == 0 { -0.1 } else { 0.1 },
                if i & 4 == 0 { -0.1 } else { 0.1 },
            ));
        }
        pts.push(Point3::origin());
        let hull = Shape::convex_hull(&pts).unwrap();
        let c = plane_contacts(&hull, &at(0.098), &Plane::ground(0.0, 1.0));
        assert_eq!(c.len(), 4);
        assert!(Shape::convex_hull(&pts[..3]).is_err());
    }

    #[test]
    fn sphere_on_static_box_top() {
        let b = StaticBox {
            world_from_box: SE3::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.5)),
            half_extents: Vector3::new(1.0, 1.0, 0.5),
            friction: 0.8,
        };
        let mut got = Vec::new();
        shape_box(
            &Shape::Sphere { radius: 0.1 },
            &SE3::new(Matrix3::identity(), Vector3::new(0.2, 0.1, 1.09)),
            &b,
            |p, n, d| got.push((p, n, d)),
        );
        assert_eq!(got.len(), 1);
        let (p, n, d) = got[0];
        assert!((d - 0.01).abs() < 1e-9, "depth {d}");
        assert!((n - Vector3::z()).norm() < 1e-9, "normal {n}");
        assert!(
            (p - Vector3::new(0.2, 0.1, 0.995)).norm() < 1e-9,
            "point {p}"
        );
    }

    #[test]
    fn incline_normal_is_unit() {
        let p = Plane::incline_about_y(0.3, 0.5);
        assert!((p.normal.norm() - 1.0).abs() < 1e-15);
        let env = Environment {
            planes: vec![p],
            boxes: vec![],
        };
        assert!(env.validate().is_ok());
        let bad = Environment {
            planes: vec![Plane {
                normal: Vector3::new(0.0, 0.0, 2.0),
                offset: 0.0,
                friction: 1.0,
            }],
            boxes: vec![],
        };
        assert!(bad.validate().is_err());
    }
}
