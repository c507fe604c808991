//! Checks a robot model's dynamics against a Pinocchio reference file.
//!
//! ```text
//! cargo run --release --example verify_dynamics -- --reference FILE.json (--urdf FILE.urdf | --robot g1|h1_2)
//! ```
//!
//! The base (free flyer or fixed) follows the file's `free_flyer` field. For a URDF, what the loader tolerated
//! (the load report, `docs/reliability.md`) is printed to stderr first, one `tolerated: ...` line each. Prints
//! one line per quantity, `quantity max_abs_error max_mixed_error` (mixed error = |ours - ref| / (1 + |ref|)),
//! then `max mixed error: X`. Exit status: 0 when X <= 1e-8, 1 when it is larger, 2 on bad arguments or files
//! (a model that does not fit the file is a bad file: it never panics).

use std::process::ExitCode;

use hafo::robots::reference::{compare, Reference};
use hafo::robots::{g1_29dof_with, h1_2_with, load_urdf_file_with_report, LoadOptions, RobotError};

/// The pass threshold on the largest mixed error.
const THRESHOLD: f64 = 1e-8;

const USAGE: &str =
    "usage: verify_dynamics --reference FILE.json (--urdf FILE.urdf | --robot g1|h1_2)";

/// Where the model comes from.
#[derive(Debug)]
enum Source {
    Urdf(String),
    Robot(String),
}

/// The parsed command line.
#[derive(Debug)]
struct Args {
    reference: String,
    source: Source,
}

/// Parses `--reference FILE` and exactly one of `--urdf FILE` / `--robot NAME` (also `--flag=value`).
fn parse_args(args: impl Iterator<Item = String>) -> Result<Args, String> {
    let mut reference = None;
    let mut urdf = None;
    let mut robot = None;
    let mut args = args.peekable();
    while let Some(arg) = args.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_owned(), Some(v.to_owned())),
            _ => (arg.clone(), None),
        };
        let slot = match flag.as_str() {
            "--reference" => &mut reference,
            "--urdf" => &mut urdf,
            "--robot" => &mut robot,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        };
        let value = match inline {
            Some(v) => v,
            None => args
                .next()
                .ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?,
        };
        if slot.replace(value).is_some() {
            return Err(format!("{flag} given twice\n{USAGE}"));
        }
    }
    let reference = reference.ok_or_else(|| format!("--reference is required\n{USAGE}"))?;
    let source = match (urdf, robot) {
        (Some(u), None) => Source::Urdf(u),
        (None, Some(r)) => Source::Robot(r),
        (Some(_), Some(_)) => return Err(format!("give --urdf or --robot, not both\n{USAGE}")),
        (None, None) => return Err(format!("one of --urdf or --robot is required\n{USAGE}")),
    };
    Ok(Args { reference, source })
}

/// Builds the model and compares; `Err` is a bad file or argument.
fn run(args: &Args) -> Result<f64, String> {
    let reference = Reference::from_file(&args.reference)
        .map_err(|e| format!("--reference {}: {e}", args.reference))?;
    let options = if reference.free_flyer {
        LoadOptions::free_flyer()
    } else {
        LoadOptions::fixed_base()
    };
    let model = match &args.source {
        Source::Urdf(path) => load_urdf_file_with_report(path, &options).map(|(model, report)| {
            for item in &report {
                eprintln!("verify_dynamics: tolerated: {item}");
            }
            if report.changes_dynamics() {
                eprintln!(
                    "verify_dynamics: an inertia was projected or regularised (above): the dynamics differ \
                     from Pinocchio's on this file by that much"
                );
            }
            model
        }),
        Source::Robot(name) => match name.as_str() {
            "g1" | "g1_29dof" => g1_29dof_with(&options).map(|s| s.model),
            "h1_2" | "h1-2" => h1_2_with(&options).map(|s| s.model),
            other => Err(RobotError::UnknownName {
                what: "built-in robot (expected g1 or h1_2)",
                name: other.to_owned(),
            }),
        },
    }
    .map_err(|e| match &args.source {
        Source::Urdf(path) => format!("--urdf {path}: {e}"),
        Source::Robot(name) => format!("--robot {name}: {e}"),
    })?;
    let report = compare(&model, &reference).map_err(|e| e.to_string())?;
    print!("{report}");
    let worst = report.max_mixed_error();
    println!("max mixed error: {worst:.3e}");
    Ok(worst)
}

fn main() -> ExitCode {
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(message) => {
            eprintln!("verify_dynamics: {message}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        // NaN fails too.
        Ok(worst) if worst <= THRESHOLD => ExitCode::SUCCESS,
        Ok(worst) => {
            eprintln!("verify_dynamics: max mixed error {worst:.3e} exceeds {THRESHOLD:e}");
            ExitCode::from(1)
        }
        Err(message) => {
            eprintln!("verify_dynamics: {message}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Args, String> {
        parse_args(s.split_whitespace().map(str::to_owned))
    }

    #[test]
    fn arguments() {
        let a = parse("--reference r.json --robot g1").unwrap();
        assert_eq!(a.reference, "r.json");
        assert!(matches!(a.source, Source::Robot(ref r) if r == "g1"));
        let a = parse("--urdf=x.urdf --reference=r.json").unwrap();
        assert!(matches!(a.source, Source::Urdf(ref u) if u == "x.urdf"));
        assert!(parse("--robot g1").unwrap_err().contains("--reference"));
        assert!(parse("--reference r --robot g1 --urdf u")
            .unwrap_err()
            .contains("not both"));
        assert!(parse("--reference r").unwrap_err().contains("required"));
        assert!(parse("--reference").unwrap_err().contains("needs a value"));
        assert!(parse("--reference r --robot g1 --bogus")
            .unwrap_err()
            .contains("--bogus"));
        assert!(parse("--reference a --reference b --robot g1")
            .unwrap_err()
            .contains("twice"));
    }
}
