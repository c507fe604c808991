//! Serde settings of a motion library.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::MotionError;

/// Joint-velocity bound (rad/s) for a joint whose robot description gives no velocity limit (ours; fast human
/// arm motions stay below it, a retargeting glitch jumps far above it).
pub const FALLBACK_VELOCITY_LIMIT: f64 = 15.0;

/// Where arm motions come from and how they are filtered and played. The joint-limit margin is the
/// environment's [`ReferenceConfig::limit_margin`](crate::env::ReferenceConfig::limit_margin), so clips and the
/// built-in sinusoids keep the same distance from the limits; the static-pose probability is
/// [`ReferenceConfig::static_probability`](crate::env::ReferenceConfig::static_probability) for both too.
///
/// In `env_config.json`: `"motions": {"path": "data/lafan_g1"}` (every other field has a default), or
/// `"motions": null` for the built-in sinusoids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    /// A motion file (`.csv` or `.npz`), or a folder searched recursively for them (hidden entries skipped).
    pub path: PathBuf,
    /// What the reference does after a clip's last frame.
    pub playback: Playback,
    /// How an episode picks its clip.
    pub sampling: ClipSampling,
    /// Frame rate of named-column CSV files that state none with a `# fps: N` line; `None`: such files are an
    /// error.
    pub csv_fps: Option<f64>,
    /// Frame rate of the LAFAN1-retargeting CSVs (Unitree's: 30).
    pub lafan_fps: f64,
    /// The feasibility filter.
    pub filter: FeasibilityConfig,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            path: PathBuf::new(),
            playback: Playback::default(),
            sampling: ClipSampling::default(),
            csv_fps: None,
            lafan_fps: super::LAFAN_FPS,
            filter: FeasibilityConfig::default(),
        }
    }
}

impl MotionConfig {
    /// The default settings for the motions at `path`.
    ///
    /// ```
    /// let m = hafo::motion::MotionConfig::new("data/lafan_g1");
    /// assert_eq!(m.lafan_fps, 30.0);
    /// assert_eq!(m.playback, hafo::motion::Playback::Hold);
    /// ```
    #[must_use]
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            ..Self::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`MotionError::InvalidConfig`] naming the first bad field.
    pub fn validate(&self) -> Result<(), MotionError> {
        let bad = |field, value: String, reason| MotionError::InvalidConfig {
            field,
            value,
            reason,
        };
        if self.path.as_os_str().is_empty() {
            return Err(bad("motions.path", "\"\"".into(), "needs a file or folder"));
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        if let Some(f) = self.csv_fps.filter(|f| !positive(*f)) {
            return Err(bad(
                "motions.csv_fps",
                f.to_string(),
                "must be finite and > 0",
            ));
        }
        if !positive(self.lafan_fps) {
            return Err(bad(
                "motions.lafan_fps",
                self.lafan_fps.to_string(),
                "must be finite and > 0",
            ));
        }
        let f = &self.filter;
        for (field, x) in [
            ("motions.filter.limit_tolerance", f.limit_tolerance),
            (
                "motions.filter.fallback_velocity_limit",
                f.fallback_velocity_limit,
            ),
            ("motions.filter.torso_tolerance", f.torso_tolerance),
            ("motions.filter.min_segment_s", f.min_segment_s),
        ] {
            if !non_negative(x) {
                return Err(bad(field, x.to_string(), "must be finite and >= 0"));
            }
        }
        if let Some(v) = f.max_joint_velocity.filter(|v| !positive(*v)) {
            return Err(bad(
                "motions.filter.max_joint_velocity",
                v.to_string(),
                "must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// What the reference does once the episode runs past its clip's last frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Playback {
    /// Hold the last frame (velocity 0). Default: retargeted clips are not cyclic, so looping would jump.
    #[default]
    Hold,
    /// Start the clip again from its first frame (a jump unless the clip is cyclic).
    Loop,
}

/// How an episode draws its clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ClipSampling {
    /// With probability proportional to the clip's duration: every second of the library is equally likely,
    /// however the filter cut the files into clips. Default.
    #[default]
    ByDuration,
    /// Every clip equally likely.
    Uniform,
}

/// The feasibility filter (see the module docs for the order of the checks). Positions between the
/// margin-shrunk limits and the limits are clamped; everything else that fails is cut out of its clip, and
/// what remains is kept as clips of at least `min_segment_s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FeasibilityConfig {
    /// A frame with a joint further than this beyond the robot's joint limits is dropped (rad); closer ones
    /// are clamped into the margin-shrunk limits like every other sample. Ours: 0.05 rad.
    pub limit_tolerance: f64,
    /// One joint-velocity bound for every joint (rad/s); `None`: each joint's velocity limit from the robot
    /// description (the G1's: 37 rad/s, wrist pitch and yaw 22 rad/s), `fallback_velocity_limit` where it has
    /// none.
    pub max_joint_velocity: Option<f64>,
    /// Bound for joints without a velocity limit in the robot description (rad/s). Default
    /// [`FALLBACK_VELOCITY_LIMIT`].
    pub fallback_velocity_limit: f64,
    /// Drop frames that put a hand or wrist inside the torso.
    pub torso_check: bool,
    /// Penetration (m) of a hand or wrist sphere into the torso box tolerated before the frame is dropped.
    /// Ours: 0.01 m.
    pub torso_tolerance: f64,
    /// Feasible stretches shorter than this are dropped (s). Ours: 1 s.
    pub min_segment_s: f64,
}

impl Default for FeasibilityConfig {
    fn default() -> Self {
        Self {
            limit_tolerance: 0.05,
            max_joint_velocity: None,
            fallback_velocity_limit: FALLBACK_VELOCITY_LIMIT,
            torso_check: true,
            torso_tolerance: 0.01,
            min_segment_s: 1.0,
        }
    }
}
