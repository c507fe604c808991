//! The runner's TensorBoard event file read back: every record's CRCs check, the first event is the file version,
//! then one event per iteration whose tags are the `metrics.csv` columns and whose values are its cells. With
//! `HAFO_PYTHON` pointing to a Python that has the `tensorboard` package, TensorBoard's own reader reads the file
//! too.

use std::path::{Path, PathBuf};

use hafo_ppo::envs::{PointMassConfig, PointMassEnv};
use hafo_ppo::tensorboard::{read_events, FILE_VERSION};
use hafo_ppo::{NetworkConfig, PpoConfig, Runner, RunnerConfig, TrainConfig};

fn train(dir: &Path, tensorboard: bool, iterations: usize) {
    let _ = std::fs::remove_dir_all(dir);
    let net = NetworkConfig {
        actor_hidden: vec![8],
        critic_hidden: vec![8],
        ..NetworkConfig::default()
    };
    let train = TrainConfig {
        ppo: PpoConfig {
            num_steps_per_env: 8,
            ..PpoConfig::default()
        },
        agents: vec![net.clone(), net],
        tensorboard,
        ..TrainConfig::default()
    };
    let env = PointMassEnv::new(PointMassConfig {
        num_envs: 8,
        two_agents: true,
        ..PointMassConfig::default()
    });
    let cfg = RunnerConfig {
        log_dir: Some(dir.to_path_buf()),
        print_interval: 0,
        ..RunnerConfig::default()
    };
    Runner::new(env, train, cfg)
        .unwrap()
        .learn(iterations)
        .unwrap();
}

fn event_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("events.out.tfevents."))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn event_file_holds_every_csv_column_per_iteration() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hafo_ppo_tensorboard");
    train(&dir, true, 3);
    let files = event_files(&dir);
    assert_eq!(files.len(), 1, "{files:?}");
    let events = read_events(&files[0]).unwrap();
    assert_eq!(events.len(), 4, "file version + 3 iterations");
    assert_eq!(events[0].file_version.as_deref(), Some(FILE_VERSION));
    assert!(events[0].scalars.is_empty());
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // Per-agent columns of both agents are there (rsl_rl-style `agent/field` tags).
    assert!(header.contains(&"x/mean_episode_return") && header.contains(&"y/value_loss"));
    for (k, (line, event)) in lines.zip(&events[1..]).enumerate() {
        assert_eq!(event.step, k as i64);
        assert!(event.file_version.is_none());
        assert!(event.wall_time >= events[0].wall_time);
        let tags: Vec<&str> = event.scalars.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(tags, header);
        for ((tag, value), cell) in event.scalars.iter().zip(line.split(',')) {
            let expected: f64 = cell.parse().unwrap();
            if expected.is_nan() {
                assert!(value.is_nan(), "{tag}: {value} vs NaN");
            } else {
                assert_eq!(*value, expected as f32, "{tag} at iteration {k}");
            }
        }
    }
    python_reads(&files[0], &events);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn switched_off_writes_no_event_file() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hafo_ppo_tensorboard_off");
    train(&dir, false, 1);
    assert!(dir.join("metrics.csv").exists());
    assert!(event_files(&dir).is_empty());
    // Configurations written before the field existed read as on.
    let old: TrainConfig = serde_json::from_str(r#"{"threads": 1}"#).unwrap();
    assert!(old.tensorboard);
    let _ = std::fs::remove_dir_all(&dir);
}

/// TensorBoard's own reader (its record reader checks the CRCs too) must see the same steps, tags and values.
fn python_reads(file: &Path, events: &[hafo_ppo::tensorboard::Event]) {
    let Some(python) = std::env::var_os("HAFO_PYTHON") else {
        eprintln!(
            "HAFO_PYTHON not set: TensorBoard's own reader not run (our reader checked the file)"
        );
        return;
    };
    let script = r#"
import json, math, sys
try:
    from tensorboard.backend.event_processing.event_file_loader import LegacyEventFileLoader
except ImportError as e:
    print("NO_TENSORBOARD", e)
    sys.exit(0)
out = []
for ev in LegacyEventFileLoader(sys.argv[1]).Load():
    if ev.file_version:
        out.append(["version", ev.file_version])
    for v in ev.summary.value:
        x = v.simple_value
        out.append([ev.step, v.tag, None if math.isnan(x) else x])
print(json.dumps(out))
"#;
    let run = std::process::Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(file)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{python:?} failed: {stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    if stdout.starts_with("NO_TENSORBOARD") {
        eprintln!("{python:?} has no tensorboard package ({stdout}): its reader not run");
        return;
    }
    let rows: Vec<serde_json::Value> = serde_json::from_str(&stdout).unwrap();
    let mut expected = vec![serde_json::json!(["version", FILE_VERSION])];
    for e in &events[1..] {
        for (tag, v) in &e.scalars {
            let v = if v.is_nan() {
                serde_json::Value::Null
            } else {
                serde_json::json!(f64::from(*v))
            };
            expected.push(serde_json::json!([e.step, tag, v]));
        }
    }
    assert_eq!(rows, expected);
    eprintln!(
        "TensorBoard's reader agrees on {} scalar values",
        rows.len() - 1
    );
}
