//! Nothing lost when training is killed: `train_g1` is started on a tiny set-up (4 environments × 8 steps,
//! [16, 16] networks, one thread, a checkpoint every 2 iterations, 60 iterations) and killed with SIGKILL up to
//! sixteen times, then resumed each time with `--resume` from the newest checkpoint left, until a run completes. The
//! kills alternate between a seeded random moment of the run and the middle of a checkpoint write: the test
//! watches the output folder, stops the process (SIGSTOP) as soon as a checkpoint's temporary file appears and,
//! if the temporary is still there (the write not yet renamed onto the checkpoint), kills it while stopped, so
//! that the kill is certain to fall inside the write (if the rename won the race, the process continues to the
//! next checkpoint). After every kill the test shows that
//!
//! * every `checkpoint_*.safetensors` left in the output folder loads into a runner, environment state included,
//!   and is bit for bit the uninterrupted run's checkpoint of the same iteration (every tensor and every metadata
//!   entry except the runner configuration, which names the output folder);
//! * every complete row of `metrics.csv` is the uninterrupted run's row of its iteration (timing columns aside);
//!
//! and at the end, that the interrupted run's final checkpoint, policy export and `metrics.csv` (exactly one row
//! per iteration: the rows a killed run logged after its last checkpoint are dropped when the next run resumes)
//! equal the uninterrupted run's. Linux only (`/proc`, signals).
#![cfg(target_os = "linux")]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use hafo::env::{HafoEnvConfig, HafoG1Env};
use hafo::ppo::tensors::{read_safetensors, TensorData, TensorMap};
use hafo::ppo::{Runner, RunnerConfig, TrainConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Iterations of a whole run (ten times as many with `HAFO_LONG_TESTS`).
fn iterations() -> usize {
    60 * common::long_factor() as usize
}

fn flags(out: &Path) -> Vec<String> {
    [
        "--envs",
        "4",
        "--steps",
        "8",
        "--mini-batches",
        "2",
        "--epochs",
        "2",
        "--hidden",
        "16,16",
        "--threads",
        "1",
        "--seed",
        "7",
        "--save-interval",
        "2",
        "--minutes",
        "100",
        "--no-eval",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(["--out".to_string(), out.display().to_string()])
    .collect()
}

fn start(bin: &Path, out: &Path, resume: Option<(&Path, usize)>, log: &str) -> Child {
    let mut args = flags(out);
    match resume {
        Some((ckpt, done)) => args.extend([
            "--resume".to_string(),
            ckpt.display().to_string(),
            "--iterations".to_string(),
            (iterations() - done).to_string(),
        ]),
        None => args.extend(["--iterations".to_string(), iterations().to_string()]),
    }
    let stdout = std::fs::File::create(out.with_extension(format!("{log}.out"))).unwrap();
    let stderr = std::fs::File::create(out.with_extension(format!("{log}.err"))).unwrap();
    Command::new(bin)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .expect("train_g1 starts")
}

/// Waits for `child` to finish (at most 3 minutes) and checks that it succeeded without a panic.
fn finish(mut child: Child, out: &Path, log: &str) {
    let deadline = Instant::now() + Duration::from_secs(180);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("train_g1 ({log}) did not finish in 3 minutes");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let err = std::fs::read_to_string(out.with_extension(format!("{log}.err"))).unwrap();
    assert!(status.success(), "train_g1 ({log}) failed: {status}\n{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `checkpoint_<iteration>.safetensors` files of `dir`, by iteration.
fn checkpoints(dir: &Path) -> BTreeMap<usize, PathBuf> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| {
                    let path = e.ok()?.path();
                    let name = path.file_name()?.to_str()?;
                    let it = name
                        .strip_prefix("checkpoint_")?
                        .strip_suffix(".safetensors")?
                        .parse()
                        .ok()?;
                    Some((it, path))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Temporaries of checkpoint writes (`.checkpoint_<iteration>.safetensors.tmp`) last modified at or after
/// `since`, with their sizes (older ones are left over from an earlier kill).
fn checkpoint_temporaries(dir: &Path, since: SystemTime) -> Vec<(PathBuf, u64)> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| {
                    let e = e.ok()?;
                    let name = e.file_name().into_string().ok()?;
                    if !(name.starts_with(".checkpoint_") && name.ends_with(".safetensors.tmp")) {
                        return None;
                    }
                    let meta = e.metadata().ok()?;
                    (meta.modified().ok()? >= since).then(|| (e.path(), meta.len()))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The state letter of process `pid` (`/proc/<pid>/stat`: R, S, D, T for stopped, Z for a zombie...).
fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (command) state ...": the command may hold spaces and parentheses.
    stat[stat.rfind(')')? + 1..].trim_start().chars().next()
}

fn signal(child: &Child, sig: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).expect("a pid fits pid_t");
    // SAFETY: kill(2) on our own child, which has not been reaped (we hold its `Child`).
    let rc = unsafe { libc::kill(pid, sig) };
    assert_eq!(
        rc,
        0,
        "kill({pid}, {sig}): {}",
        std::io::Error::last_os_error()
    );
}

/// Lets `skip` checkpoint writes of `child` through, then kills it (SIGKILL) in the middle of the next one:
/// each time a new checkpoint temporary appears, the process is stopped (SIGSTOP) and, if the temporary is
/// still there (not yet renamed onto its checkpoint), killed while stopped; if it was renamed in the meantime,
/// the process continues (SIGCONT) to the next checkpoint. Returns the temporary it was killed writing and
/// the bytes written into it by then, or `None` when the run ended first.
fn kill_during_write(
    child: &mut Child,
    dir: &Path,
    since: SystemTime,
    mut skip: usize,
) -> Option<(PathBuf, u64)> {
    let mut seen: Vec<PathBuf> = Vec::new();
    loop {
        if child.try_wait().unwrap().is_some() {
            return None;
        }
        let fresh: Vec<_> = checkpoint_temporaries(dir, since)
            .into_iter()
            .filter(|(p, _)| !seen.contains(p))
            .collect();
        let Some((tmp, _)) = fresh.into_iter().next() else {
            std::thread::sleep(Duration::from_micros(100));
            continue;
        };
        if skip > 0 {
            // Let this write finish.
            while tmp.exists() && child.try_wait().unwrap().is_none() {
                std::thread::sleep(Duration::from_micros(100));
            }
            seen.push(tmp);
            skip -= 1;
            continue;
        }
        signal(child, libc::SIGSTOP);
        let deadline = Instant::now() + Duration::from_secs(10);
        while !matches!(
            process_state(child.id()),
            Some('T' | 't' | 'Z' | 'X') | None
        ) {
            assert!(Instant::now() < deadline, "train_g1 does not stop");
            std::thread::yield_now();
        }
        match std::fs::metadata(&tmp) {
            Ok(meta) => {
                child.kill().unwrap();
                child.wait().unwrap();
                return Some((tmp, meta.len()));
            }
            Err(_) => {
                // Renamed before the stop: the next one.
                signal(child, libc::SIGCONT);
                seen.push(tmp);
            }
        }
    }
}

/// Bit patterns of a tensor's elements.
fn bits(data: &TensorData) -> Vec<u64> {
    match data {
        TensorData::F32(v) => v.iter().map(|x| u64::from(x.to_bits())).collect(),
        TensorData::F64(v) => v.iter().map(|x| x.to_bits()).collect(),
        TensorData::I64(v) => v.iter().map(|&x| x as u64).collect(),
        TensorData::U8(v) => v.iter().map(|&x| u64::from(x)).collect(),
    }
}

/// Checks that two checkpoints hold the same state (every tensor bit for bit, every metadata entry but the
/// runner configuration).
fn assert_same_state(a: &TensorMap, b: &TensorMap, what: &str) {
    assert_eq!(
        a.tensors.keys().collect::<Vec<_>>(),
        b.tensors.keys().collect::<Vec<_>>(),
        "{what}: tensor names"
    );
    for (name, t) in &a.tensors {
        let u = &b.tensors[name];
        assert_eq!(t.shape, u.shape, "{what}: shape of {name}");
        assert!(
            bits(&t.data) == bits(&u.data),
            "{what}: tensor {name} differs"
        );
    }
    let strip = |m: &BTreeMap<String, String>| {
        let mut m = m.clone();
        m.remove("runner_config");
        m
    };
    assert_eq!(strip(&a.metadata), strip(&b.metadata), "{what}: metadata");
}

/// `metrics.csv` rows without the three timing columns, by line; a last line without its newline is left out.
fn rows(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap_or_default();
    text.split_inclusive('\n')
        .skip(1)
        .filter(|l| l.ends_with('\n'))
        .map(|l| {
            let cells: Vec<&str> = l.trim_end().split(',').collect();
            cells[..cells.len().saturating_sub(3)].join(",")
        })
        .collect()
}

/// A runner built from the configuration files `train_g1` wrote into `dir`, to load checkpoints into.
fn loader(dir: &Path) -> Runner<HafoG1Env> {
    let env: HafoEnvConfig =
        serde_json::from_str(&std::fs::read_to_string(dir.join("env_config.json")).unwrap())
            .unwrap();
    let train: TrainConfig =
        serde_json::from_str(&std::fs::read_to_string(dir.join("train_config.json")).unwrap())
            .unwrap();
    // train_g1's runner labels its checkpoints with the training variant (the default, HAFO, here).
    let variant = hafo::variant::Variant::Hafo.name().to_string();
    let cfg = RunnerConfig {
        print_interval: 0,
        labels: [(hafo::variant::VARIANT_LABEL.to_string(), variant)].into(),
        ..RunnerConfig::default()
    };
    Runner::new(HafoG1Env::new(env).unwrap(), train, cfg).unwrap()
}

/// Every checkpoint left in `dir` loads and equals the reference's; every complete metrics row is the
/// reference's. Returns the newest checkpoint.
fn check_left(
    dir: &Path,
    reference: &Path,
    loader: &mut Option<Runner<HafoG1Env>>,
    loads: &mut usize,
) -> Option<(usize, PathBuf)> {
    let found = checkpoints(dir);
    if !found.is_empty() && loader.is_none() {
        *loader = Some(self::loader(dir));
    }
    for (it, path) in &found {
        let runner = loader.as_mut().expect("built above");
        let env_restored = runner
            .load_checkpoint(path)
            .unwrap_or_else(|e| panic!("{} does not load: {e}", path.display()));
        assert!(
            env_restored,
            "{}: environment state restored",
            path.display()
        );
        assert_eq!(runner.iteration(), *it);
        *loads += 1;
        let a = read_safetensors(path).unwrap();
        let b = read_safetensors(&reference.join(format!("checkpoint_{it}.safetensors"))).unwrap();
        assert_same_state(&a, &b, &path.display().to_string());
    }
    let (got, want) = (rows(dir), rows(reference));
    assert!(got.len() <= want.len() + iterations(), "{} rows", got.len());
    for row in &got {
        let it: usize = row.split(',').next().unwrap().parse().unwrap();
        assert_eq!(row, &want[it], "metrics.csv row of iteration {it}");
    }
    found.into_iter().next_back()
}

#[test]
fn killed_training_resumes_bit_for_bit() {
    let bin = common::example_binary("train_g1");
    let root = std::env::temp_dir().join(format!("hafo_kill_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let (reference, killed) = (root.join("reference"), root.join("killed"));

    // The uninterrupted run.
    let t0 = Instant::now();
    finish(
        start(&bin, &reference, None, "reference"),
        &reference,
        "reference",
    );
    let run_time = t0.elapsed();
    assert_eq!(checkpoints(&reference).len(), iterations() / 2);
    assert_eq!(rows(&reference).len(), iterations());
    let checkpoint_bytes = std::fs::metadata(reference.join("checkpoint_2.safetensors"))
        .unwrap()
        .len();

    // Kill, check, resume: sixteen kills, alternately at a random moment and in the middle of a checkpoint
    // write (after letting 0 to 2 writes through), then a run to the end.
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut loader = None;
    let mut resume: Option<(usize, PathBuf)> = None;
    let (mut kills, mut during_write, mut loads) = (0, 0, 0);
    // 160 with HAFO_LONG_TESTS.
    let rounds = 16 * common::long_factor() as usize;
    for round in 0..rounds {
        let log = format!("run{round}");
        let r = resume.as_ref().map(|(it, p)| (p.as_path(), *it));
        let since = SystemTime::now();
        let mut child = start(&bin, &killed, r, &log);
        let started = Instant::now();
        let how = if round % 2 == 1 {
            match kill_during_write(&mut child, &killed, since, rng.random_range(0..3)) {
                Some((tmp, written)) => {
                    kills += 1;
                    during_write += 1;
                    let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
                    assert!(tmp.exists(), "{name} is left");
                    format!(
                        "killed writing {name} ({written} bytes written; a checkpoint has about \
                         {checkpoint_bytes})"
                    )
                }
                None => "the run ended before the checkpoint write".to_owned(),
            }
        } else {
            // A moment of this run: a fraction of the time the iterations left take.
            let fraction: f64 = rng.random_range(0.05..0.4);
            let left = iterations() - resume.as_ref().map_or(0, |(it, _)| *it);
            std::thread::sleep(run_time.mul_f64(fraction * left as f64 / iterations() as f64));
            if child.try_wait().unwrap().is_some() {
                "the run ended before the kill".to_owned()
            } else {
                // SIGKILL.
                child.kill().unwrap();
                kills += 1;
                format!(
                    "killed at a random moment ({:.0} % of the run's time)",
                    100.0 * fraction
                )
            }
        };
        let status = child.wait().unwrap();
        let err = std::fs::read_to_string(killed.with_extension(format!("{log}.err"))).unwrap();
        assert!(!err.contains("panicked"), "{err}");
        println!(
            "round {round}: {how} after {:.2} s ({status}); checkpoints left {:?}",
            started.elapsed().as_secs_f64(),
            checkpoints(&killed).keys().collect::<Vec<_>>()
        );
        if let Some(newest) = check_left(&killed, &reference, &mut loader, &mut loads) {
            resume = Some(newest);
        }
        if resume.as_ref().is_some_and(|(it, _)| *it == iterations()) {
            // That run finished before its kill.
            break;
        }
    }
    if resume.as_ref().is_none_or(|(it, _)| *it < iterations()) {
        let r = resume.as_ref().map(|(it, p)| (p.as_path(), *it));
        finish(start(&bin, &killed, r, "last"), &killed, "last");
    }
    check_left(&killed, &reference, &mut loader, &mut loads);
    println!(
        "{kills} kills, {during_write} of them while a checkpoint was being written; {loads} loads of the \
         checkpoints left after each kill, every one equal to the uninterrupted run's; reference run {:.2} s",
        run_time.as_secs_f64()
    );
    assert!(
        during_write >= 1,
        "no kill landed in a checkpoint write ({kills} kills)"
    );

    // The end: the same final state, export and log as the uninterrupted run.
    let (a, b) = (checkpoints(&killed), checkpoints(&reference));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert_same_state(
        &read_safetensors(&a[&iterations()]).unwrap(),
        &read_safetensors(&b[&iterations()]).unwrap(),
        "final checkpoint",
    );
    for file in ["policy.safetensors", "policy.json"] {
        assert_eq!(
            std::fs::read(killed.join(file)).unwrap(),
            std::fs::read(reference.join(file)).unwrap(),
            "{file}"
        );
    }
    assert_eq!(rows(&killed), rows(&reference), "metrics.csv");
    // A temporary left by a kill is the one the next run writes again (it resumes before that checkpoint):
    // nothing is left at the end.
    let litter: Vec<String> = std::fs::read_dir(&killed)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(litter.is_empty(), "temporaries left: {litter:?}");
    let _ = std::fs::remove_dir_all(&root);
}
