//! The evaluation report: the paper's simulation protocols ([`crate::eval`]) run on one or more policies and
//! shown the way the paper shows them, as `report.md` with markdown tables beside the paper's own numbers and
//! PNG figures drawn with plotters.
//!
//! * **Table 1** (hand loads of 10, 30 and 50 N on each hand): `E_upper` and `E_vel`, and the episodes that fell,
//!   one column per policy, then one per method of the paper's Table 1 ([`PAPER_TABLE1`]).
//! * **Table 2** (suspension): `Δa` and `E_upper`, likewise beside [`PAPER_TABLE2`].
//! * **Figure 4** (thrusts): the largest thrust survived per direction, sustained and for 1 s, as a table and as
//!   a polar plot. The paper prints Figure 4 as a picture without numbers ([`PAPER_FIGURE4`]).
//! * Bar charts per protocol (a bar per policy; in greys the paper's HAFO and the paper's row of each variant
//!   evaluated, [`paper_method`]), and one episode's traces per policy
//!   (pelvis height, spring force, hand forces, arm tracking error; [`EpisodeTrace`]).
//!
//! [`evaluate`] runs the protocols on a controller and prints what `evaluate_g1` prints; [`ReportWriter`]
//! writes the report of any number of [`PolicyResults`] (a column each). `examples/evaluate_g1.rs --report DIR`
//! is the command line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use thiserror::Error;

use crate::error::HafoError;
use crate::eval::{
    hand_loads, hand_loads_traced, suspension_traced, thrust_tolerance, CaseResult, Controller,
    DirectionResult, EpisodeTrace, EvalConfig, HandForceDirection, MeanStd, ThrustMode,
};
use crate::plot::{register_font, PlotError, FONT_FAMILY};

/// A number the paper prints: mean ± std, or `None` where it prints "/" (the task failed).
pub type PaperCell = Option<(f64, f64)>;

/// One method (row) of the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable1Row {
    /// The method as the paper names it.
    pub method: &'static str,
    /// `E_upper` (rad) at [`PAPER_HAND_LOADS_N`].
    pub e_upper: [PaperCell; 3],
    /// `E_vel` (the paper's `E_tracking^root`) at [`PAPER_HAND_LOADS_N`].
    pub e_vel: [PaperCell; 3],
}

/// One method (row) of the paper's Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable2Row {
    /// The method as the paper names it.
    pub method: &'static str,
    /// Action smoothness `Δa`.
    pub delta_a: (f64, f64),
    /// `E_upper` (rad).
    pub e_upper: (f64, f64),
}

/// The hand loads of the paper's Table 1 columns (N per hand). The caption names them N-Force 10 N, S-Force
/// 30 N and M-Force 50 N while the table header reads S-, N-, L-Force; we read the columns in increasing order.
pub const PAPER_HAND_LOADS_N: [f64; 3] = [10.0, 30.0, 50.0];

/// The paper's Table 1, as printed (HAFO paper, "Policy Tracking Performance Evaluation"; MuJoCo sim2sim).
pub const PAPER_TABLE1: [PaperTable1Row; 5] = [
    PaperTable1Row {
        method: "HAFO",
        e_upper: [Some((0.22, 0.04)), Some((0.41, 0.03)), Some((0.46, 0.04))],
        e_vel: [Some((0.33, 0.02)), Some((0.48, 0.03)), Some((0.53, 0.05))],
    },
    PaperTable1Row {
        method: "upper-OL-lower-RL",
        e_upper: [Some((0.36, 0.03)), Some((0.74, 0.04)), Some((1.23, 0.07))],
        e_vel: [Some((0.32, 0.04)), Some((0.53, 0.10)), Some((1.52, 0.22))],
    },
    PaperTable1Row {
        method: "upper-FIX-lower-RL",
        e_upper: [Some((0.55, 0.06)), None, None],
        e_vel: [Some((0.52, 0.09)), None, None],
    },
    PaperTable1Row {
        method: "HAFO w.o. DA",
        e_upper: [Some((0.34, 0.08)), Some((0.66, 0.11)), Some((1.32, 0.17))],
        e_vel: [Some((0.50, 0.02)), Some((0.55, 0.03)), Some((0.77, 0.07))],
    },
    PaperTable1Row {
        method: "HAFO w.o. Force",
        e_upper: [Some((0.42, 0.03)), Some((0.60, 0.03)), Some((1.36, 0.11))],
        e_vel: [Some((0.36, 0.03)), Some((0.54, 0.08)), Some((0.92, 0.06))],
    },
];

/// The paper's Table 2, as printed (action smoothness and upper-body tracking under rope suspension; the text
/// swaps HAFO's two numbers, the table is used here).
pub const PAPER_TABLE2: [PaperTable2Row; 5] = [
    PaperTable2Row {
        method: "HAFO",
        delta_a: (0.38, 0.16),
        e_upper: (0.20, 0.04),
    },
    PaperTable2Row {
        method: "upper-OL-lower-RL",
        delta_a: (2.49, 2.38),
        e_upper: (0.27, 0.11),
    },
    PaperTable2Row {
        method: "upper-FIX-lower-RL",
        delta_a: (5.66, 4.50),
        e_upper: (0.29, 0.15),
    },
    PaperTable2Row {
        method: "HAFO w.o. DA",
        delta_a: (1.60, 0.49),
        e_upper: (0.27, 0.24),
    },
    PaperTable2Row {
        method: "HAFO w.o. Force",
        delta_a: (4.52, 1.77),
        e_upper: (1.16, 0.66),
    },
];

/// What the paper says of Figure 4 (it prints the figure without numbers).
pub const PAPER_FIGURE4: &str = "The paper prints Figure 4 (sustained and one-second thrusts from eight \
horizontal directions, increased until the robot loses stability) as a picture without numbers; its text says \
only that HAFO tolerates larger thrusts than HAFO w.o. Force and the baseline in most directions. Its Figure 3 \
(e, f) shows HAFO recovering from a 250 N thrust lasting 0.2 s, lateral and longitudinal.";

/// Errors of the report.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The report folder cannot be created, or a file in it written.
    #[error("report {path}: {reason}")]
    Io {
        /// The folder or file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// A figure could not be drawn (or the font loaded).
    #[error(transparent)]
    Plot(#[from] PlotError),
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Which protocols to run, with their settings (the defaults are `evaluate_g1`'s and the paper's).
#[derive(Debug, Clone, PartialEq)]
pub struct Protocols {
    /// Table 1: hand loads.
    pub hand_loads: bool,
    /// The Table 1 set-up at 0 N (no external force at all).
    pub no_force: bool,
    /// Table 2: suspension.
    pub suspension: bool,
    /// Figure 4: thrusts.
    pub thrust: bool,
    /// Table 1 magnitudes (N per hand).
    pub hand_load_magnitudes: Vec<f64>,
    /// Table 1 force direction.
    pub hand_force_direction: HandForceDirection,
    /// Figure 4: equally spaced horizontal directions.
    pub thrust_directions: usize,
    /// Figure 4: increasing magnitudes tried in each direction (N).
    pub thrust_magnitudes: Vec<f64>,
    /// Figure 4: duration of the transient thrust (s).
    pub transient_s: f64,
    /// The environment whose episodes are traced (hand loads and suspension).
    pub trace_env: usize,
}

impl Default for Protocols {
    fn default() -> Self {
        Self {
            hand_loads: true,
            no_force: false,
            suspension: true,
            thrust: true,
            hand_load_magnitudes: PAPER_HAND_LOADS_N.to_vec(),
            hand_force_direction: HandForceDirection::Down,
            thrust_directions: 8,
            thrust_magnitudes: (1..=12).map(|k| 25.0 * f64::from(k)).collect(),
            transient_s: 1.0,
            trace_env: 0,
        }
    }
}

impl Protocols {
    /// The protocols `evaluate_g1 --protocol NAME` runs: `hand-loads`, `suspension`, `thrust`, `none` (no
    /// external force) or `all` (the first three).
    ///
    /// # Errors
    /// [`HafoError::InvalidConfig`] for another name.
    pub fn named(name: &str) -> Result<Self, HafoError> {
        let only = |h: bool, n: bool, s: bool, t: bool| Self {
            hand_loads: h,
            no_force: n,
            suspension: s,
            thrust: t,
            ..Self::default()
        };
        Ok(match name {
            "all" => only(true, false, true, true),
            "hand-loads" => only(true, false, false, false),
            "none" => only(false, true, false, false),
            "suspension" => only(false, false, true, false),
            "thrust" => only(false, false, false, true),
            other => {
                return Err(HafoError::InvalidConfig {
                    field: "protocol",
                    value: other.into(),
                    reason: "use hand-loads, suspension, thrust, none or all",
                })
            }
        })
    }
}

/// Figure 4's results of one policy.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrustResults {
    /// The magnitudes tried (N).
    pub magnitudes: Vec<f64>,
    /// Sustained thrusts, per direction.
    pub sustained: Vec<DirectionResult>,
    /// Transient thrusts, per direction.
    pub transient: Vec<DirectionResult>,
    /// Duration of the transient thrusts (s).
    pub transient_s: f64,
}

/// Everything the report shows of one policy (a column of every table).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolicyResults {
    /// Column name (see [`policy_name`]).
    pub name: String,
    /// Where the policy came from (its `policy.json`, or the zero-action baseline).
    pub source: String,
    /// The variant its `policy.json` records (`train_g1 --variant`; see [`policy_variant`]), which picks the
    /// paper's row it is compared with ([`paper_method`]).
    pub variant: Option<String>,
    /// Further lines about the policy (environment configuration, arm motions).
    pub notes: Vec<String>,
    /// Table 1 cases (empty if not run).
    pub hand_loads: Vec<(f64, CaseResult)>,
    /// The Table 1 set-up without force (`--protocol none`).
    pub no_force: Option<CaseResult>,
    /// Table 2.
    pub suspension: Option<CaseResult>,
    /// Figure 4.
    pub thrust: Option<ThrustResults>,
    /// One traced episode per hand load.
    pub hand_load_traces: Vec<(f64, EpisodeTrace)>,
    /// One traced suspension episode.
    pub suspension_trace: Option<EpisodeTrace>,
}

/// `mean±std` (3 decimals), or `n/a` when no episode reached the measured window.
#[must_use]
pub fn stat(s: &MeanStd) -> String {
    if s.count == 0 {
        "n/a".into()
    } else {
        format!("{:.3}±{:.3}", s.mean, s.std)
    }
}

/// The line `evaluate_g1` prints for a case: `protocol case e_upper_rad=… e_vel=… delta_a=… fell=…
/// fall_time_s=… episodes=…`.
#[must_use]
pub fn case_line(protocol: &str, case: &str, r: &CaseResult) -> String {
    format!(
        "{protocol} {case} e_upper_rad={} e_vel={} delta_a={} fell={:.2} fall_time_s={} episodes={}",
        stat(&r.e_upper),
        stat(&r.e_vel),
        stat(&r.action_rate),
        r.fall_fraction,
        stat(&r.fall_time),
        r.episodes.len()
    )
}

/// The line `evaluate_g1` prints for a Figure 4 mode.
#[must_use]
pub fn thrust_line(mode: &str, res: &[DirectionResult], magnitudes: usize) -> String {
    let cells: Vec<String> = res
        .iter()
        .map(|d| format!("{:.0}deg={:.0}N", d.direction_deg, d.max_survived_n))
        .collect();
    let early: usize = res.iter().map(|d| d.fell_before_thrust).sum();
    format!(
        "figure4 {mode} max_survived {} fell_before_thrust={early}/{}",
        cells.join(" "),
        res.len() * magnitudes
    )
}

/// Runs `protocols` on `controller`, passing each result line to `progress` as soon as it is known, and
/// traces environment `protocols.trace_env` of every hand-load case and of the suspension.
///
/// # Errors
/// Whatever the protocols return ([`crate::eval`]).
pub fn evaluate(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    protocols: &Protocols,
    name: &str,
    source: &str,
    mut progress: impl FnMut(&str),
) -> Result<PolicyResults, HafoError> {
    let mut out = PolicyResults {
        name: name.into(),
        source: source.into(),
        ..PolicyResults::default()
    };
    if protocols.hand_loads {
        for (f, r, t) in hand_loads_traced(
            controller,
            cfg,
            &protocols.hand_load_magnitudes,
            protocols.hand_force_direction,
            protocols.trace_env,
        )? {
            progress(&case_line("table1", &format!("hand_force_{f}N"), &r));
            out.hand_loads.push((f, r));
            out.hand_load_traces.push((f, t));
        }
    }
    if protocols.no_force {
        // No external force at all: the Table 1 set-up at 0 N (what the policy does on its own).
        if let Some((_, r)) = hand_loads(controller, cfg, &[0.0], HandForceDirection::Down)?
            .into_iter()
            .next()
        {
            progress(&case_line("none", "no_force", &r));
            out.no_force = Some(r);
        }
    }
    if protocols.suspension {
        let (r, t) = suspension_traced(controller, cfg, protocols.trace_env)?;
        progress(&case_line("table2", "suspension", &r));
        out.suspension = Some(r);
        out.suspension_trace = Some(t);
    }
    if protocols.thrust {
        let m = &protocols.thrust_magnitudes;
        let d = protocols.thrust_directions;
        let sustained = thrust_tolerance(controller, cfg, d, m, ThrustMode::Sustained)?;
        progress(&thrust_line("sustained", &sustained, m.len()));
        let transient = thrust_tolerance(
            controller,
            cfg,
            d,
            m,
            ThrustMode::Transient(protocols.transient_s),
        )?;
        progress(&thrust_line(
            &format!("transient_{}s", protocols.transient_s),
            &transient,
            m.len(),
        ));
        out.thrust = Some(ThrustResults {
            magnitudes: m.clone(),
            sustained,
            transient,
            transient_s: protocols.transient_s,
        });
    }
    Ok(out)
}

/// The `variant` field of the policy export at `policy_json` (`None` if absent, empty or unreadable).
#[must_use]
pub fn policy_variant(policy_json: &Path) -> Option<String> {
    std::fs::read_to_string(policy_json)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["variant"].as_str().map(str::to_string))
        .filter(|v| !v.trim().is_empty())
}

/// The column name of the policy at `policy_json`: its `variant` field if it has one, else the name of its
/// folder, else the file's stem.
#[must_use]
pub fn policy_name(policy_json: &Path) -> String {
    policy_variant(policy_json)
        .or_else(|| {
            policy_json
                .parent()
                .and_then(Path::file_name)
                .map(|n| n.to_string_lossy().into_owned())
        })
        .or_else(|| {
            policy_json
                .file_stem()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "policy".into())
}

/// The method (row) of the paper's Tables 1 and 2 that a policy of this variant reproduces: `train_g1
/// --variant`'s names (`hafo`, `wo-da`, `wo-force`, `upper-fix`, `upper-ol`) or the paper's own, in any case
/// and with `_` for `-`; `None` for anything else (a policy without a variant, the zero-action baseline).
#[must_use]
pub fn paper_method(variant: &str) -> Option<&'static str> {
    let key: String = variant
        .trim()
        .to_ascii_lowercase()
        .chars()
        .map(|c| if c == '_' { '-' } else { c })
        .collect();
    let method = match key.as_str() {
        "hafo" | "hafo (ours)" => "HAFO",
        "wo-da" | "w.o.-da" | "hafo w.o. da" | "hafo-wo-da" => "HAFO w.o. DA",
        "wo-force" | "w.o.-force" | "hafo w.o. force" | "hafo-w/o-force" | "hafo-wo-force" => {
            "HAFO w.o. Force"
        }
        "upper-fix" | "upper-fix-lower-rl" => "upper-FIX-lower-RL",
        "upper-ol" | "upper-ol-lower-rl" => "upper-OL-lower-RL",
        _ => return None,
    };
    Some(method)
}

/// Makes names unique by appending ` (2)`, ` (3)`... to repeats.
pub fn make_unique(names: &mut [String]) {
    for i in 1..names.len() {
        let mut k = 2;
        let base = names[i].clone();
        while names[..i].contains(&names[i]) {
            names[i] = format!("{base} ({k})");
            k += 1;
        }
    }
}

/// A command line as a shell would take it back (arguments with special characters single-quoted).
#[must_use]
pub fn shell_command<S: AsRef<str>>(args: &[S]) -> String {
    args.iter()
        .map(|a| {
            let a = a.as_ref();
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
            if plain {
                a.to_string()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The git commit of the checkout at `repo` (with ` (uncommitted changes)` when tracked files differ), or
/// `None` if git or the checkout is not there.
#[must_use]
pub fn git_commit(repo: &Path) -> Option<String> {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(repo)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let head = git(&["rev-parse", "HEAD"]).filter(|h| !h.is_empty())?;
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    Some(if dirty {
        format!("{head} (uncommitted changes)")
    } else {
        head
    })
}

/// What the report says about how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSettings {
    /// The command that made it.
    pub command: String,
    /// The commit of the code (see [`git_commit`]).
    pub commit: Option<String>,
    /// The protocol settings (the environment configuration in it is per policy and not shown).
    pub eval: EvalConfig,
    /// The protocols run.
    pub protocols: Protocols,
}

/// A paper cell: `mean±std` (2 decimals, as printed) or the paper's `/`.
fn paper_cell(c: PaperCell) -> String {
    match c {
        Some((m, s)) => format!("{m:.2}±{s:.2}"),
        None => "/".into(),
    }
}

/// Our cell: `mean±std` (3 decimals), or `/` when no episode reached the measured window (all fell), as the
/// paper marks a failed task.
fn our_cell(s: &MeanStd) -> String {
    if s.count == 0 {
        "/".into()
    } else {
        format!("{:.3}±{:.3}", s.mean, s.std)
    }
}

fn fell_cell(r: &CaseResult) -> String {
    let fell = r.episodes.iter().filter(|e| e.fell_at_s.is_some()).count();
    format!("{fell}/{}", r.episodes.len())
}

/// A markdown table: a header row, the separator, the rows (`|` in cells escaped).
fn markdown_table(header: &[String], rows: &[Vec<String>]) -> String {
    let line = |cells: &[String]| {
        let escaped: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        format!("| {} |\n", escaped.join(" | "))
    };
    let mut s = line(header);
    s += &format!("|{}\n", "---|".repeat(header.len()));
    for r in rows {
        s += &line(r.as_slice());
    }
    s
}

fn load_label(f: f64) -> String {
    if f == 0.0 {
        "0 N (no force)".into()
    } else {
        format!("{f} N")
    }
}

/// Table 1 as markdown: a row per metric and hand load, a column per policy, then the paper's methods.
#[must_use]
pub fn table1_markdown(policies: &[PolicyResults]) -> String {
    let case = |p: &PolicyResults, f: f64| -> Option<CaseResult> {
        if f == 0.0 {
            if let Some(r) = &p.no_force {
                return Some(r.clone());
            }
        }
        p.hand_loads
            .iter()
            .find(|(g, _)| *g == f)
            .map(|(_, r)| r.clone())
    };
    let mut loads: Vec<f64> = policies
        .iter()
        .flat_map(|p| {
            p.hand_loads
                .iter()
                .map(|(f, _)| *f)
                .chain(p.no_force.as_ref().map(|_| 0.0))
        })
        .collect();
    loads.sort_by(f64::total_cmp);
    loads.dedup();
    let mut header = vec!["Table 1: hand loads".to_string()];
    header.extend(policies.iter().map(|p| p.name.clone()));
    header.extend(PAPER_TABLE1.iter().map(|r| format!("{} (paper)", r.method)));
    let paper_index = |f: f64| PAPER_HAND_LOADS_N.iter().position(|&g| g == f);
    let mut rows = Vec::new();
    type Pick = fn(&CaseResult) -> String;
    type PaperPick = fn(&PaperTable1Row, usize) -> String;
    let metrics: [(&str, Pick, PaperPick); 3] = [
        (
            "E_upper (rad)",
            |r| our_cell(&r.e_upper),
            |p, k| paper_cell(p.e_upper[k]),
        ),
        (
            "E_vel (m/s)",
            |r| our_cell(&r.e_vel),
            |p, k| paper_cell(p.e_vel[k]),
        ),
        ("episodes fell", fell_cell, |_, _| "—".into()),
    ];
    for (metric, ours, paper) in metrics {
        for &f in &loads {
            let mut row = vec![format!("{metric}, {}", load_label(f))];
            row.extend(
                policies
                    .iter()
                    .map(|p| case(p, f).map_or("not run".into(), |r| ours(&r))),
            );
            row.extend(
                PAPER_TABLE1
                    .iter()
                    .map(|m| paper_index(f).map_or("—".into(), |k| paper(m, k))),
            );
            rows.push(row);
        }
    }
    markdown_table(&header, &rows)
}

/// Table 2 as markdown: `Δa`, `E_upper` and the falls under suspension, a column per policy, then the paper's
/// methods.
#[must_use]
pub fn table2_markdown(policies: &[PolicyResults]) -> String {
    let mut header = vec!["Table 2: suspension".to_string()];
    header.extend(policies.iter().map(|p| p.name.clone()));
    header.extend(PAPER_TABLE2.iter().map(|r| format!("{} (paper)", r.method)));
    type Pick = fn(&CaseResult) -> String;
    type PaperPick = fn(&PaperTable2Row) -> String;
    let metrics: [(&str, Pick, PaperPick); 3] = [
        (
            "Δa (action units)",
            |r| our_cell(&r.action_rate),
            |p| paper_cell(Some(p.delta_a)),
        ),
        (
            "E_upper (rad)",
            |r| our_cell(&r.e_upper),
            |p| paper_cell(Some(p.e_upper)),
        ),
        ("episodes fell", fell_cell, |_| "—".into()),
    ];
    let rows: Vec<Vec<String>> = metrics
        .iter()
        .map(|(metric, ours, paper)| {
            let mut row = vec![(*metric).to_string()];
            row.extend(
                policies
                    .iter()
                    .map(|p| p.suspension.as_ref().map_or("not run".into(), ours)),
            );
            row.extend(PAPER_TABLE2.iter().map(paper));
            row
        })
        .collect();
    markdown_table(&header, &rows)
}

/// A direction's name: the angle and, on the compass points, where the thrust pushes the robot.
fn direction_label(deg: f64) -> String {
    let word = match deg.round() as i64 {
        0 => " (+x: pushes forward)",
        45 => " (forward-left)",
        90 => " (+y: pushes left)",
        135 => " (back-left)",
        180 => " (−x: pushes back)",
        225 => " (back-right)",
        270 => " (−y: pushes right)",
        315 => " (forward-right)",
        _ => "",
    };
    format!("{deg:.0}°{word}")
}

/// The Figure 4 table: a row per direction (then mean, smallest, and the episodes that fell before the thrust),
/// two columns per policy (sustained, transient).
#[must_use]
pub fn thrust_markdown(policies: &[PolicyResults]) -> String {
    let mut header = vec!["Figure 4: largest thrust survived (N)".to_string()];
    for p in policies {
        let t = p.thrust.as_ref().map_or(1.0, |t| t.transient_s);
        header.push(format!("{} sustained", p.name));
        header.push(format!("{} {t} s", p.name));
    }
    let directions: Vec<f64> = policies
        .iter()
        .find_map(|p| p.thrust.as_ref())
        .map(|t| t.sustained.iter().map(|d| d.direction_deg).collect())
        .unwrap_or_default();
    let both = |p: &PolicyResults, f: &dyn Fn(&[DirectionResult]) -> String| -> [String; 2] {
        match &p.thrust {
            Some(t) => [f(&t.sustained), f(&t.transient)],
            None => ["not run".into(), "not run".into()],
        }
    };
    let mut rows = Vec::new();
    for (k, deg) in directions.iter().enumerate() {
        let mut row = vec![direction_label(*deg)];
        for p in policies {
            row.extend(both(p, &|r| {
                r.get(k)
                    .map_or("—".into(), |d| format!("{:.0}", d.max_survived_n))
            }));
        }
        rows.push(row);
    }
    type Summary<'a> = (&'a str, &'a dyn Fn(&[DirectionResult]) -> String);
    let summary: [Summary; 3] = [
        ("mean over directions", &|r| {
            format!(
                "{:.0}",
                r.iter().map(|d| d.max_survived_n).sum::<f64>() / r.len().max(1) as f64
            )
        }),
        ("smallest over directions", &|r| {
            format!(
                "{:.0}",
                r.iter()
                    .map(|d| d.max_survived_n)
                    .fold(f64::INFINITY, f64::min)
            )
        }),
        ("episodes fell before the thrust", &|r| {
            let early: usize = r.iter().map(|d| d.fell_before_thrust).sum();
            let total: usize = r.iter().map(|d| d.survived.len()).sum();
            format!("{early}/{total}")
        }),
    ];
    if !directions.is_empty() {
        for (label, f) in summary {
            let mut row = vec![label.to_string()];
            for p in policies {
                row.extend(both(p, f));
            }
            rows.push(row);
        }
    }
    markdown_table(&header, &rows)
}

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureKind {
    /// Figure 4 as a polar plot.
    ThrustPolar,
    /// Table 1 as bars.
    Table1Bars,
    /// Table 2 as bars.
    Table2Bars,
    /// Figure 4 as bars.
    ThrustBars,
    /// The traces of the policy with this index.
    Traces(usize),
}

/// A figure of the report: what it is, its file (in the report folder) and caption.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// What it draws.
    pub kind: FigureKind,
    /// File name.
    pub file: String,
    /// What it shows.
    pub caption: String,
}

/// The figures [`ReportWriter::write`] draws for `policies`, in order.
#[must_use]
pub fn figures(policies: &[PolicyResults]) -> Vec<Figure> {
    let fig = |kind: FigureKind, file: &str, caption: &str| Figure {
        kind,
        file: file.into(),
        caption: caption.into(),
    };
    let mut out = Vec::new();
    if policies.iter().any(|p| p.thrust.is_some()) {
        out.push(fig(
            FigureKind::ThrustPolar,
            "figure4_thrust.png",
            "Figure 4: largest thrust survived per direction, sustained (left) and transient (right), one \
             line per policy. Top view: the robot faces up (0° = +x), 90° (+y) is its left; the outer ring is \
             the largest magnitude tried.",
        ));
    }
    if policies
        .iter()
        .any(|p| !p.hand_loads.is_empty() || p.no_force.is_some())
    {
        out.push(fig(
            FigureKind::Table1Bars,
            "bars_table1_hand_loads.png",
            "Table 1 as bars: E_upper and E_vel per hand load, a bar per policy (± std over episodes), the \
             paper's HAFO and the paper's rows of the variants evaluated in greys; a \"/\" instead of a bar: no \
             episode measured (all fell), or the paper's failed task.",
        ));
    }
    if policies.iter().any(|p| p.suspension.is_some()) {
        out.push(fig(
            FigureKind::Table2Bars,
            "bars_table2_suspension.png",
            "Table 2 as bars: Δa and E_upper under suspension, a bar per policy (± std), the paper's HAFO and \
             the paper's rows of the variants evaluated in greys.",
        ));
    }
    if policies.iter().any(|p| p.thrust.is_some()) {
        out.push(fig(
            FigureKind::ThrustBars,
            "bars_figure4_thrust.png",
            "Figure 4 as bars: the largest thrust survived, mean over directions (± std over directions), \
             sustained and transient, a bar per policy.",
        ));
    }
    for (k, p) in policies.iter().enumerate() {
        if !p.hand_load_traces.is_empty() || p.suspension_trace.is_some() {
            out.push(Figure {
                kind: FigureKind::Traces(k),
                file: format!("traces_{}_{}.png", k + 1, slug(&p.name)),
                caption: format!(
                    "{}: one episode's traces (environment 0), a hand-load episode (left) and a suspension \
                     episode (right): pelvis height, spring force, hand forces, arm tracking error; the dark grey \
                     line is the end of the settling time (metrics are averaged after it), a red one the fall.",
                    p.name
                ),
            });
        }
    }
    out
}

/// File-name-safe version of a name.
fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "policy".into()
    } else {
        s
    }
}

/// The whole `report.md`.
#[must_use]
pub fn render_markdown(settings: &ReportSettings, policies: &[PolicyResults]) -> String {
    let e = &settings.eval;
    let pr = &settings.protocols;
    let mut s = String::from("# HAFO simulation report\n\n");
    let _ = writeln!(
        s,
        "The HAFO paper's simulation protocols (docs/reproducing.md, \"Evaluation protocols\") on {} \
         {}, a column each, beside the numbers the paper prints (columns marked *(paper)*: MuJoCo sim2sim of \
         policies trained in Isaac Gym, AMASS arm motions).\n",
        policies.len(),
        if policies.len() == 1 {
            "policy"
        } else {
            "policies"
        }
    );
    let _ = writeln!(s, "- command: `{}`", settings.command);
    let _ = writeln!(
        s,
        "- commit: {}",
        settings
            .commit
            .as_deref()
            .map_or("unknown (no git checkout)".to_string(), |c| format!(
                "`{c}`"
            ))
    );
    let _ = writeln!(
        s,
        "- settings: {} episodes per case (`--envs`), {} s episodes (`--seconds`), seed {}, α = {} \
         (`--alpha`), metrics after the first {} s, commands vx, vy, yaw rate ~ U(±{}); the results do not \
         depend on `--threads`",
        e.num_envs, e.seconds, e.seed, e.alpha, e.settle_s, e.command_range
    );
    let _ = writeln!(
        s,
        "- Table 1 hand forces: {} N per hand, {}",
        pr.hand_load_magnitudes
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        match pr.hand_force_direction {
            HandForceDirection::Down => "straight down",
            HandForceDirection::Random => "random lower-hemisphere direction per hand and episode",
        }
    );
    if let (Some(first), Some(last)) = (pr.thrust_magnitudes.first(), pr.thrust_magnitudes.last()) {
        let _ = writeln!(
            s,
            "- Figure 4 thrusts: {} horizontal directions, {first}–{last} N ({} magnitudes), from {} s, \
             sustained or for {} s, standing command",
            pr.thrust_directions,
            pr.thrust_magnitudes.len(),
            e.settle_s,
            pr.transient_s
        );
    }
    s += "\nPolicies:\n\n";
    for p in policies {
        let row = match p.variant.as_deref() {
            Some(v) => match paper_method(v) {
                Some(m) => format!(" (variant `{v}`: the paper's row *{m}*)"),
                None => format!(" (variant `{v}`: no row of the paper)"),
            },
            None => String::new(),
        };
        let _ = writeln!(s, "- **{}**: {}{row}", p.name, p.source);
        for n in &p.notes {
            let _ = writeln!(s, "  - {n}");
        }
    }
    s += "\n## Table 1: hand loads\n\n";
    s += "The *(paper)* columns are the paper's Table 1 (§4.1, \"Policy Tracking Performance Evaluation\").\n\n";
    if policies
        .iter()
        .any(|p| !p.hand_loads.is_empty() || p.no_force.is_some())
    {
        s += &table1_markdown(policies);
        s += "\nE_upper: mean over the arm joints of |q_ref − q|; E_vel: norm of the (vx, vy, yaw rate) \
              tracking error (the paper's E_tracking^root); mean ± std over episodes, each averaged after the \
              settling time up to its end or fall. \"/\": no episode reached the measured window (the paper's \
              failed task). The paper's column labels are inconsistent (caption: N-Force 10 N, S-Force 30 N, \
              M-Force 50 N; header: S-, N-, L-Force); its columns are read as 10, 30, 50 N.\n";
    } else {
        s += "Not run (`--protocol`).\n";
    }
    s += "\n## Table 2: suspension\n\n";
    s += "The *(paper)* columns are the paper's Table 2 (§4.2, action smoothness and upper-body tracking \
          under rope suspension).\n\n";
    if policies.iter().any(|p| p.suspension.is_some()) {
        s += &table2_markdown(policies);
        s += "\nΔa: mean over the 29 joints of |a_t − a_{t−1}| in policy action units (the paper does not define \
              its unit); the pelvis spring-damper always on, following the suspension schedule (lift, hold, \
              lower), the lift height drawn so that every episode is lifted off the ground (`hafo::eval::suspension_lift_m`: \
              the spring's stretch at the robot's weight plus 0.2–0.5 m). The paper's text swaps HAFO's two \
              numbers; its table is used.\n";
    } else {
        s += "Not run (`--protocol`).\n";
    }
    s += "\n## Figure 4: thrusts\n\n";
    s += "The paper's Figure 4 (§4.3) has no numbers to put beside these (see below).\n\n";
    if policies.iter().any(|p| p.thrust.is_some()) {
        s += &thrust_markdown(policies);
        s += "\nThe largest magnitude survived with every smaller one survived too (0: the smallest already \
              made it fall). Episodes that fell before the thrust started make the direction meaningless.\n\n";
        s += PAPER_FIGURE4;
        s += "\n";
    } else {
        s += "Not run (`--protocol`).\n";
    }
    let figs = figures(policies);
    if !figs.is_empty() {
        s += "\n## Figures\n\n";
        for f in figs {
            let _ = writeln!(s, "![{}]({})\n\n{}\n", f.file, f.file, f.caption);
        }
    }
    s
}

/// Writes reports into a folder made ready (and the font loaded) before the evaluation runs, so a bad path or
/// a missing font fails at once.
#[derive(Debug, Clone)]
pub struct ReportWriter {
    dir: PathBuf,
}

/// What [`ReportWriter::write`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `report.md`.
    pub markdown: PathBuf,
    /// The PNG figures.
    pub figures: Vec<PathBuf>,
}

impl ReportWriter {
    /// Creates `dir` (and its parents) and registers the font at `font` for the figures.
    ///
    /// # Errors
    /// [`ReportError::Io`] if `dir` cannot be created or is not a folder; [`ReportError::Plot`] for the font.
    pub fn prepare(dir: &Path, font: &Path) -> Result<Self, ReportError> {
        if dir.exists() && !dir.is_dir() {
            return Err(io_err(dir, "exists and is not a folder"));
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| io_err(dir, format!("cannot create the folder: {e}")))?;
        register_font(font)?;
        Ok(Self {
            dir: dir.to_path_buf(),
        })
    }

    /// The report folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Draws the figures and writes `report.md`.
    ///
    /// # Errors
    /// [`ReportError`] naming the file that could not be drawn or written.
    pub fn write(
        &self,
        settings: &ReportSettings,
        policies: &[PolicyResults],
    ) -> Result<ReportFiles, ReportError> {
        let mut written = Vec::new();
        for f in figures(policies) {
            let path = self.dir.join(&f.file);
            let drawn = match f.kind {
                FigureKind::ThrustPolar => draw_thrust_polar(&path, policies),
                FigureKind::Table1Bars => draw_table1_bars(&path, policies),
                FigureKind::Table2Bars => draw_table2_bars(&path, policies),
                FigureKind::ThrustBars => draw_thrust_bars(&path, policies),
                FigureKind::Traces(k) => draw_traces(&path, &policies[k], &settings.eval),
            };
            drawn.map_err(|e| PlotError::draw(&path, e))?;
            written.push(path);
        }
        let markdown = self.dir.join("report.md");
        std::fs::write(&markdown, render_markdown(settings, policies))
            .map_err(|e| io_err(&markdown, e))?;
        Ok(ReportFiles {
            markdown,
            figures: written,
        })
    }
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Colour of the k-th policy.
fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    C[k % C.len()]
}

/// The paper's bars: a grey per paper method shown.
fn paper_grey(k: usize) -> RGBColor {
    const G: [RGBColor; 5] = [
        RGBColor(150, 150, 150),
        RGBColor(95, 95, 95),
        RGBColor(195, 195, 195),
        RGBColor(60, 60, 60),
        RGBColor(125, 125, 125),
    ];
    G[k % G.len()]
}

/// The rows of the paper's tables drawn as bars beside `policies`: HAFO's, then that of every variant
/// evaluated ([`paper_method`]), in the paper's table order (indices into [`PAPER_TABLE1`] and
/// [`PAPER_TABLE2`], which list the methods in the same order).
#[must_use]
pub fn paper_methods_shown(policies: &[PolicyResults]) -> Vec<usize> {
    let wanted: Vec<&str> = policies
        .iter()
        .filter_map(|p| p.variant.as_deref().and_then(paper_method))
        .collect();
    (0..PAPER_TABLE1.len())
        .filter(|&k| k == 0 || wanted.contains(&PAPER_TABLE1[k].method))
        .collect()
}

fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font())
}

/// Evenly spaced "nice" ring radii up to `r_max`.
fn rings(r_max: f64) -> Vec<f64> {
    let raw = r_max / 4.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(raw);
    let mut out = Vec::new();
    let mut r = step;
    while r < r_max * (1.0 - 1e-9) {
        out.push(r);
        r += step;
    }
    out.push(r_max);
    out
}

fn draw_thrust_polar(path: &Path, policies: &[PolicyResults]) -> DrawResult {
    let root = BitMapBackend::new(path, (1300, 860)).into_drawing_area();
    root.fill(&WHITE)?;
    let with: Vec<(usize, &PolicyResults, &ThrustResults)> = policies
        .iter()
        .enumerate()
        .filter_map(|(k, p)| p.thrust.as_ref().map(|t| (k, p, t)))
        .collect();
    let r_max = with
        .iter()
        .filter_map(|(_, _, t)| t.magnitudes.last().copied())
        .fold(1.0, f64::max);
    let transient_s = with.first().map_or(1.0, |(_, _, t)| t.transient_s);
    let panels = root.split_evenly((1, 2));
    for (side, panel) in panels.iter().enumerate() {
        // The polar plot on a square area; the legend on the strip below it.
        let (area, strip) = panel.split_vertically(700);
        let area = &area;
        let title = if side == 0 {
            "sustained thrust".to_string()
        } else {
            format!("{transient_s} s thrust")
        };
        let lim = r_max * 1.3;
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FONT_FAMILY, 24))
            .margin(15)
            .build_cartesian_2d(-lim..lim, -lim..lim)?;
        let grid = RGBColor(200, 200, 200);
        // Top view with the robot facing up: direction θ (from +x towards +y) is drawn at (−sin θ, cos θ).
        let at = |deg: f64, r: f64| {
            let t = deg.to_radians();
            (-r * t.sin(), r * t.cos())
        };
        for r in rings(r_max) {
            let circle: Vec<(f64, f64)> = (0..=120).map(|k| at(3.0 * f64::from(k), r)).collect();
            chart.draw_series(LineSeries::new(circle, grid.stroke_width(1)))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{r:.0} N"),
                at(22.5, r),
                text_style(13).color(&RGBColor(110, 110, 110)),
            )))?;
        }
        let directions: Vec<f64> = with
            .first()
            .map(|(_, _, t)| t.sustained.iter().map(|d| d.direction_deg).collect())
            .unwrap_or_default();
        for &deg in &directions {
            chart.draw_series(LineSeries::new(
                vec![(0.0, 0.0), at(deg, r_max)],
                grid.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{deg:.0}°"),
                at(deg, r_max * 1.13),
                text_style(15).pos(Pos::new(HPos::Center, VPos::Center)),
            )))?;
        }
        for (entry, (k, p, t)) in with.iter().enumerate() {
            let res = if side == 0 {
                &t.sustained
            } else {
                &t.transient
            };
            let c = colour(*k);
            let mut pts: Vec<(f64, f64)> = res
                .iter()
                .map(|d| at(d.direction_deg, d.max_survived_n))
                .collect();
            if let Some(&first) = pts.first() {
                pts.push(first);
            }
            // Episodes that fell before the thrust started say nothing about it: counted in the legend.
            let early: usize = res.iter().map(|d| d.fell_before_thrust).sum();
            let total: usize = res.iter().map(|d| d.survived.len()).sum();
            let label = if early > 0 {
                format!("{} ({early}/{total} fell before the thrust)", p.name)
            } else {
                p.name.clone()
            };
            chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(3)))?;
            chart.draw_series(pts.iter().map(|&q| Circle::new(q, 4, c.filled())))?;
            // Legend: six entries per column.
            let (col, row) = ((entry / 6) as i32, (entry % 6) as i32);
            let (x, y) = (30 + 320 * col, 14 + 24 * row);
            strip.draw(&PathElement::new(
                vec![(x, y + 8), (x + 22, y + 8)],
                c.stroke_width(3),
            ))?;
            strip.draw(&Text::new(label, (x + 30, y), text_style(15)))?;
        }
    }
    root.present()?;
    Ok(())
}

/// A bar series: name, colour, one (mean, std) per group (`None`: no bar).
type BarSeries = (String, RGBColor, Vec<Option<(f64, f64)>>);

/// Grouped bars with ± std whiskers.
fn draw_bars(
    area: &Area,
    title: &str,
    y_desc: &str,
    groups: &[String],
    series: &[BarSeries],
) -> DrawResult {
    let n = groups.len().max(1);
    let top = series
        .iter()
        .flat_map(|(_, _, v)| v.iter().flatten())
        .map(|(m, s)| m + s.max(0.0))
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.25 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT_FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..top)?;
    let labels = groups.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .label_style((FONT_FAMILY, 15))
        .draw()?;
    let width = 0.8 / series.len().max(1) as f64;
    for (k, (name, c, values)) in series.iter().enumerate() {
        let c = *c;
        let x0 = |g: usize| g as f64 - 0.4 + k as f64 * width;
        let bars: Vec<Rectangle<(f64, f64)>> = values
            .iter()
            .enumerate()
            .filter_map(|(g, v)| v.filter(|(m, _)| m.is_finite()).map(|(m, _)| (g, m)))
            .map(|(g, m)| {
                Rectangle::new(
                    [(x0(g) + 0.1 * width, 0.0), (x0(g) + 0.9 * width, m)],
                    c.filled(),
                )
            })
            .collect();
        chart
            .draw_series(bars)?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
        // No value (every episode fell, or the paper's "/"): a "/" where the bar would stand.
        let slashes: Vec<Text<(f64, f64), String>> = values
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.is_some_and(|(m, _)| m.is_finite()))
            .map(|(g, _)| {
                Text::new(
                    "/".to_string(),
                    (x0(g) + 0.5 * width, 0.0),
                    text_style(20)
                        .color(&c)
                        .pos(Pos::new(HPos::Center, VPos::Bottom)),
                )
            })
            .collect();
        chart.draw_series(slashes)?;
        for (g, v) in values.iter().enumerate() {
            if let Some((m, s)) = v.filter(|(m, s)| m.is_finite() && s.is_finite() && *s > 0.0) {
                let mid = x0(g) + 0.5 * width;
                let cap = 0.2 * width;
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![
                        (mid - cap, m + s),
                        (mid + cap, m + s),
                        (mid, m + s),
                        (mid, (m - s).max(0.0)),
                        (mid - cap, (m - s).max(0.0)),
                        (mid + cap, (m - s).max(0.0)),
                    ],
                    BLACK.stroke_width(1),
                )))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 14))
        .draw()?;
    Ok(())
}

fn ms(s: &MeanStd) -> Option<(f64, f64)> {
    (s.count > 0).then_some((s.mean, s.std))
}

fn draw_table1_bars(path: &Path, policies: &[PolicyResults]) -> DrawResult {
    let root = BitMapBackend::new(path, (1400, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut loads: Vec<f64> = policies
        .iter()
        .flat_map(|p| {
            p.hand_loads
                .iter()
                .map(|(f, _)| *f)
                .chain(p.no_force.as_ref().map(|_| 0.0))
        })
        .collect();
    loads.sort_by(f64::total_cmp);
    loads.dedup();
    let groups: Vec<String> = loads.iter().map(|f| format!("{f} N")).collect();
    let case = |p: &PolicyResults, f: f64| {
        if f == 0.0 && p.no_force.is_some() {
            return p.no_force.clone();
        }
        p.hand_loads
            .iter()
            .find(|(g, _)| *g == f)
            .map(|(_, r)| r.clone())
    };
    let shown = paper_methods_shown(policies);
    let paper = |f: f64, pick: &dyn Fn(usize) -> PaperCell| {
        PAPER_HAND_LOADS_N
            .iter()
            .position(|&g| g == f)
            .and_then(pick)
    };
    let panels = root.split_evenly((1, 2));
    for (area, (title, unit, upper)) in panels.iter().zip([
        ("Table 1: E_upper", "E_upper (rad)", true),
        ("Table 1: E_vel", "E_vel (m/s)", false),
    ]) {
        let mut series: Vec<BarSeries> = policies
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let v = loads
                    .iter()
                    .map(|&f| {
                        case(p, f).and_then(|r| ms(if upper { &r.e_upper } else { &r.e_vel }))
                    })
                    .collect();
                (p.name.clone(), colour(k), v)
            })
            .collect();
        for (g, &m) in shown.iter().enumerate() {
            let row = &PAPER_TABLE1[m];
            series.push((
                format!("{} (paper)", row.method),
                paper_grey(g),
                loads
                    .iter()
                    .map(|&f| paper(f, &|i| if upper { row.e_upper[i] } else { row.e_vel[i] }))
                    .collect(),
            ));
        }
        draw_bars(area, title, unit, &groups, &series)?;
    }
    root.present()?;
    Ok(())
}

fn draw_table2_bars(path: &Path, policies: &[PolicyResults]) -> DrawResult {
    let root = BitMapBackend::new(path, (1200, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let shown = paper_methods_shown(policies);
    let panels = root.split_evenly((1, 2));
    for (area, (title, unit, delta)) in panels.iter().zip([
        ("Table 2: Δa", "Δa (action units)", true),
        ("Table 2: E_upper", "E_upper (rad)", false),
    ]) {
        let mut series: Vec<BarSeries> = policies
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let v = p
                    .suspension
                    .as_ref()
                    .and_then(|r| ms(if delta { &r.action_rate } else { &r.e_upper }));
                (p.name.clone(), colour(k), vec![v])
            })
            .collect();
        for (g, &m) in shown.iter().enumerate() {
            let row = &PAPER_TABLE2[m];
            series.push((
                format!("{} (paper)", row.method),
                paper_grey(g),
                vec![Some(if delta { row.delta_a } else { row.e_upper })],
            ));
        }
        draw_bars(area, title, unit, &["suspension".to_string()], &series)?;
    }
    root.present()?;
    Ok(())
}

fn draw_thrust_bars(path: &Path, policies: &[PolicyResults]) -> DrawResult {
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let transient_s = policies
        .iter()
        .find_map(|p| p.thrust.as_ref())
        .map_or(1.0, |t| t.transient_s);
    let groups = vec!["sustained".to_string(), format!("{transient_s} s")];
    let summary = |r: &[DirectionResult]| {
        let v: Vec<f64> = r.iter().map(|d| d.max_survived_n).collect();
        let s = MeanStd::of(&v);
        (s.count > 0).then_some((s.mean, s.std))
    };
    let series: Vec<BarSeries> = policies
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let v = match &p.thrust {
                Some(t) => vec![summary(&t.sustained), summary(&t.transient)],
                None => vec![None, None],
            };
            (p.name.clone(), colour(k), v)
        })
        .collect();
    draw_bars(
        &root,
        "Figure 4: largest thrust survived, mean over directions (± std)",
        "thrust (N)",
        &groups,
        &series,
    )?;
    root.present()?;
    Ok(())
}

/// Picks a recorded quantity of a trace.
type TraceField = fn(&EpisodeTrace) -> &[f64];

fn pelvis_height(t: &EpisodeTrace) -> &[f64] {
    &t.pelvis_height_m
}
fn spring_force(t: &EpisodeTrace) -> &[f64] {
    &t.spring_force_n
}
fn left_hand(t: &EpisodeTrace) -> &[f64] {
    &t.left_hand_force_n
}
fn right_hand(t: &EpisodeTrace) -> &[f64] {
    &t.right_hand_force_n
}
fn arm_error(t: &EpisodeTrace) -> &[f64] {
    &t.e_upper_rad
}

/// One trace panel: named series against time, the settling time and the fall marked.
fn draw_trace_panel(
    area: &Area,
    title: &str,
    y_desc: &str,
    trace: Option<&EpisodeTrace>,
    series: &[(&str, RGBColor, TraceField)],
    eval: &EvalConfig,
) -> DrawResult {
    let Some(tr) = trace.filter(|t| !t.is_empty()) else {
        area.draw(&Text::new(
            format!("{title}: not run"),
            (20, 40),
            text_style(18),
        ))?;
        return Ok(());
    };
    let values = series
        .iter()
        .flat_map(|(_, _, f)| f(tr).iter().copied())
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT_FAMILY, 17))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..eval.seconds, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("episode time (s)")
        .y_desc(y_desc)
        .label_style((FONT_FAMILY, 13))
        .draw()?;
    chart.draw_series(LineSeries::new(
        vec![(eval.settle_s, lo), (eval.settle_s, hi)],
        RGBColor(90, 90, 90).stroke_width(2),
    ))?;
    if let Some(t) = tr.fell_at_s {
        chart.draw_series(LineSeries::new(vec![(t, lo), (t, hi)], RED.stroke_width(2)))?;
    }
    for (name, c, f) in series {
        let c = *c;
        let pts: Vec<(f64, f64)> = tr
            .time_s
            .iter()
            .zip(f(tr))
            .filter(|(_, v)| v.is_finite())
            .map(|(&t, &v)| (t, v))
            .collect();
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT_FAMILY, 13))
            .draw()?;
    }
    Ok(())
}

fn draw_traces(path: &Path, p: &PolicyResults, eval: &EvalConfig) -> DrawResult {
    let root = BitMapBackend::new(path, (1400, 1300)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(40);
    head.draw(&Text::new(
        format!("{}: one episode's traces", p.name),
        (20, 10),
        text_style(22),
    ))?;
    // The 30 N episode if there is one (the paper's Figure 3 c, d), else the middle magnitude.
    let hand = p
        .hand_load_traces
        .iter()
        .find(|(f, _)| *f == 30.0)
        .or_else(|| p.hand_load_traces.get(p.hand_load_traces.len() / 2));
    let columns = [
        (
            hand.map_or("hand loads".to_string(), |(f, _)| {
                format!("hand loads {f} N")
            }),
            hand.map(|(_, t)| t),
        ),
        ("suspension".to_string(), p.suspension_trace.as_ref()),
    ];
    let cells = body.split_evenly((4, 2));
    let blue = colour(0);
    let red = colour(1);
    for (col, (name, trace)) in columns.iter().enumerate() {
        let panel = |row: usize| &cells[row * 2 + col];
        draw_trace_panel(
            panel(0),
            &format!("{name}: pelvis height"),
            "height (m)",
            *trace,
            &[("pelvis", blue, pelvis_height)],
            eval,
        )?;
        draw_trace_panel(
            panel(1),
            &format!("{name}: spring force"),
            "|F_spring| (N)",
            *trace,
            &[("spring", blue, spring_force)],
            eval,
        )?;
        draw_trace_panel(
            panel(2),
            &format!("{name}: hand forces"),
            "|F_hand| (N)",
            *trace,
            &[
                ("left hand", blue, left_hand),
                ("right hand", red, right_hand),
            ],
            eval,
        )?;
        draw_trace_panel(
            panel(3),
            &format!("{name}: arm tracking error"),
            "E_upper (rad)",
            *trace,
            &[("arms", blue, arm_error)],
            eval,
        )?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::EpisodeStats;

    fn case(values: &[(f64, Option<f64>)]) -> CaseResult {
        CaseResult::of(
            values
                .iter()
                .map(|&(x, fell)| EpisodeStats {
                    e_upper: x,
                    e_vel: 2.0 * x,
                    action_rate: 3.0 * x,
                    fell_at_s: fell,
                    measured_steps: 10,
                })
                .collect(),
        )
    }

    fn direction(deg: f64, max: f64) -> DirectionResult {
        DirectionResult {
            direction_deg: deg,
            max_survived_n: max,
            survived: vec![true, max > 50.0],
            fell_before_thrust: 0,
        }
    }

    fn policy(name: &str) -> PolicyResults {
        PolicyResults {
            name: name.into(),
            source: format!("runs/{name}/policy.json"),
            hand_loads: vec![
                (10.0, case(&[(0.1, None), (0.3, None)])),
                (30.0, case(&[(0.5, None), (0.5, Some(4.0))])),
                (50.0, case(&[])),
            ],
            suspension: Some(case(&[(0.2, None)])),
            thrust: Some(ThrustResults {
                magnitudes: vec![50.0, 100.0],
                sustained: vec![direction(0.0, 100.0), direction(180.0, 50.0)],
                transient: vec![direction(0.0, 100.0), direction(180.0, 100.0)],
                transient_s: 1.0,
            }),
            ..PolicyResults::default()
        }
    }

    /// The cells of the table row whose first cell is `label`.
    fn row<'a>(table: &'a str, label: &str) -> Vec<&'a str> {
        let line = table
            .lines()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .unwrap_or_else(|| panic!("no row {label} in\n{table}"));
        line.trim_matches('|').split(" | ").map(str::trim).collect()
    }

    #[test]
    fn table1_puts_policies_beside_the_paper() {
        let t = table1_markdown(&[policy("a"), policy("b")]);
        let header = t.lines().next().unwrap();
        assert_eq!(
            header,
            "| Table 1: hand loads | a | b | HAFO (paper) | upper-OL-lower-RL (paper) | upper-FIX-lower-RL (paper) \
             | HAFO w.o. DA (paper) | HAFO w.o. Force (paper) |"
        );
        assert_eq!(
            t.lines().nth(1).unwrap(),
            "|---|---|---|---|---|---|---|---|"
        );
        assert_eq!(
            row(&t, "E_upper (rad), 10 N"),
            [
                "E_upper (rad), 10 N",
                "0.200±0.100",
                "0.200±0.100",
                "0.22±0.04",
                "0.36±0.03",
                "0.55±0.06",
                "0.34±0.08",
                "0.42±0.03"
            ]
        );
        // The paper's "/" (failed) and ours (no episode measured) look the same.
        assert_eq!(row(&t, "E_vel (m/s), 50 N")[1], "/");
        assert_eq!(row(&t, "E_vel (m/s), 50 N")[5], "/");
        assert_eq!(row(&t, "E_vel (m/s), 30 N")[3], "0.48±0.03");
        assert_eq!(row(&t, "E_vel (m/s), 30 N")[1], "1.000±0.000");
        assert_eq!(row(&t, "episodes fell, 30 N")[1..4], ["1/2", "1/2", "—"]);
        // 3 metrics × 3 loads + header + separator.
        assert_eq!(t.lines().count(), 11);
    }

    #[test]
    fn table1_shows_missing_cases_and_the_no_force_row() {
        let mut a = policy("a");
        a.hand_loads.truncate(1);
        a.no_force = Some(case(&[(0.05, None)]));
        let t = table1_markdown(&[a, policy("b")]);
        assert_eq!(row(&t, "E_upper (rad), 30 N")[1], "not run");
        let no_force = row(&t, "E_upper (rad), 0 N (no force)");
        assert_eq!(no_force[1..4], ["0.050±0.000", "not run", "—"]);
    }

    #[test]
    fn table2_lists_smoothness_and_tracking() {
        let mut b = policy("b");
        b.suspension = None;
        let t = table2_markdown(&[policy("a"), b]);
        assert_eq!(
            row(&t, "Δa (action units)")[1..5],
            ["0.600±0.000", "not run", "0.38±0.16", "2.49±2.38"]
        );
        assert_eq!(row(&t, "E_upper (rad)")[7], "1.16±0.66");
        assert_eq!(row(&t, "episodes fell")[1], "0/1");
    }

    #[test]
    fn thrust_table_has_two_columns_per_policy_and_summaries() {
        let t = thrust_markdown(&[policy("a"), policy("b")]);
        assert!(t.starts_with(
            "| Figure 4: largest thrust survived (N) | a sustained | a 1 s | b sustained | b 1 s |"
        ));
        assert_eq!(
            row(&t, "0° (+x: pushes forward)")[1..],
            ["100", "100", "100", "100"]
        );
        assert_eq!(row(&t, "180° (−x: pushes back)")[1..3], ["50", "100"]);
        assert_eq!(row(&t, "mean over directions")[1..3], ["75", "100"]);
        assert_eq!(row(&t, "smallest over directions")[1..3], ["50", "100"]);
        assert_eq!(row(&t, "episodes fell before the thrust")[1], "0/4");
    }

    #[test]
    fn report_states_how_it_was_made_and_holds_every_table() {
        let settings = ReportSettings {
            command: shell_command(&["evaluate_g1", "--report", "my report"]),
            commit: Some("abc123".into()),
            eval: EvalConfig::default(),
            protocols: Protocols::default(),
        };
        let md = render_markdown(&settings, &[policy("a")]);
        assert!(md.contains("- command: `evaluate_g1 --report 'my report'`"));
        assert!(md.contains("- commit: `abc123`"));
        assert!(md.contains(
            "16 episodes per case (`--envs`), 10 s episodes (`--seconds`), seed 1, α = 1"
        ));
        for heading in [
            "## Table 1: hand loads",
            "## Table 2: suspension",
            "## Figure 4: thrusts",
        ] {
            assert!(md.contains(heading), "{heading}");
        }
        assert!(md.contains("| Table 1: hand loads | a |"));
        assert!(md.contains("| Table 2: suspension | a |"));
        assert!(md.contains("| Figure 4: largest thrust survived (N) | a sustained |"));
        assert!(md.contains("![figure4_thrust.png](figure4_thrust.png)"));
        let no_commit = ReportSettings {
            commit: None,
            ..settings
        };
        assert!(render_markdown(&no_commit, &[]).contains("unknown (no git checkout)"));
    }

    #[test]
    fn names_commands_and_cells() {
        let mut names = vec!["a".to_string(), "b".into(), "a".into(), "a".into()];
        make_unique(&mut names);
        assert_eq!(names, ["a", "b", "a (2)", "a (3)"]);
        assert_eq!(shell_command(&["x", "it's", ""]), r"x 'it'\''s' ''");
        assert_eq!(markdown_table(&["a|b".into()], &[]), "| a\\|b |\n|---|\n");
        assert_eq!(slug("HAFO w.o. DA"), "HAFO_w_o__DA");
        assert_eq!(rings(300.0), [100.0, 200.0, 300.0]);
        assert_eq!(rings(250.0), [100.0, 200.0, 250.0]);
        assert!(Protocols::named("everything").is_err());
        let p = Protocols::named("thrust").unwrap();
        assert!(p.thrust && !p.hand_loads && !p.suspension && !p.no_force);
    }

    #[test]
    fn policy_names_come_from_the_variant_or_the_folder() {
        let dir = std::env::temp_dir().join(format!("hafo_report_names_{}", std::process::id()));
        let run = dir.join("wo_force");
        std::fs::create_dir_all(&run).unwrap();
        let json = run.join("policy.json");
        std::fs::write(&json, r#"{"format": "hafo-ppo policy v1"}"#).unwrap();
        assert_eq!(policy_name(&json), "wo_force");
        std::fs::write(&json, r#"{"variant": "HAFO w.o. Force"}"#).unwrap();
        assert_eq!(policy_name(&json), "HAFO w.o. Force");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn variants_pick_the_papers_rows() {
        assert_eq!(paper_method("hafo"), Some("HAFO"));
        assert_eq!(paper_method("wo-da"), Some("HAFO w.o. DA"));
        assert_eq!(paper_method("WO_FORCE"), Some("HAFO w.o. Force"));
        assert_eq!(paper_method("upper-fix"), Some("upper-FIX-lower-RL"));
        assert_eq!(paper_method("upper-OL-lower-RL"), Some("upper-OL-lower-RL"));
        assert_eq!(paper_method("zero-actions"), None);
        for row in PAPER_TABLE1 {
            assert_eq!(paper_method(row.method), Some(row.method));
        }
        // The two tables list the methods in the same order.
        let t1: Vec<&str> = PAPER_TABLE1.iter().map(|r| r.method).collect();
        let t2: Vec<&str> = PAPER_TABLE2.iter().map(|r| r.method).collect();
        assert_eq!(t1, t2);
        let mut a = policy("a");
        a.variant = Some("wo-force".into());
        let mut b = policy("b");
        b.variant = Some("hafo".into());
        assert_eq!(paper_methods_shown(&[a.clone(), b, policy("c")]), [0, 4]);
        assert_eq!(paper_methods_shown(&[policy("c")]), [0]);
        let md = render_markdown(
            &ReportSettings {
                command: "x".into(),
                commit: None,
                eval: EvalConfig::default(),
                protocols: Protocols::default(),
            },
            &[a],
        );
        assert!(
            md.contains("(variant `wo-force`: the paper's row *HAFO w.o. Force*)"),
            "{md}"
        );
    }

    /// A synthetic episode trace: `n` steps of 0.02 s, the pelvis rising by `rise` m.
    fn trace(n: usize, rise: f64, hand_n: f64) -> EpisodeTrace {
        let time_s: Vec<f64> = (1..=n).map(|k| 0.02 * k as f64).collect();
        EpisodeTrace {
            env: 0,
            pelvis_height_m: time_s.iter().map(|t| 0.75 + rise * (t / 3.0)).collect(),
            spring_force_n: time_s.iter().map(|t| 100.0 * t).collect(),
            left_hand_force_n: vec![hand_n; n],
            right_hand_force_n: vec![hand_n * 0.5; n],
            e_upper_rad: time_s.iter().map(|t| 0.2 + 0.1 * t.sin()).collect(),
            e_vel: vec![0.3; n],
            fell_at_s: None,
            time_s,
        }
    }

    /// The RGB pixels of a PNG, its width and height.
    fn pixels(path: &Path) -> (Vec<[u8; 3]>, u32, u32) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
        let px = buf[..info.buffer_size()]
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        (px, info.width, info.height)
    }

    fn count(px: &[[u8; 3]], c: RGBColor) -> usize {
        px.iter().filter(|p| **p == [c.0, c.1, c.2]).count()
    }

    #[test]
    fn figures_draw_the_data() {
        let font = Path::new(crate::plot::DEFAULT_FONT);
        assert!(
            font.exists(),
            "the figures need {} (apt-get install fonts-dejavu-core)",
            font.display()
        );
        // Left in place for looking at (replaced by the next run).
        let dir = std::env::temp_dir().join("hafo_report_figures");
        let _ = std::fs::remove_dir_all(&dir);
        let writer = ReportWriter::prepare(&dir, font).unwrap();
        let mut a = policy("a");
        a.variant = Some("hafo".into());
        a.hand_load_traces = vec![(30.0, trace(150, 0.0, 30.0))];
        a.suspension_trace = Some(trace(150, 0.4, 0.0));
        // Eight directions, as the protocol runs them: a survives more than b in most.
        let eight = |scale: f64| -> Vec<DirectionResult> {
            (0..8)
                .map(|k| {
                    direction(
                        45.0 * f64::from(k),
                        scale * (100.0 + 25.0 * f64::from(k % 3)),
                    )
                })
                .collect()
        };
        a.thrust = Some(ThrustResults {
            magnitudes: (1..=6).map(|k| 25.0 * f64::from(k)).collect(),
            sustained: eight(1.0),
            transient: eight(1.2),
            transient_s: 1.0,
        });
        let mut b = policy("b w.o. force");
        b.variant = Some("wo-force".into());
        b.thrust = Some(ThrustResults {
            sustained: eight(0.5),
            transient: eight(0.75),
            ..a.thrust.clone().unwrap()
        });
        let settings = ReportSettings {
            command: "test".into(),
            commit: None,
            eval: EvalConfig {
                seconds: 3.0,
                ..EvalConfig::default()
            },
            protocols: Protocols::default(),
        };
        let files = writer.write(&settings, &[a, b]).unwrap();
        let names: Vec<String> = files
            .figures
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "figure4_thrust.png",
                "bars_table1_hand_loads.png",
                "bars_table2_suspension.png",
                "bars_figure4_thrust.png",
                "traces_1_a.png",
            ],
            "b has no traces"
        );
        let md = std::fs::read_to_string(&files.markdown).unwrap();
        for n in &names {
            assert!(md.contains(&format!("![{n}]({n})")), "{n}");
        }
        let (blue, red) = (colour(0), colour(1));
        for f in &files.figures {
            let (px, w, h) = pixels(f);
            assert_eq!(px.len(), (w * h) as usize);
            let white = count(&px, WHITE);
            assert!(
                white < px.len() * 995 / 1000 && white > px.len() / 3,
                "{}: {white} white",
                f.display()
            );
            assert!(
                count(&px, blue) > 100,
                "{}: policy a not drawn",
                f.display()
            );
        }
        // Both policies on the polar plot and the bars; the paper's HAFO and w.o. Force bars in greys.
        for f in [
            "figure4_thrust.png",
            "bars_table1_hand_loads.png",
            "bars_figure4_thrust.png",
        ] {
            let (px, _, _) = pixels(&dir.join(f));
            assert!(count(&px, red) > 100, "{f}: policy b not drawn");
        }
        for f in ["bars_table1_hand_loads.png", "bars_table2_suspension.png"] {
            let (px, _, _) = pixels(&dir.join(f));
            assert!(count(&px, paper_grey(0)) > 500, "{f}: the paper's HAFO");
            assert!(
                count(&px, paper_grey(1)) > 500,
                "{f}: the paper's w.o. Force"
            );
        }
        // The traces: both columns (hand loads left, suspension right) have data lines.
        let (px, w, _) = pixels(&dir.join("traces_1_a.png"));
        let side = |right: bool| {
            px.iter()
                .enumerate()
                .filter(|(i, p)| {
                    ((*i as u32 % w) >= w / 2) == right && **p == [blue.0, blue.1, blue.2]
                })
                .count()
        };
        assert!(
            side(false) > 1000 && side(true) > 1000,
            "{} {}",
            side(false),
            side(true)
        );
    }

    #[test]
    fn a_file_in_place_of_the_report_folder_is_a_clear_error() {
        let file = std::env::temp_dir().join(format!("hafo_report_file_{}", std::process::id()));
        std::fs::write(&file, b"x").unwrap();
        let err = ReportWriter::prepare(&file, Path::new(crate::plot::DEFAULT_FONT)).unwrap_err();
        assert!(err.to_string().contains("is not a folder"), "{err}");
        let under = file.join("sub");
        let err = ReportWriter::prepare(&under, Path::new(crate::plot::DEFAULT_FONT)).unwrap_err();
        assert!(
            err.to_string().contains("cannot create the folder"),
            "{err}"
        );
        std::fs::remove_file(&file).ok();
    }
}
