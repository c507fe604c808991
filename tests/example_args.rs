//! Garbage on the command line: every example of the workspace is run with bad flags and bad values, one at a
//! time (numbers that are NaN, infinite, negative, zero where at least 1 is needed, out of range, overflowing,
//! not numbers, empty; lists with empty or bad items; unknown choices; paths that do not exist, are directories
//! or are not the expected file; output paths that cannot be created; unknown flags; flags without their value).
//! Each run must exit with a non-zero code and a message on stderr that names the flag or the value, and
//! stderr must not contain "panicked". The other arguments of a run keep it tiny (one iteration, one
//! environment, a fraction of a second of simulation) so that a value wrongly accepted shows as a success, not
//! as a long run; those base arguments alone are run first and must succeed (where they can run without an
//! input file), and every example file of the workspace must be in the list. A run taking more than a minute
//! fails (a value accepted that should not be). About 20 s in the test profile (500 runs), plus building the
//! examples when `cargo test` has not.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a flag takes, which decides its garbage values.
#[derive(Clone, Copy)]
enum Kind {
    /// A whole number >= 1.
    Count,
    /// A thread count where 0 means all cores (at most 1024).
    Threads,
    /// Any u64.
    Seed,
    /// A comma-separated list of u64.
    Seeds,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// Any finite number.
    Finite,
    /// A number in [0, 1].
    Fraction,
    /// One of a few names.
    Choice,
    /// A comma-separated list of whole numbers >= 1.
    Counts,
    /// A comma-separated list of finite numbers >= 0.
    NonNegatives,
    /// A file that must exist and be readable as what the flag wants.
    Input,
    /// A file or folder to write.
    Output,
}

/// Bad values for a flag of `kind`; `empty_dir` is an empty folder (a folder is not a file, and holds no
/// motion files).
fn garbage(kind: Kind, empty_dir: &str) -> Vec<String> {
    const OVERFLOW: &str = "99999999999999999999999999";
    let values: &[&str] = match kind {
        Kind::Count => &["0", "-1", "1.5", "abc", "", "nan", OVERFLOW, "0x10"],
        Kind::Threads => &["-1", "1.5", "abc", "", OVERFLOW, "5000"],
        Kind::Seed => &["-1", "1.5", "abc", "", OVERFLOW],
        Kind::Seeds => &["", ",", "8,,8", "8,abc", "-1", "nan"],
        Kind::Positive => &["0", "-1", "nan", "inf", "-inf", "abc", "", "1e999"],
        Kind::NonNegative => &["-1", "nan", "inf", "abc", "", "1e999"],
        Kind::Finite => &["nan", "inf", "-inf", "abc", "", "1e999"],
        Kind::Fraction => &["-0.1", "1.5", "nan", "inf", "abc", ""],
        Kind::Choice => &["ghost", "", "ALL"],
        Kind::Counts => &["", ",", "8,,8", "8,abc", "0", "-1", "nan"],
        Kind::NonNegatives => &["", ",", "-1", "nan", "abc", "0.01,inf"],
        // Not "/": a flag that takes a folder (--motions) would walk the whole file system.
        Kind::Input => &["/nonexistent/hafo/file", empty_dir, "/dev/null"],
        Kind::Output => &["/dev/null/cannot/be/created"],
    };
    values.iter().map(|v| v.to_string()).collect()
}

/// plot_training's default font.
const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// One example: its name, the arguments that keep a run tiny, its flags.
struct Example {
    name: &'static str,
    base: Vec<String>,
    /// The base arguments alone run successfully (checked first, so that a garbage run that fails, fails
    /// because of the garbage). False where the base needs an input file the test does not have, would
    /// write into the source tree, or fails by design (an unsolved task).
    base_runs: bool,
    flags: Vec<(&'static str, Kind)>,
    /// Whole argument lists that must fail (positional arguments, switches, odd combinations).
    extra: Vec<Vec<String>>,
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn examples(tmp: &Path) -> Vec<Example> {
    use Kind::*;
    let out = tmp.join("out").display().to_string();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("hafo-robots/tests/data");
    let reference = data.join("g1_pinocchio.json").display().to_string();
    vec![
        Example {
            name: "train_g1",
            base_runs: true,
            base: strings(&[
                "--iterations",
                "1",
                "--envs",
                "2",
                "--steps",
                "2",
                "--mini-batches",
                "1",
                "--hidden",
                "8",
                "--threads",
                "1",
                "--no-eval",
                "--minutes",
                "0.05",
                "--out",
                &out,
            ]),
            flags: vec![
                ("--envs", Count),
                ("--iterations", Count),
                ("--threads", Count),
                ("--epochs", Count),
                ("--mini-batches", Count),
                ("--steps", Count),
                ("--eval-envs", Count),
                ("--save-interval", Count),
                ("--minutes", Positive),
                ("--lr", Positive),
                ("--seed", Seed),
                ("--hidden", Counts),
                ("--entropy", NonNegatives),
                ("--init-std", Counts),
                ("--solver", Counts),
                ("--preset", Choice),
                ("--variant", Choice),
                ("--resume", Input),
                ("--motions", Input),
                ("--out", Output),
            ],
            extra: vec![
                strings(&["--threads", "5000"]),
                strings(&["--envs", "100000"]),
            ],
        },
        Example {
            name: "evaluate_g1",
            base_runs: true,
            base: strings(&[
                "--zero-actions",
                "--protocol",
                "none",
                "--envs",
                "1",
                "--seconds",
                "2.1",
                "--threads",
                "1",
            ]),
            flags: vec![
                ("--envs", Count),
                ("--threads", Count),
                ("--seed", Seed),
                ("--seconds", Positive),
                ("--alpha", Fraction),
                ("--protocol", Choice),
                ("--motions", Input),
            ],
            // Without --zero-actions: the policy file decides.
            extra: vec![
                strings(&["--policy", "/nonexistent/policy.json"]),
                strings(&["--policy", "/dev/null"]),
            ],
        },
        Example {
            name: "training_falls",
            base_runs: true,
            base: strings(&[
                "--envs",
                "1",
                "--seconds",
                "0.1",
                "--threads",
                "1",
                "--level",
                "0.5",
            ]),
            flags: vec![
                ("--envs", Count),
                ("--threads", Count),
                ("--seed", Seed),
                ("--seconds", Positive),
                ("--level", Fraction),
                ("--alpha", Fraction),
                ("--policy", Input),
            ],
            extra: vec![strings(&["--policy", "/dev/null"])],
        },
        Example {
            name: "export_deploy",
            base_runs: false,
            base: vec![],
            flags: vec![("--policy", Input)],
            extra: vec![vec![], strings(&["--out", "/dev/null/cannot/be/created"])],
        },
        Example {
            name: "export_mjcf",
            base_runs: true,
            base: strings(&["--robot", "g1", "--out", &format!("{out}.xml")]),
            flags: vec![
                ("--robot", Choice),
                ("--integrator", Choice),
                ("--cone", Choice),
                ("--gains", Choice),
                ("--dt", Positive),
                ("--gains-scale", NonNegative),
                ("--armature", NonNegative),
                ("--out", Output),
            ],
            extra: vec![vec![], strings(&["--robot", "g1"])],
        },
        Example {
            name: "g1_stand",
            base_runs: true,
            base: strings(&["--seconds", "0.01"]),
            flags: vec![
                ("--gains-scale", NonNegative),
                ("--dt", Positive),
                ("--seconds", NonNegative),
                ("--armature", NonNegative),
                ("--push-newtons", Finite),
                ("--push-seconds", NonNegative),
                ("--push-direction", Finite),
            ],
            extra: vec![],
        },
        Example {
            name: "model_table",
            base_runs: true,
            base: vec![],
            flags: vec![],
            extra: vec![
                strings(&["ghost"]),
                strings(&[""]),
                strings(&["--help"]),
                strings(&["g1", "extra"]),
            ],
        },
        Example {
            name: "onnx_check",
            base_runs: false,
            base: strings(&["--out", &out]),
            flags: vec![("--policy", Input), ("--samples", Count), ("--seed", Seed)],
            extra: vec![],
        },
        Example {
            name: "plot_training",
            base_runs: false,
            base: strings(&["--out", &format!("{out}.png")]),
            // Without the default font every run stops at the font: then only --font is tried.
            flags: if Path::new(FONT).is_file() {
                vec![("--metrics", Input), ("--font", Input)]
            } else {
                vec![("--font", Input)]
            },
            extra: vec![],
        },
        Example {
            name: "teleop_ik",
            base_runs: true,
            base: strings(&["--quiet"]),
            flags: vec![("--dt", Positive)],
            extra: vec![
                strings(&["/nonexistent/poses.csv"]),
                strings(&["/"]),
                strings(&["/dev/null", "/dev/null"]),
                strings(&["/dev/null"]),
            ],
        },
        Example {
            name: "verify_dynamics",
            base_runs: false,
            base: vec![],
            flags: vec![],
            extra: vec![
                vec![],
                strings(&["--reference", "/nonexistent.json", "--robot", "g1"]),
                strings(&["--reference", "/dev/null", "--robot", "g1"]),
                strings(&["--reference", &reference, "--robot", "ghost"]),
                strings(&["--reference", &reference, "--urdf", "/nonexistent.urdf"]),
                strings(&["--reference", &reference, "--urdf", "/dev/null"]),
                strings(&["--reference", &reference, "--robot", "g1", "--urdf", "x"]),
                strings(&["--reference", &reference, "--reference", &reference]),
            ],
        },
        Example {
            name: "point_mass",
            // One iteration does not solve the task: exit code 1 by design.
            base_runs: false,
            base: strings(&["--iterations", "1"]),
            flags: vec![("--iterations", Count), ("--threads", Count)],
            extra: vec![],
        },
        Example {
            name: "coop_point_mass",
            // One iteration does not solve the task: exit code 1 by design.
            base_runs: false,
            base: strings(&["--iterations", "1"]),
            flags: vec![("--iterations", Count), ("--threads", Count)],
            extra: vec![],
        },
        Example {
            name: "rsl_rl_case",
            base_runs: false,
            base: vec![],
            flags: vec![],
            extra: vec![
                strings(&["/dev/null/cannot/be/created.json"]),
                strings(&["a.json", "b.json"]),
            ],
        },
        Example {
            name: "bench_update",
            base_runs: true,
            base: strings(&["--threads", "1", "--epochs", "1"]),
            flags: vec![
                ("--threads", Counts),
                ("--repeats", Count),
                ("--epochs", Count),
                ("--block-rows", Count),
            ],
            extra: vec![],
        },
        Example {
            name: "soak",
            base_runs: true,
            base: strings(&["--steps", "8", "--envs", "2", "--threads", "1"]),
            flags: vec![
                ("--steps", Count),
                ("--envs", Count),
                ("--threads", Threads),
                ("--seed", Seed),
                ("--amplitude", NonNegative),
                ("--bad-action-rate", Fraction),
            ],
            extra: vec![strings(&["--envs", "100000"])],
        },
        Example {
            name: "convergence_study",
            base_runs: true,
            base: strings(&["--targets", "1", "--budget", "1"]),
            flags: vec![
                ("--seeds", Seeds),
                ("--targets", Count),
                ("--budget", Count),
                ("--ticks", Count),
            ],
            extra: vec![],
        },
    ]
}

/// Runs `bin args` in `cwd` (at most a minute); returns (success, stderr).
fn run(bin: &Path, args: &[String], cwd: &Path) -> (bool, String) {
    let err_path = cwd.join("stderr.txt");
    let mut child = Command::new(bin)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("{} does not start: {e}", bin.display()));
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{} {args:?} ran for more than a minute: the garbage was accepted",
                bin.display()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    (
        status.success(),
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

#[test]
fn every_example_refuses_garbage_arguments_cleanly() {
    let tmp = std::env::temp_dir().join(format!("hafo_example_args_{}", std::process::id()));
    let empty = tmp.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let empty = empty.display().to_string();
    // Every example of the workspace is listed.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found: Vec<String> = Vec::new();
    for dir in [
        "examples",
        "hafo-dynamics/examples",
        "hafo-robots/examples",
        "hafo-ik/examples",
    ]
    .into_iter()
    .chain([
        "hafo-forces/examples",
        "hafo-rewards/examples",
        "hafo-ppo/examples",
    ]) {
        if let Ok(entries) = std::fs::read_dir(root.join(dir)) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(stem) = name.strip_suffix(".rs") {
                    found.push(stem.to_owned());
                }
            }
        }
    }
    let listed: Vec<&str> = examples(&tmp).iter().map(|e| e.name).collect();
    for name in &found {
        assert!(
            listed.contains(&name.as_str()),
            "example {name} is not in the list of this test"
        );
    }
    let mut failures = Vec::new();
    let mut runs = 0;
    for ex in examples(&tmp) {
        let bin: PathBuf = common::example_binary(ex.name);
        if ex.base_runs {
            let (ok, stderr) = run(&bin, &ex.base, &tmp);
            assert!(
                ok,
                "{} {:?} (the base arguments) failed:\n{stderr}",
                ex.name, ex.base
            );
        }
        let mut cases: Vec<(Vec<String>, Vec<String>)> = Vec::new();
        for &(flag, kind) in &ex.flags {
            for value in garbage(kind, &empty) {
                let mut args = ex.base.clone();
                args.extend([flag.to_string(), value.clone()]);
                // The flag or, when it says more, the value.
                let mut names = vec![flag.to_string()];
                if value.len() > 1 {
                    names.push(value);
                }
                cases.push((args, names));
            }
            // The flag without its value.
            let mut args = ex.base.clone();
            args.push(flag.to_string());
            cases.push((args, vec![flag.to_string()]));
        }
        for bad in ["--bogus", "--envs=3", "-"] {
            let mut args = ex.base.clone();
            args.push(bad.to_string());
            cases.push((args, vec![bad.to_string(), "usage".into(), "FILE".into()]));
        }
        for args in &ex.extra {
            // Any argument, or a usage line, may be what the message names.
            let mut names: Vec<String> = args.iter().filter(|a| !a.is_empty()).cloned().collect();
            names.extend(["usage".to_string(), "required".to_string()]);
            cases.push((args.clone(), names));
        }
        for (args, names) in cases {
            runs += 1;
            let (ok, stderr) = run(&bin, &args, &tmp);
            let named = names.iter().any(|n| stderr.contains(n.as_str()));
            if ok || stderr.contains("panicked") || !named {
                failures.push(format!(
                    "{} {args:?}: exit {}, stderr:\n{stderr}",
                    ex.name,
                    if ok { "success" } else { "failure" }
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    println!("{runs} runs, {} failures", failures.len());
    assert!(
        failures.is_empty(),
        "{} of {runs} runs did not fail cleanly:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
