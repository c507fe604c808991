//! What the loader does with inertias that real URDF files get slightly wrong: the tolerance, the projection
//! onto physical rotational inertias, and the regularisation of singular moving bodies.
//!
//! A rotational inertia `I` (about the centre of mass) is *physical* when it is symmetric positive
//! semi-definite and its principal moments `λ1 <= λ2 <= λ3` satisfy the triangle inequality
//! `λ3 <= λ1 + λ2` (every mass distribution does). The projection used here is the Frobenius-nearest matrix
//! with the same principal axes whose principal moments lie in the chosen set (`λ >= 0`, and the triangle
//! inequality when asked): the principal moments are projected in R³ (an exact small convex QP) and the matrix
//! rebuilt on the same eigenvectors. Because those sets are convex and invariant under permutations of the
//! moments, this is also the nearest matrix among all symmetric ones with moments in the set (Lewis 1996).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use hafo_dynamics::Inertia;

use crate::report::{LoadReport, Tolerated};

/// How far a link's rotational inertia may be from a physical one and still be projected onto it, instead of
/// being refused. A violation `v` (`-λ1` for a negative principal moment, `λ3 - λ1 - λ2` for the triangle
/// inequality) is within tolerance when `v <= max(absolute, relative * λ3)`.
///
/// ```
/// use hafo_robots::InertiaTolerance;
/// let t = InertiaTolerance::default();
/// assert_eq!((t.absolute, t.relative, t.project_triangle), (1e-7, 1e-3, false));
/// assert_eq!(InertiaTolerance::strict().limit(1.0), 0.0);
/// assert_eq!(t.limit(1.0), 1e-3);
/// assert_eq!(t.limit(1e-6), 1e-7);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaTolerance {
    /// Absolute part (kg m²). Default 1e-7: CAD exports round products of inertia to about 1e-8.
    pub absolute: f64,
    /// Part relative to the largest principal moment. Default 1e-3.
    pub relative: f64,
    /// Also project positive-definite inertias that break the triangle inequality by no more than the
    /// tolerance. Default `false`: they are kept as written (Pinocchio uses them as written, and they are
    /// harmless numerically), and reported.
    pub project_triangle: bool,
}

impl Default for InertiaTolerance {
    fn default() -> Self {
        Self {
            absolute: 1e-7,
            relative: 1e-3,
            project_triangle: false,
        }
    }
}

impl InertiaTolerance {
    /// No tolerance: any negative principal moment beyond rounding is refused, as before the load report.
    pub fn strict() -> Self {
        Self {
            absolute: 0.0,
            relative: 0.0,
            project_triangle: false,
        }
    }

    /// The largest tolerated violation for an inertia whose largest principal moment is `largest` (kg m²).
    /// A NaN or negative part counts as 0.
    pub fn limit(&self, largest: f64) -> f64 {
        let part = |x: f64| if x.is_nan() { 0.0 } else { x.max(0.0) };
        part(self.absolute).max(part(part(self.relative) * largest))
    }
}

/// The radius of the sphere a near-massless body's singular inertia is raised to (m).
pub(crate) const NEAR_MASSLESS_RADIUS: f64 = 1e-3;

/// A singular massive body's smallest principal moment is raised to this fraction of its largest.
pub(crate) const SINGULAR_FLOOR: f64 = 1e-9;

/// Principal moments (ascending) and the matching unit eigenvectors (columns) of the symmetric part of `i`.
pub(crate) fn principal(i: &Matrix3<f64>) -> ([f64; 3], Matrix3<f64>) {
    let sym = (i + i.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let moments = order.map(|k| eig.eigenvalues[k]);
    let vectors = Matrix3::from_columns(&order.map(|k| eig.eigenvectors.column(k).into_owned()));
    (moments, vectors)
}

/// `V diag(moments) Vᵀ`, symmetrised.
fn rebuild(vectors: &Matrix3<f64>, moments: &[f64; 3]) -> Matrix3<f64> {
    let m = vectors * Matrix3::from_diagonal(&Vector3::from(*moments)) * vectors.transpose();
    (m + m.transpose()) * 0.5
}

/// Euclidean distance between two moment triples.
fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The Euclidean projection of principal moments `x` onto `{λ >= 0}` (`triangle == false`: each moment clamped
/// at zero) or onto the cone `{λ >= 0, λi <= λj + λk for every i}` (`triangle == true`).
///
/// The cone is polyhedral: its projection lies in the relative interior of one face and is the projection onto
/// that face's span, so the nearest feasible candidate among the projections onto the spans of every set of at
/// most three of the six constraints (42 sets) is the answer.
pub(crate) fn project_principal_moments(x: [f64; 3], triangle: bool) -> [f64; 3] {
    if !triangle {
        return x.map(|v| v.max(0.0));
    }
    let rows: [[f64; 3]; 6] = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, -1.0],
    ];
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return [0.0; 3];
    }
    let feasible = |y: &[f64; 3]| {
        rows.iter()
            .all(|a| a[0] * y[0] + a[1] * y[1] + a[2] * y[2] >= -1e-12 * scale)
    };
    let xv = Vector3::from(x);
    let mut best = [0.0; 3];
    let mut best_distance = distance(&x, &best);
    for mask in 0u32..64 {
        let active: Vec<usize> = (0..6).filter(|k| mask & (1 << k) != 0).collect();
        if active.len() > 3 {
            continue;
        }
        // Projection onto {y : a_k · y = 0 for k in the set}: y = x - Aᵀ (A Aᵀ)⁻¹ A x.
        let y = if active.is_empty() {
            xv
        } else {
            let a = nalgebra::DMatrix::from_fn(active.len(), 3, |r, c| rows[active[r]][c]);
            let gram = &a * a.transpose();
            let Some(inv) = gram.try_inverse() else {
                continue;
            };
            let ax = &a * nalgebra::DVector::from_column_slice(xv.as_slice());
            let correction = a.transpose() * (inv * ax);
            xv - Vector3::new(correction[0], correction[1], correction[2])
        };
        let y = [y[0], y[1], y[2]];
        if feasible(&y) {
            let d = distance(&x, &y);
            if d < best_distance {
                best = y;
                best_distance = d;
            }
        }
    }
    // Rounding of the active-set solves: snap values at the scale's rounding level to zero.
    best.map(|v| if v <= 1e-14 * scale { 0.0 } else { v })
}

/// A moment below this fraction of the largest is rounding, not a violation.
const NOISE: f64 = 1e-13;

/// Applies the tolerance to one link's rotational inertia (in any frame: the rule only looks at principal
/// moments) and reports what it did:
/// * a negative principal moment within tolerance: projected onto the PSD matrices, and onto the physical ones
///   (triangle inequality too) when the triangle violation is also within tolerance;
/// * a negative principal moment beyond tolerance: left as written (the model build then refuses it);
/// * a PSD inertia that breaks the triangle inequality: kept and reported, or projected when
///   [`InertiaTolerance::project_triangle`] is set and the violation is within tolerance.
pub(crate) fn tolerate_link_inertia(
    link: &str,
    inertia: Inertia,
    tolerance: &InertiaTolerance,
    report: &mut LoadReport,
) -> Inertia {
    let i = inertia.rotational_inertia_at_com;
    if !i.iter().all(|x| x.is_finite()) {
        return inertia;
    }
    let (moments, vectors) = principal(&i);
    let scale = moments[0].abs().max(moments[2].abs());
    if scale == 0.0 {
        return inertia;
    }
    let limit = tolerance.limit(moments[2]);
    let excess = moments[2] - moments[0] - moments[1];
    let broken_triangle = excess > 1e-12 * scale;
    let with = |m: &[f64; 3]| Inertia {
        rotational_inertia_at_com: rebuild(&vectors, m),
        ..inertia
    };
    if moments[0] < -NOISE * scale {
        if -moments[0] > limit {
            return inertia;
        }
        let enforce = excess <= limit;
        let projected = project_principal_moments(moments, enforce);
        report.push(Tolerated::InertiaProjected {
            link: link.to_owned(),
            principal_moments: moments,
            projected,
            triangle_enforced: enforce,
            change: distance(&moments, &projected),
        });
        let left = projected[2] - projected[0] - projected[1];
        if left > 1e-12 * scale {
            report.push(Tolerated::TriangleInequalityKept {
                link: link.to_owned(),
                principal_moments: projected,
                excess: left,
            });
        }
        return with(&projected);
    }
    if broken_triangle {
        if tolerance.project_triangle && excess <= limit {
            let projected = project_principal_moments(moments, true);
            report.push(Tolerated::TriangleInequalityProjected {
                link: link.to_owned(),
                principal_moments: moments,
                projected,
                change: distance(&moments, &projected),
            });
            return with(&projected);
        }
        report.push(Tolerated::TriangleInequalityKept {
            link: link.to_owned(),
            principal_moments: moments,
            excess,
        });
    }
    inertia
}

/// What to do with one moving body (its link and every fixed link merged into it).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum BodyCheck {
    /// Positive definite, or massless: nothing to do.
    Fine,
    /// Singular: add `delta` to the rotational inertia of the body's own link (rotational inertias about the
    /// centre of mass add whatever the mass distribution), and report `item`.
    Raise {
        /// The PSD matrix to add (body frame).
        delta: Matrix3<f64>,
        /// The report entry.
        item: Tolerated,
    },
    /// A massive point mass (zero rotational inertia) or an indefinite body: refused.
    Refuse {
        /// Its smallest principal moment.
        min_eigenvalue: f64,
    },
}

/// Rule for a moving body with merged inertia `merged`: positive definite (or massless) is fine; a singular
/// one is raised when near-massless (to a sphere of [`NEAR_MASSLESS_RADIUS`]) or when it has some rotational
/// inertia (smallest moment to [`SINGULAR_FLOOR`] of the largest); a massive point mass or an indefinite
/// inertia is refused.
pub(crate) fn check_body(body: &str, merged: &Inertia, near_massless_mass: f64) -> BodyCheck {
    let mass = merged.mass;
    if mass <= 0.0
        || !merged
            .rotational_inertia_at_com
            .iter()
            .all(|x| x.is_finite())
    {
        return BodyCheck::Fine;
    }
    let (moments, vectors) = principal(&merged.rotational_inertia_at_com);
    let largest = moments[2].max(0.0);
    if moments[0] > 1e-12 * largest {
        return BodyCheck::Fine;
    }
    if moments[0] < -SINGULAR_FLOOR * largest.max(f64::MIN_POSITIVE) {
        return BodyCheck::Refuse {
            min_eigenvalue: moments[0],
        };
    }
    let (target, near_massless) = if mass <= near_massless_mass {
        let sphere = 0.4 * mass * NEAR_MASSLESS_RADIUS * NEAR_MASSLESS_RADIUS;
        (sphere.max(SINGULAR_FLOOR * largest), true)
    } else if largest > 0.0 {
        (SINGULAR_FLOOR * largest, false)
    } else {
        return BodyCheck::Refuse {
            min_eigenvalue: moments[0],
        };
    };
    let raise = moments.map(|m| (target - m).max(0.0));
    let delta = rebuild(&vectors, &raise);
    let item = if near_massless {
        Tolerated::NearMasslessRegularised {
            body: body.to_owned(),
            mass,
            min_moment: moments[0],
            raised_to: target,
        }
    } else {
        Tolerated::SingularInertiaRegularised {
            body: body.to_owned(),
            mass,
            min_moment: moments[0],
            raised_to: target,
        }
    };
    BodyCheck::Raise { delta, item }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Whether `y` is in the cone, to rounding of the scale `scale`.
    fn in_cone(y: &[f64; 3], scale: f64) -> bool {
        let tol = 1e-12 * scale.max(y.iter().fold(1e-300f64, |m, v| m.max(v.abs())));
        y.iter().all(|v| *v >= -tol)
            && y[0] <= y[1] + y[2] + tol
            && y[1] <= y[0] + y[2] + tol
            && y[2] <= y[0] + y[1] + tol
    }

    #[test]
    fn projection_cases() {
        // Already physical: unchanged.
        assert_eq!(
            project_principal_moments([1.0, 2.0, 2.5], true),
            [1.0, 2.0, 2.5]
        );
        // A CAD rounding: the negative moment goes to zero, the rest is a thin rod.
        let p = project_principal_moments([-3.5e-8, 1e-3, 1e-3], true);
        assert_eq!(p, [0.0, 1e-3, 1e-3]);
        // A broken triangle (1 + 1 < 4): the nearest point of the face λ3 = λ1 + λ2, x - (-2/3)(1, 1, -1).
        let p = project_principal_moments([1.0, 1.0, 4.0], true);
        let expected = [5.0 / 3.0, 5.0 / 3.0, 10.0 / 3.0];
        assert!(distance(&p, &expected) < 1e-12, "{p:?}");
        // A CAD rod with both violations: the edge {λ1 = 0, λ2 = λ3} (KKT multipliers 2.5e-8 and 1e-8).
        let p = project_principal_moments([-3.5e-8, 2e-3, 2.00002e-3], true);
        assert!(
            distance(&p, &[0.0, 2.00001e-3, 2.00001e-3]) < 1e-18,
            "{p:?}"
        );
        // PSD only: clamp.
        assert_eq!(
            project_principal_moments([-1.0, 1.0, 4.0], false),
            [0.0, 1.0, 4.0]
        );
        // Everything negative: the origin.
        assert_eq!(
            project_principal_moments([-1.0, -2.0, -3.0], true),
            [0.0, 0.0, 0.0]
        );
    }

    proptest! {
        /// The projection is in the cone and satisfies the variational inequality (x - p)·(q - p) <= 0 for
        /// points q of the cone (which characterises the Euclidean projection onto a convex set).
        #[test]
        fn projection_is_the_nearest_point(
            x in proptest::array::uniform3(-2.0f64..2.0),
            qs in proptest::collection::vec(proptest::array::uniform3(0.0f64..2.0), 16),
        ) {
            let p = project_principal_moments(x, true);
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            prop_assert!(in_cone(&p, scale), "{p:?}");
            for q in qs.iter().filter(|q| in_cone(q, 0.0)) {
                let dot: f64 = (0..3).map(|k| (x[k] - p[k]) * (q[k] - p[k])).sum();
                prop_assert!(dot <= 1e-9, "x {x:?} p {p:?} q {q:?} dot {dot}");
                prop_assert!(distance(&x, &p) <= distance(&x, q) + 1e-12);
            }
        }
    }

    #[test]
    fn link_rule() {
        let tol = InertiaTolerance::default();
        let mut report = LoadReport::new();
        // A rotated CAD inertia with a -3.5e-8 moment: projected, principal axes kept.
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.7);
        let d = Matrix3::from_diagonal(&Vector3::new(-3.5e-8, 2e-3, 2.1e-3));
        let i = r.matrix() * d * r.matrix().transpose();
        let inertia = Inertia::new(0.5, Vector3::zeros(), i);
        let out = tolerate_link_inertia("l", inertia, &tol, &mut report);
        let (m, v) = principal(&out.rotational_inertia_at_com);
        assert!(m[0].abs() < 1e-18 && (m[1] - 2e-3).abs() < 1e-15 && (m[2] - 2.1e-3).abs() < 1e-15);
        assert!((v.column(0).dot(&r.matrix().column(0))).abs() > 1.0 - 1e-12);
        // (0, 2e-3, 2.1e-3) still breaks the triangle inequality by 1e-4 > the tolerance 2.1e-6: only the PSD
        // part is projected, and the rest is reported as kept.
        match &report.items[..] {
            [Tolerated::InertiaProjected {
                triangle_enforced: false,
                change,
                ..
            }, Tolerated::TriangleInequalityKept { excess, .. }] => {
                assert!((change - 3.5e-8).abs() < 1e-15 && (excess - 1e-4).abs() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
        // Beyond tolerance: unchanged, nothing reported.
        let mut report = LoadReport::new();
        let bad = Inertia::new(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(0.01, -0.01, 0.01)),
        );
        assert_eq!(tolerate_link_inertia("l", bad, &tol, &mut report), bad);
        assert!(report.is_empty());
        // A broken triangle on a PD inertia: kept and reported.
        let tri = Inertia::new(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.05)),
        );
        assert_eq!(tolerate_link_inertia("l", tri, &tol, &mut report), tri);
        assert!(
            matches!(&report.items[..], [Tolerated::TriangleInequalityKept { excess, .. }] if (excess - 0.03).abs() < 1e-15)
        );
        // A zero inertia is left alone (the body rule decides).
        let mut report = LoadReport::new();
        let zero = Inertia::new(1.0, Vector3::zeros(), Matrix3::zeros());
        assert_eq!(tolerate_link_inertia("l", zero, &tol, &mut report), zero);
        assert!(report.is_empty());
    }

    #[test]
    fn body_rule() {
        // Near-massless point mass: a 1 mm sphere.
        let tiny = Inertia::new(1e-6, Vector3::zeros(), Matrix3::zeros());
        match check_body("b", &tiny, 1e-3) {
            BodyCheck::Raise { delta, .. } => {
                assert!((delta - Matrix3::identity() * 4e-13).amax() < 1e-28)
            }
            other => panic!("{other:?}"),
        }
        // A massive point mass is refused; a massive rod is raised to 1e-9 of its largest moment.
        let point = Inertia::new(1.0, Vector3::zeros(), Matrix3::zeros());
        assert!(matches!(
            check_body("b", &point, 1e-3),
            BodyCheck::Refuse { .. }
        ));
        let rod = Inertia::new(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(0.0, 0.1, 0.1)),
        );
        match check_body("b", &rod, 1e-3) {
            BodyCheck::Raise { delta, .. } => assert!((delta[(0, 0)] - 1e-10).abs() < 1e-24),
            other => panic!("{other:?}"),
        }
        // Positive definite or massless: fine.
        let fine = Inertia::new(1.0, Vector3::zeros(), Matrix3::identity() * 1e-3);
        assert_eq!(check_body("b", &fine, 1e-3), BodyCheck::Fine);
        let massless = Inertia::new(0.0, Vector3::zeros(), Matrix3::zeros());
        assert_eq!(check_body("b", &massless, 1e-3), BodyCheck::Fine);
    }
}
