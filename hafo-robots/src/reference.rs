//! Pinocchio reference files (`*_pinocchio.json`, as in `hafo-robots/tests/data`): reading them, and comparing a model's
//! dynamics with them quantity by quantity.
//!
//! A file holds a robot's joint order (`joint_names` with `joint_idx_q` / `joint_idx_v`) and samples of
//! (q, v, a, tau) with Pinocchio's outputs. Joint orders may differ between Pinocchio and our model (the
//! H1-2), so every vector, matrix row and column is mapped by joint name ([`IndexMap`]). Layouts may differ
//! too: a continuous joint is `(cos θ, sin θ)` in Pinocchio (nq 2) and `θ` here (nq 1); the map converts. The
//! error measure is the mixed error `|ours - ref| / (1 + |ref|)`.
//!
//! Every joint kind of a model is handled (free flyer, revolute, prismatic, continuous; fixed bases,
//! including a URDF root link named `world`), and a reference that does not fit the model, or is
//! inconsistent in itself, is a [`RobotError::Reference`] naming the joint, field or sample: [`compare`]
//! does not panic.
//!
//! ```no_run
//! use hafo_robots::reference::{compare, Reference};
//! let reference = Reference::from_file("g1_pinocchio.json").unwrap();
//! let g1 = hafo_robots::g1_29dof();
//! let report = compare(&g1.model, &reference).unwrap();
//! print!("{report}");
//! assert!(report.max_mixed_error() <= 1e-9);
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use hafo_dynamics as hd;
use hafo_dynamics::{Data, FrameId, Model};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Deserialize;

use crate::error::RobotError;

/// A frame's world placement in a reference sample.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct Placement {
    /// Frame origin in world (m).
    pub translation: [f64; 3],
    /// Rotation `world_from_frame`, list of rows.
    pub rotation: [[f64; 3]; 3],
}

/// One sample of a reference file: inputs and Pinocchio's outputs.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct Sample {
    /// Configuration (Pinocchio layout).
    pub q: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// Acceleration (input of rnea).
    pub a: Vec<f64>,
    /// Torque (input of aba).
    pub tau: Vec<f64>,
    /// `rnea(q, v, a)`.
    pub rnea: Vec<f64>,
    /// `nonLinearEffects(q, v)`.
    pub nle: Vec<f64>,
    /// `crba(q)`, full symmetric, list of rows.
    #[serde(rename = "M")]
    pub mass_matrix: Vec<Vec<f64>>,
    /// `aba(q, v, tau)`.
    pub aba: Vec<f64>,
    /// Centre of mass in world (m).
    pub com: [f64; 3],
    /// Total mass (kg).
    pub total_mass: f64,
    /// `½ vᵀ M v` (J).
    pub kinetic_energy: f64,
    /// `-Σ m g·c` (J).
    pub potential_energy: f64,
    /// `integrate(q, 0.01 v)`.
    pub q_next: Vec<f64>,
    /// World placements of named frames.
    pub frame_placements: BTreeMap<String, Placement>,
    /// LOCAL_WORLD_ALIGNED Jacobians (6 × nv, rows) of named frames.
    pub jacobians: BTreeMap<String, Vec<Vec<f64>>>,
}

/// A whole reference file (the fields this crate uses).
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct Reference {
    /// What robot and base.
    pub description: String,
    /// Whether the root is a free flyer (`false`: fixed base).
    pub free_flyer: bool,
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// Pinocchio's joints in its order (`root_joint` first for a free flyer).
    pub joint_names: Vec<String>,
    /// Offset of each joint in q.
    pub joint_idx_q: Vec<usize>,
    /// Offset of each joint in v.
    pub joint_idx_v: Vec<usize>,
    /// Lower position limits (Pinocchio layout; ±f64::MAX for unbounded coordinates).
    pub lower_position_limit: Vec<f64>,
    /// Upper position limits.
    pub upper_position_limit: Vec<f64>,
    /// Total mass (kg).
    pub total_mass: f64,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Names of the frames with placements.
    pub frames: Vec<String>,
    /// Frame names asked for but absent from Pinocchio's model.
    #[serde(default)]
    pub missing_frames: Vec<String>,
    /// Names of the frames with Jacobians.
    pub jacobian_frames: Vec<String>,
    /// The samples.
    pub samples: Vec<Sample>,
}

/// Shorthand for a reference-file error.
fn bad(message: impl Into<String>) -> RobotError {
    RobotError::Reference {
        message: message.into(),
    }
}

impl Reference {
    /// Parses a reference file's JSON text and checks its sizes.
    pub fn from_json(text: &str) -> Result<Reference, RobotError> {
        let r: Reference =
            serde_json::from_str(text).map_err(|e| bad(format!("invalid JSON: {e}")))?;
        r.check_sizes()?;
        Ok(r)
    }

    /// Reads and parses a reference file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Reference, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text).map_err(|e| match e {
            RobotError::Reference { message } => bad(format!("{}: {message}", path.display())),
            other => other,
        })
    }

    /// Every vector and matrix has the size nq / nv says (checked by [`Reference::from_json`], and again by
    /// [`IndexMap::new`] and [`compare`], since the fields are public).
    pub fn check_sizes(&self) -> Result<(), RobotError> {
        let (nq, nv) = (self.nq, self.nv);
        let n = self.joint_names.len();
        if self.joint_idx_q.len() != n || self.joint_idx_v.len() != n {
            return Err(bad(format!(
                "joint_names has {n} entries but joint_idx_q has {} and joint_idx_v {}",
                self.joint_idx_q.len(),
                self.joint_idx_v.len()
            )));
        }
        let limits = (
            self.lower_position_limit.len(),
            self.upper_position_limit.len(),
        );
        if limits != (nq, nq) {
            return Err(bad(format!(
                "lower_position_limit and upper_position_limit have lengths {} and {}, expected nq = {nq}",
                limits.0, limits.1
            )));
        }
        let len = |what: &str, s: usize, got: usize, expected: usize| {
            if got == expected {
                Ok(())
            } else {
                Err(bad(format!(
                    "sample {s}: {what} has length {got}, expected {expected}"
                )))
            }
        };
        for (s, x) in self.samples.iter().enumerate() {
            len("q", s, x.q.len(), nq)?;
            len("q_next", s, x.q_next.len(), nq)?;
            for (what, vec) in [
                ("v", &x.v),
                ("a", &x.a),
                ("tau", &x.tau),
                ("rnea", &x.rnea),
                ("nle", &x.nle),
                ("aba", &x.aba),
            ] {
                len(what, s, vec.len(), nv)?;
            }
            len("M", s, x.mass_matrix.len(), nv)?;
            for row in &x.mass_matrix {
                len("a row of M", s, row.len(), nv)?;
            }
            for (name, jac) in &x.jacobians {
                len(&format!("jacobian `{name}`"), s, jac.len(), 6)?;
                for row in jac {
                    len(&format!("a row of jacobian `{name}`"), s, row.len(), nv)?;
                }
            }
        }
        Ok(())
    }
}

/// A continuous joint: Pinocchio's `JointModelRevoluteUnbounded` stores `(cos θ, sin θ)` (nq 2, nv 1), our
/// model stores the angle `θ` (nq 1, nv 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CosSin {
    /// Joint name.
    pub joint: String,
    /// Index of `cos θ` in the file's q (`sin θ` follows it).
    pub reference: usize,
    /// Index of `θ` in our q.
    pub ours: usize,
}

/// Where each reference coordinate lives in our model: `q[i]` of the file is our `q[map.q[i]]`, and so on.
///
/// Continuous joints differ in layout: both entries of the file's `(cos θ, sin θ)` pair map to our angle `θ`
/// (listed in [`IndexMap::cos_sin`]); [`IndexMap::q_to_ours`] and [`IndexMap::q_to_reference`] convert.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndexMap {
    /// Reference q index → our q index.
    pub q: Vec<usize>,
    /// Reference v index → our v index.
    pub v: Vec<usize>,
    /// The continuous joints, in the file's order.
    pub cos_sin: Vec<CosSin>,
    /// Our configuration size.
    pub nq: usize,
    /// Per reference q index: whether it is part of a `(cos θ, sin θ)` pair.
    in_pair: Vec<bool>,
}

/// Per joint of the file, the number of q and v coordinates it owns (from the sorted offsets).
fn coordinate_counts(offsets: &[usize], size: usize, what: &str) -> Result<Vec<usize>, RobotError> {
    let mut order: Vec<usize> = (0..offsets.len()).collect();
    order.sort_by_key(|&k| offsets[k]);
    let mut counts = vec![0; offsets.len()];
    for (n, &k) in order.iter().enumerate() {
        let next = order.get(n + 1).map_or(size, |&m| offsets[m]);
        if offsets[k] > next {
            return Err(bad(format!(
                "joint_idx_{what} is not a valid layout (offset {} of joint {k}, next offset {next}, size {size})",
                offsets[k]
            )));
        }
        counts[k] = next - offsets[k];
    }
    Ok(counts)
}

impl IndexMap {
    /// Maps the file's joints onto `model` by name. The file's `root_joint` is matched to our free-flyer joint
    /// whatever its name; a continuous joint takes two q coordinates in the file and one in the model. Fails,
    /// naming the joint, if a joint is missing on either side or its sizes differ.
    pub fn new(model: &Model, reference: &Reference) -> Result<IndexMap, RobotError> {
        reference.check_sizes()?;
        let continuous = model
            .joints()
            .iter()
            .skip(1)
            .filter(|j| matches!(j.kind, hd::JointKind::Continuous { .. }))
            .count();
        if model.nv != reference.nv || model.nq + continuous != reference.nq {
            let note = if continuous > 0 {
                format!(
                    "; the model's {continuous} continuous joint(s) take 2 q coordinates each in the file, so nq = {} \
                     was expected",
                    model.nq + continuous
                )
            } else {
                String::new()
            };
            return Err(bad(format!(
                "the file has nq = {}, nv = {}, the model nq = {}, nv = {} (free_flyer = {} in the file){note}",
                reference.nq, reference.nv, model.nq, model.nv, reference.free_flyer
            )));
        }
        let q_counts = coordinate_counts(&reference.joint_idx_q, reference.nq, "q")?;
        let v_counts = coordinate_counts(&reference.joint_idx_v, reference.nv, "v")?;
        let mut q = vec![usize::MAX; reference.nq];
        let mut v = vec![usize::MAX; reference.nv];
        let mut in_pair = vec![false; reference.nq];
        let mut cos_sin = Vec::new();
        let mut matched = vec![false; model.njoints()];
        for (k, name) in reference.joint_names.iter().enumerate() {
            let (id, joint) = model
                .joints()
                .iter()
                .enumerate()
                .skip(1)
                .find(|(_, j)| {
                    &j.name == name || (name == "root_joint" && j.jtype == hd::JointType::FreeFlyer)
                })
                .ok_or_else(|| bad(format!("joint `{name}` of the file is not in the model")))?;
            matched[id] = true;
            let is_continuous = matches!(joint.kind, hd::JointKind::Continuous { .. });
            let expected_q = if is_continuous { 2 } else { joint.nq };
            let (rq, rv) = (reference.joint_idx_q[k], reference.joint_idx_v[k]);
            if q_counts[k] != expected_q || v_counts[k] != joint.nv {
                return Err(bad(format!(
                    "joint `{name}` has {} q and {} v coordinates in the file, but is a {} joint in the model \
                     ({expected_q} q and {} v in Pinocchio's layout)",
                    q_counts[k],
                    v_counts[k],
                    joint.kind.name(),
                    joint.nv
                )));
            }
            if is_continuous {
                for i in 0..2 {
                    q[rq + i] = joint.idx_q;
                    in_pair[rq + i] = true;
                }
                cos_sin.push(CosSin {
                    joint: name.clone(),
                    reference: rq,
                    ours: joint.idx_q,
                });
            } else {
                for i in 0..joint.nq {
                    q[rq + i] = joint.idx_q + i;
                }
            }
            for i in 0..joint.nv {
                v[rv + i] = joint.idx_v + i;
            }
        }
        if let Some(j) = (1..model.njoints()).find(|&j| !matched[j]) {
            return Err(bad(format!(
                "joint `{}` of the model is not in the file",
                model.joints()[j].name
            )));
        }
        if let Some(i) = q.iter().position(|&i| i == usize::MAX) {
            return Err(bad(format!(
                "q[{i}] of the file belongs to no joint of the model"
            )));
        }
        if let Some(i) = v.iter().position(|&i| i == usize::MAX) {
            return Err(bad(format!(
                "v[{i}] of the file belongs to no joint of the model"
            )));
        }
        Ok(IndexMap {
            q,
            v,
            cos_sin,
            nq: model.nq,
            in_pair,
        })
    }

    /// Whether reference q index `i` is one of a continuous joint's `(cos θ, sin θ)`.
    pub fn is_cos_sin(&self, i: usize) -> bool {
        self.in_pair.get(i).copied().unwrap_or(false)
    }

    /// A reference q vector in our order (continuous joints: `θ = atan2(sin θ, cos θ)`). Entries the map does
    /// not reach are left at zero; a short input is read as far as it goes.
    pub fn q_to_ours(&self, q: &[f64]) -> DVector<f64> {
        let mut out = DVector::zeros(self.nq);
        for (i, &x) in q.iter().enumerate() {
            if self.is_cos_sin(i) {
                continue;
            }
            if let Some(slot) = self.q.get(i).and_then(|&k| out.get_mut(k)) {
                *slot = x;
            }
        }
        for c in &self.cos_sin {
            if let (Some(&cos), Some(&sin), Some(slot)) = (
                q.get(c.reference),
                q.get(c.reference + 1),
                out.get_mut(c.ours),
            ) {
                *slot = sin.atan2(cos);
            }
        }
        out
    }

    /// One of our q vectors in the file's layout and order (continuous joints: `(cos θ, sin θ)`).
    pub fn q_to_reference(&self, ours: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.q.len()];
        for (i, &k) in self.q.iter().enumerate() {
            if !self.is_cos_sin(i) {
                out[i] = ours.get(k).copied().unwrap_or(f64::NAN);
            }
        }
        for c in &self.cos_sin {
            let theta = ours.get(c.ours).copied().unwrap_or(f64::NAN);
            if c.reference + 1 < out.len() {
                out[c.reference] = theta.cos();
                out[c.reference + 1] = theta.sin();
            }
        }
        out
    }

    /// A reference v-sized vector in our order.
    pub fn v_to_ours(&self, v: &[f64]) -> DVector<f64> {
        let mut out = DVector::zeros(self.v.len());
        for (i, &x) in v.iter().enumerate() {
            if let Some(slot) = self.v.get(i).and_then(|&k| out.get_mut(k)) {
                *slot = x;
            }
        }
        out
    }
}

/// The error of one quantity over all samples.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantityError {
    /// Quantity name (`rnea`, `M`, `frame_translation`, ...).
    pub name: &'static str,
    /// Largest `|ours - ref|`.
    pub max_abs_error: f64,
    /// Largest `|ours - ref| / (1 + |ref|)`.
    pub max_mixed_error: f64,
    /// Number of entries compared.
    pub entries: usize,
    /// Where the largest mixed error is (sample, entry).
    pub worst: String,
}

/// The comparison of a model with a reference file.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonReport {
    /// One entry per quantity, in a fixed order.
    pub quantities: Vec<QuantityError>,
}

impl ComparisonReport {
    /// The largest mixed error over all quantities (NaN if any comparison produced NaN).
    pub fn max_mixed_error(&self) -> f64 {
        self.quantities
            .iter()
            .map(|q| q.max_mixed_error)
            .fold(0.0, |m, e| {
                if e.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.max(e)
                }
            })
    }

    /// The quantity with this name.
    pub fn quantity(&self, name: &str) -> Option<&QuantityError> {
        self.quantities.iter().find(|q| q.name == name)
    }

    /// Whether every error is within `tolerance` (NaN never is).
    pub fn within(&self, tolerance: f64) -> bool {
        self.max_mixed_error() <= tolerance
    }
}

impl fmt::Display for ComparisonReport {
    /// One line per quantity: `quantity max_abs_error max_mixed_error`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for q in &self.quantities {
            writeln!(
                f,
                "{} {:.3e} {:.3e}",
                q.name, q.max_abs_error, q.max_mixed_error
            )?;
        }
        Ok(())
    }
}

/// Accumulates the errors of one quantity.
struct Accumulator {
    q: QuantityError,
}

impl Accumulator {
    fn new(name: &'static str) -> Self {
        Self {
            q: QuantityError {
                name,
                max_abs_error: 0.0,
                max_mixed_error: 0.0,
                entries: 0,
                worst: String::new(),
            },
        }
    }

    /// Adds one entry; a NaN on either side poisons the maximum.
    fn add(&mut self, ours: f64, reference: f64, at: impl FnOnce() -> String) {
        let abs = (ours - reference).abs();
        let mixed = abs / (1.0 + reference.abs());
        self.q.entries += 1;
        // Once NaN, the maximum stays NaN.
        if abs.is_nan() {
            self.q.max_abs_error = f64::NAN;
        } else if abs > self.q.max_abs_error {
            self.q.max_abs_error = abs;
        }
        if self.q.max_mixed_error.is_nan() {
            return;
        }
        if mixed.is_nan() || mixed > self.q.max_mixed_error {
            self.q.max_mixed_error = mixed;
            self.q.worst = at();
        }
    }
}

/// Our values for one sample, in our joint order.
struct Ours {
    rnea: DVector<f64>,
    nle: DVector<f64>,
    mass_matrix: DMatrix<f64>,
    aba: DVector<f64>,
    com: Vector3<f64>,
    kinetic_energy: f64,
    potential_energy: f64,
    q_next: DVector<f64>,
    /// Per reference frame name: (translation, rotation).
    placements: Vec<(Vector3<f64>, Matrix3<f64>)>,
    /// Per reference jacobian frame: 6 × nv.
    jacobians: Vec<DMatrix<f64>>,
}

/// Reads entry `i` of a vector of ours, or says which one is missing (the map is checked, so this is a guard
/// against panics, not an expected path).
fn get(v: &DVector<f64>, i: usize, what: &str) -> Result<f64, RobotError> {
    v.get(i).copied().ok_or_else(|| {
        bad(format!(
            "{what}: index {i} is out of range (size {})",
            v.len()
        ))
    })
}

/// Entry `(i, j)` of a matrix of ours (see [`get`]).
fn get2(m: &DMatrix<f64>, i: usize, j: usize, what: &str) -> Result<f64, RobotError> {
    m.get((i, j)).copied().ok_or_else(|| {
        bad(format!(
            "{what}: index ({i}, {j}) is out of range ({} x {})",
            m.nrows(),
            m.ncols()
        ))
    })
}

/// Compares `model` with every sample of `reference`: rnea, nle, M, aba, com, total mass, kinetic and
/// potential energy, `integrate(q, 0.01 v)`, frame translations and rotations, LOCAL_WORLD_ALIGNED Jacobians.
///
/// Every joint kind of the model is handled: free flyers (the quaternion of `q_next` is compared up to sign,
/// q and -q being the same rotation), revolute, prismatic and continuous joints (Pinocchio's `(cos θ, sin θ)`
/// read as `θ = atan2(sin θ, cos θ)`, `q_next` compared as `(cos, sin)`; their position limits, ±1.01 on
/// cos and sin in Pinocchio, are not compared), fixed bases, including a URDF root link named `world`. A
/// mismatch of joints, sizes or frames, or a `(cos, sin)` pair that is not of unit norm, is a
/// [`RobotError::Reference`]; nothing panics.
pub fn compare(model: &Model, reference: &Reference) -> Result<ComparisonReport, RobotError> {
    let map = IndexMap::new(model, reference)?;
    let frame_ids = reference
        .frames
        .iter()
        .map(|n| {
            model
                .frame_id(n)
                .ok_or_else(|| bad(format!("frame `{n}` of the file is not in the model")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let jacobian_ids = reference
        .jacobian_frames
        .iter()
        .map(|n| {
            model
                .frame_id(n)
                .ok_or_else(|| bad(format!("jacobian frame `{n}` is not in the model")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The file's quaternion of every free flyer (the world placeholder is not one).
    let quaternions: Vec<usize> = model
        .joints()
        .iter()
        .skip(1)
        .filter(|j| j.jtype == hd::JointType::FreeFlyer)
        .filter_map(|j| map.q.iter().position(|&i| i == j.idx_q).map(|r| r + 3))
        .filter(|&r| r + 4 <= reference.nq)
        .collect();
    let names = [
        "rnea",
        "nle",
        "M",
        "aba",
        "com",
        "total_mass",
        "kinetic_energy",
        "potential_energy",
        "q_next",
        "frame_translation",
        "frame_rotation",
        "jacobian",
        "position_limits",
    ];
    let mut acc: Vec<Accumulator> = names.iter().map(|n| Accumulator::new(n)).collect();
    let mut data = Data::new(model);
    for (s, sample) in reference.samples.iter().enumerate() {
        // Continuous joints: the file's (cos, sin) must be a rotation.
        for c in &map.cos_sin {
            let (cos, sin) = (sample.q[c.reference], sample.q[c.reference + 1]);
            let norm = cos.hypot(sin);
            // NaN fails too.
            if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > 1e-6 {
                return Err(bad(format!(
                    "sample {s}: continuous joint `{}` has (cos, sin) = ({cos}, {sin}), of norm {norm}, not 1",
                    c.joint
                )));
            }
        }
        let ours = evaluate(model, &mut data, &map, sample, &frame_ids, &jacobian_ids)?;
        // Joint-space vectors and the mass matrix, through the index map.
        for (k, (ov, rv)) in [
            (&ours.rnea, &sample.rnea),
            (&ours.nle, &sample.nle),
            (&ours.aba, &sample.aba),
        ]
        .into_iter()
        .enumerate()
        {
            let a = &mut acc[[0, 1, 3][k]];
            for (i, &r) in rv.iter().enumerate() {
                a.add(get(ov, map.v[i], names[[0, 1, 3][k]])?, r, || {
                    format!("sample {s}, v[{i}]")
                });
            }
        }
        for (i, row) in sample.mass_matrix.iter().enumerate() {
            for (j, &r) in row.iter().enumerate() {
                acc[2].add(get2(&ours.mass_matrix, map.v[i], map.v[j], "M")?, r, || {
                    format!("sample {s}, M[{i}][{j}]")
                });
            }
        }
        // Centre of mass, masses, energies.
        for k in 0..3 {
            acc[4].add(ours.com[k], sample.com[k], || {
                format!("sample {s}, com[{k}]")
            });
        }
        acc[5].add(model.total_mass(), sample.total_mass, || {
            format!("sample {s}")
        });
        acc[6].add(ours.kinetic_energy, sample.kinetic_energy, || {
            format!("sample {s}")
        });
        acc[7].add(ours.potential_energy, sample.potential_energy, || {
            format!("sample {s}")
        });
        // Integration, in the file's layout, with each quaternion's sign aligned.
        let mut q_next = map.q_to_reference(ours.q_next.as_slice());
        for &r in &quaternions {
            let dot: f64 = (0..4).map(|k| q_next[r + k] * sample.q_next[r + k]).sum();
            if dot < 0.0 {
                for k in 0..4 {
                    q_next[r + k] = -q_next[r + k];
                }
            }
        }
        for (i, (&o, &r)) in q_next.iter().zip(&sample.q_next).enumerate() {
            acc[8].add(o, r, || format!("sample {s}, q_next[{i}]"));
        }
        // Frames.
        for (f, name) in reference.frames.iter().enumerate() {
            let Some(p) = sample.frame_placements.get(name) else {
                return Err(bad(format!(
                    "sample {s} has no placement of frame `{name}`"
                )));
            };
            let (t, r) = &ours.placements[f];
            for k in 0..3 {
                acc[9].add(t[k], p.translation[k], || {
                    format!("sample {s}, {name} translation[{k}]")
                });
                for l in 0..3 {
                    acc[10].add(r[(k, l)], p.rotation[k][l], || {
                        format!("sample {s}, {name} rotation[{k}][{l}]")
                    });
                }
            }
        }
        for (f, name) in reference.jacobian_frames.iter().enumerate() {
            let Some(jr) = sample.jacobians.get(name) else {
                return Err(bad(format!("sample {s} has no jacobian of frame `{name}`")));
            };
            for (row, values) in jr.iter().enumerate() {
                for (col, &r) in values.iter().enumerate() {
                    let o = get2(&ours.jacobians[f], row, map.v[col], "jacobian")?;
                    acc[11].add(o, r, || format!("sample {s}, J_{name}[{row}][{col}]"));
                }
            }
        }
    }
    // Position limits of the joints (Pinocchio writes ±f64::MAX for unbounded coordinates: skipped; the
    // (cos, sin) of continuous joints have no counterpart in the angle: skipped).
    let lower = model.lower_position_limit();
    let upper = model.upper_position_limit();
    for (i, (&rl, &ru)) in reference
        .lower_position_limit
        .iter()
        .zip(&reference.upper_position_limit)
        .enumerate()
    {
        if map.is_cos_sin(i) {
            continue;
        }
        if rl.abs() < 1e300 {
            acc[12].add(get(lower, map.q[i], "lower limits")?, rl, || {
                format!("lower[{i}]")
            });
        }
        if ru.abs() < 1e300 {
            acc[12].add(get(upper, map.q[i], "upper limits")?, ru, || {
                format!("upper[{i}]")
            });
        }
    }
    Ok(ComparisonReport {
        quantities: acc.into_iter().map(|a| a.q).collect(),
    })
}

/// Runs our algorithms on one sample (inputs mapped into our joint order).
fn evaluate(
    model: &Model,
    data: &mut Data,
    map: &IndexMap,
    sample: &Sample,
    frame_ids: &[FrameId],
    jacobian_ids: &[FrameId],
) -> Result<Ours, RobotError> {
    let q = map.q_to_ours(&sample.q);
    let v = map.v_to_ours(&sample.v);
    let a = map.v_to_ours(&sample.a);
    let tau = map.v_to_ours(&sample.tau);
    let (q, v, a, tau) = (q.as_slice(), v.as_slice(), a.as_slice(), tau.as_slice());
    // Inverse and forward dynamics, mass matrix.
    hd::rnea(model, data, q, v, a)?;
    let rnea = data.tau.clone();
    hd::nonlinear_effects(model, data, q, v)?;
    let nle = data.nle.clone();
    hd::crba(model, data, q)?;
    let mass_matrix = data.mass_matrix.clone();
    hd::aba(model, data, q, v, tau)?;
    let aba = data.ddq.clone();
    // Centre of mass and energies.
    hd::center_of_mass(model, data, q)?;
    let com = data.com;
    let kinetic_energy = hd::kinetic_energy(model, data, q, v)?;
    let potential_energy = hd::potential_energy(model, data, q)?;
    // One integration step of 0.01 s.
    let dv: Vec<f64> = v.iter().map(|x| 0.01 * x).collect();
    let mut q_next = DVector::zeros(model.nq);
    hd::integrate(model, q, &dv, q_next.as_mut_slice())?;
    // Frame placements and Jacobians.
    hd::frames_forward_kinematics(model, data, q)?;
    let placements = frame_ids
        .iter()
        .map(|f| {
            let m = &data.world_from_frame[f.0];
            (m.translation, m.rotation)
        })
        .collect();
    let mut jacobians = Vec::with_capacity(jacobian_ids.len());
    for &f in jacobian_ids {
        hd::frame_jacobian(model, data, q, f, hd::ReferenceFrame::LocalWorldAligned)?;
        jacobians.push(DMatrix::from_fn(6, model.nv, |r, c| {
            data.frame_jacobian[(r, c)]
        }));
    }
    Ok(Ours {
        rnea,
        nle,
        mass_matrix,
        aba,
        com,
        kinetic_energy,
        potential_energy,
        q_next,
        placements,
        jacobians,
    })
}
