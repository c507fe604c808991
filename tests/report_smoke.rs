//! Smoke test of the command lines, per variant: `train_g1 --envs 8 --iterations 2` (metrics.csv and its
//! TensorBoard event file), then `evaluate_g1 --policy DIR/policy.json --report R --envs 4 --seconds 3` on its
//! export (report.md with the three tables, the PNG figures); then the first two variants' policies (HAFO's and
//! a lower-body-only one) and the zero-action baseline side by side in one report (more columns run the same code
//! for longer), and a bad `--report` path failing at once with a clear message.
//!
//! The example binaries are those `cargo test` builds beside the test (it builds every example); the test asks
//! cargo to build them first, which does nothing when they are up to date.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The target folder and the profile folder this test was built in (`target/debug` for `cargo test`).
fn build_dirs() -> (PathBuf, PathBuf) {
    let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("CARGO_TARGET_TMPDIR is target/tmp")
        .to_path_buf();
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile dir>/deps/<test binary>
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test binary in <profile>/deps")
        .to_path_buf();
    (target, profile_dir)
}

/// Builds the two examples with the test's own profile (a no-op after `cargo test` built them) and returns the
/// folder they are in.
fn examples() -> PathBuf {
    let (target, profile_dir) = build_dirs();
    let dir_name = profile_dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("debug")
        .to_string();
    // `cargo test` builds with the `test` profile into target/debug; `--release` into target/release.
    let profile = match dir_name.as_str() {
        "debug" => "test".to_string(),
        "release" => "release".to_string(),
        other => other.to_string(),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| env!("CARGO").to_string());
    let status = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["build", "--quiet", "--profile", &profile])
        .args(["--example", "train_g1", "--example", "evaluate_g1"])
        .arg("--target-dir")
        .arg(&target)
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the examples failed");
    profile_dir.join("examples")
}

fn run(exe: &Path, args: &[&str]) -> Output {
    let out = Command::new(exe)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
    eprintln!(
        "$ {} {}\n{}{}",
        exe.display(),
        args.join(" "),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The variants trained, as `train_g1 --variant` names them (`None`: no flag, the default HAFO run): every
/// variant of `hafo::variant::Variant::ALL`.
const VARIANTS: &[Option<&str>] = &[
    Some("hafo"),
    Some("wo-da"),
    Some("wo-force"),
    Some("upper-fix"),
    Some("upper-ol"),
];

/// A PNG's pixels as RGB triples, with its width and height (the figures are 8-bit RGB).
fn png_pixels(path: &Path) -> (Vec<[u8; 3]>, u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (px, info.width, info.height)
}

/// Checks a figure: its size, that it is neither blank nor solid, and that the first policy's colour (the
/// report's blue) is drawn, and, with `second`, the second's (red).
fn check_figure(path: &Path, size: (u32, u32), second: bool) {
    let (px, w, h) = png_pixels(path);
    assert_eq!((w, h), size, "{}", path.display());
    let white = px.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(
        white > px.len() / 3 && white < px.len() * 99 / 100,
        "{}: {white} of {} pixels white",
        path.display(),
        px.len()
    );
    let count = |c: [u8; 3]| px.iter().filter(|p| **p == c).count();
    assert!(
        count([31, 119, 180]) > 20,
        "{}: the first policy is not drawn",
        path.display()
    );
    if second {
        assert!(
            count([214, 39, 40]) > 20,
            "{}: the second policy is not drawn",
            path.display()
        );
    }
}

/// The event file of a run, read back: the file version, then one event per iteration with every CSV column.
fn check_tensorboard(run_dir: &Path, iterations: usize) {
    let csv = std::fs::read_to_string(run_dir.join("metrics.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let events: Vec<PathBuf> = std::fs::read_dir(run_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("events.out.tfevents."))
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    let ev = hafo::ppo::tensorboard::read_events(&events[0]).unwrap();
    assert_eq!(ev.len(), iterations + 1);
    assert_eq!(ev[0].file_version.as_deref(), Some("brain.Event:2"));
    assert_eq!(ev[iterations].step, iterations as i64 - 1);
    let tags: Vec<&str> = ev[iterations]
        .scalars
        .iter()
        .map(|(t, _)| t.as_str())
        .collect();
    assert_eq!(tags, header);
    assert!(tags.contains(&"lower_body/mean_episode_return") && tags.contains(&"env/force_level"));
}

/// The report in `report`: the tables with a column per name in `columns`, and the figures.
fn check_report(report: &Path, columns: &[&str], out: &Output) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    for line in [
        "table1 hand_force_10N ",
        "table1 hand_force_30N ",
        "table1 hand_force_50N ",
        "table2 suspension ",
        "figure4 sustained max_survived ",
        "figure4 transient_1s max_survived ",
        "# report: ",
    ] {
        assert!(stdout.contains(line), "no {line:?} in the output");
    }
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    let cols = columns.join(" | ");
    let thrust_cols: Vec<String> = columns
        .iter()
        .map(|c| format!("{c} sustained | {c} 1 s"))
        .collect();
    for needle in [
        format!("| Table 1: hand loads | {cols} | HAFO (paper) | upper-OL-lower-RL (paper) |"),
        "| E_upper (rad), 10 N |".into(),
        "| E_upper (rad), 30 N |".into(),
        "| E_upper (rad), 50 N |".into(),
        "| E_vel (m/s), 50 N |".into(),
        "the paper's Table 1".into(),
        format!("| Table 2: suspension | {cols} | HAFO (paper) |"),
        "| Δa (action units) | ".into(),
        "the paper's Table 2".into(),
        format!(
            "| Figure 4: largest thrust survived (N) | {} |",
            thrust_cols.join(" | ")
        ),
        "| 90° (+y: pushes left) |".into(),
        "4 episodes per case (`--envs`), 3 s episodes (`--seconds`), seed 1, α = 1".into(),
        "evaluate_g1 -- --policy ".into(),
    ] {
        assert!(md.contains(&needle), "report.md lacks {needle:?}:\n{md}");
    }
    // The paper's numbers are there (HAFO's Table 1 E_upper at 10 N, its Table 2 Δa).
    assert!(md.contains("| 0.22±0.04 |") && md.contains("| 0.38±0.16 |"));
    let second = columns.len() > 1;
    for (file, size, two) in [
        ("figure4_thrust.png", (1300, 860), second),
        ("bars_table1_hand_loads.png", (1400, 600), second),
        ("bars_table2_suspension.png", (1200, 600), second),
        ("bars_figure4_thrust.png", (900, 600), second),
        ("traces_1_", (1400, 1300), false),
    ] {
        let path = if file.ends_with('_') {
            let found: Vec<PathBuf> = std::fs::read_dir(report)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(file))
                .collect();
            assert_eq!(found.len(), 1, "{file}*: {found:?}");
            found[0].clone()
        } else {
            report.join(file)
        };
        check_figure(&path, size, two);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            md.contains(&format!("]({name})")),
            "report.md does not show {name}"
        );
    }
}

#[test]
fn train_then_report() {
    assert!(
        Path::new(hafo::plot::DEFAULT_FONT).exists(),
        "the report's figures need {} (apt-get install fonts-dejavu-core)",
        hafo::plot::DEFAULT_FONT
    );
    let names_listed: Vec<&str> = VARIANTS.iter().flatten().copied().collect();
    assert_eq!(
        names_listed,
        hafo::variant::Variant::ALL.map(|v| v.name()),
        "the smoke test runs every variant"
    );
    let bin = examples();
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report_smoke");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let mut policies = Vec::new();
    let mut names = Vec::new();
    for variant in VARIANTS {
        let name = variant.unwrap_or("default");
        let run_dir = root.join(format!("run_{name}"));
        let mut args = vec!["--envs", "8", "--iterations", "2", "--no-eval"];
        if let Some(v) = variant {
            args.extend(["--variant", v]);
        }
        args.extend(["--out", run_dir.to_str().unwrap()]);
        let started = std::time::Instant::now();
        let out = run(&bin.join("train_g1"), &args);
        assert!(out.status.success(), "train_g1 {name} failed");
        eprintln!("train_g1 {name}: {:.1} s", started.elapsed().as_secs_f64());
        check_tensorboard(&run_dir, 2);

        let report = root.join(format!("report_{name}"));
        let policy = run_dir.join("policy.json");
        let started = std::time::Instant::now();
        let out = run(
            &bin.join("evaluate_g1"),
            &[
                "--policy",
                policy.to_str().unwrap(),
                "--report",
                report.to_str().unwrap(),
                "--envs",
                "4",
                "--seconds",
                "3",
            ],
        );
        assert!(
            out.status.success(),
            "evaluate_g1 --report for {name} failed"
        );
        eprintln!(
            "evaluate_g1 {name}: {:.1} s",
            started.elapsed().as_secs_f64()
        );
        // The column is named by the recorded variant, else by the run's folder.
        let column = hafo::report::policy_name(&policy);
        check_report(&report, &[column.as_str()], &out);
        policies.push(policy);
        names.push(column);
    }

    // Two variants (both agents; the lower body alone) and the zero-action baseline side by side.
    const SIDE_BY_SIDE: usize = 2;
    let report = root.join("report_all");
    let mut args: Vec<String> = Vec::new();
    for p in &policies[..SIDE_BY_SIDE] {
        args.extend(["--policy".into(), p.to_str().unwrap().into()]);
    }
    args.extend(
        [
            "--zero-actions",
            "--envs",
            "4",
            "--seconds",
            "3",
            "--report",
        ]
        .map(String::from),
    );
    args.push(report.to_str().unwrap().into());
    let started = std::time::Instant::now();
    let out = run(
        &bin.join("evaluate_g1"),
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    assert!(out.status.success(), "evaluate_g1 side by side failed");
    eprintln!(
        "evaluate_g1 side by side: {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let mut columns: Vec<&str> = names[..SIDE_BY_SIDE].iter().map(String::as_str).collect();
    columns.push("zero-actions");
    check_report(&report, &columns, &out);

    // A file where the report folder should be: a clear error before any evaluation.
    let not_a_dir = root.join("a_file");
    std::fs::write(&not_a_dir, b"x").unwrap();
    let started = std::time::Instant::now();
    let out = run(
        &bin.join("evaluate_g1"),
        &[
            "--policy",
            policies[0].to_str().unwrap(),
            "--report",
            not_a_dir.to_str().unwrap(),
        ],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("a_file") && stderr.contains("is not a folder"),
        "{stderr}"
    );
    assert!(
        started.elapsed().as_secs_f64() < 30.0,
        "the bad path was found only after evaluating"
    );
}
