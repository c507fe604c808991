//! Trains HAFO's two agents (lower body 15 actions, upper body 14) on the G1 environment with hafo-ppo, or one of
//! the paper's baselines (`--variant`), then evaluates the exported policy on the paper's Table 1 protocol (hand
//! loads of 10, 30 and 50 N).
//!
//! `cargo run --release --example train_g1 [-- --preset cpu|paper --minutes M --iterations N --envs N --seed S
//! --threads K --out DIR --resume CKPT --hidden 256,128,64 --epochs E --mini-batches B --steps T --lr LR
//! --entropy C[,C_upper] --init-std S[,S_upper] --max-std S|none[,S_upper|none] --anneal-std LEVEL,SIGMA|none --solver SWEEPS[,TOL] --eval-envs N --no-eval --no-tensorboard
//! --save-interval K --variant hafo|wo-da|wo-force|upper-fix|upper-ol --env-block K]`
//!
//! `--variant` picks what is trained (`hafo::variant`, docs/reproducing.md "Variants"): HAFO's two agents with
//! every force (`hafo`, the default), or one of the paper's baselines: the lower-body agent alone with the arms
//! open-loop on the reference (`wo-da`), both agents without the pelvis spring and the hand loads (`wo-force`),
//! the lower-body agent trained with the arms held at the default pose (`upper-fix`), or the lower-body agent
//! with open-loop arms and no spring or hand loads (`upper-ol`). The exports record it (`policy.json`,
//! `deploy.json`, the ONNX metadata), the checkpoints too: `--resume` needs the checkpoint's variant.
//!
//! Data-parallel (built with `--features mpi`): `mpirun -np R target/release/examples/train_g1 --envs E ...` runs R
//! ranks of E environments each (global indices `rank·E ..`), with bit-identical weights on every rank; rank 0
//! prints, logs and writes every output (docs/scaling.md). Under mpirun the sums over environments are taken in
//! reduction blocks of 32 environments (`--env-block K` sets another size; it must divide E), so any rank count
//! with the same global environments gives the same run bit for bit (`mpirun -np 1 ... --envs R·E` too), and a
//! plain process reproduces it with `--envs R·E --env-block 32`. Started without mpirun (and `--env-block`),
//! it takes every sum in one block: the single-process numbers, the same with and without the feature.
//!
//! `--max-std` bounds each agent's action σ (`none`: free, the default); `--anneal-std LEVEL,SIGMA` bounds the
//! lower body's σ by SIGMA from the iteration at which the force curriculum's mean level is at least LEVEL
//! (`hafo::presets::StdAnneal`; `none`, the presets' default: never).
//!
//! Defaults: the `cpu` preset (docs/reproducing.md), 60 minutes of wall time, outputs in `runs/train_g1`
//! (`metrics.csv` and the same metrics as TensorBoard scalars in `events.out.tfevents.*` unless `--no-tensorboard`, checkpoints, `policy.safetensors` + `policy.json`, `policy.onnx` and one ONNX model per
//! agent, `deploy.json` for deployment harnesses, `env_config.json`, `train_config.json`). The run stops at whichever of `--minutes` and `--iterations` comes first, or on
//! Ctrl-C; in every case the final checkpoint and the export are written. A progress bar is shown when stdout is a
//! terminal, plain lines otherwise. `--resume` continues a checkpoint bit for bit (same flags; `--iterations` counts
//! the iterations still to run). A checkpoint is written every `--save-interval` iterations (default 50), each one
//! atomically (temporary file, fsync, rename), so a run killed at any moment leaves only complete checkpoints
//! (`tests/kill_resume.rs`).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use hafo::env::HafoG1Env;
use hafo::eval::{hand_loads, EvalConfig, ExportedPolicy, HandForceDirection, MeanStd};
use hafo::ppo::{Communicator, IterationMetrics, PpoError, Runner, RunnerConfig};
use hafo::presets::Preset;
use hafo::variant::{Variant, VARIANT_LABEL};

/// Command-line options.
struct Args {
    preset: Preset,
    envs: Option<usize>,
    iterations: usize,
    minutes: f64,
    seed: u64,
    out: PathBuf,
    resume: Option<PathBuf>,
    threads: usize,
    hidden: Option<Vec<usize>>,
    epochs: Option<usize>,
    mini_batches: Option<usize>,
    steps: Option<usize>,
    lr: Option<f64>,
    entropy: Option<Vec<f64>>,
    init_std: Option<Vec<f64>>,
    max_std: Option<Vec<Option<f64>>>,
    /// `None`: the preset's; `Some(None)`: none.
    anneal_std: Option<Option<hafo::presets::StdAnneal>>,
    solver: Option<(usize, Option<f64>)>,
    eval_envs: usize,
    eval: bool,
    tensorboard: bool,
    motions: Option<PathBuf>,
    save_interval: usize,
    variant: Variant,
    env_block: usize,
}

const FLAGS: &str =
    "--preset --minutes --iterations --envs --seed --threads --out --resume --hidden --epochs \
                     --mini-batches --steps --lr --entropy --init-std --max-std --anneal-std --solver --eval-envs --no-eval --no-tensorboard --motions \
                     --save-interval --variant --env-block";

/// Parses `--flag value` pairs; unknown flags and bad values are errors.
fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        preset: Preset::Cpu,
        envs: None,
        iterations: usize::MAX,
        minutes: 60.0,
        seed: 1,
        out: PathBuf::from("runs/train_g1"),
        resume: None,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        hidden: None,
        epochs: None,
        mini_batches: None,
        steps: None,
        lr: None,
        entropy: None,
        init_std: None,
        max_std: None,
        anneal_std: None,
        solver: None,
        eval_envs: 16,
        eval: true,
        tensorboard: true,
        motions: None,
        save_interval: 50,
        variant: Variant::Hafo,
        env_block: 0,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        if flag == "--no-eval" {
            a.eval = false;
            continue;
        }
        if flag == "--no-tensorboard" {
            a.tensorboard = false;
            continue;
        }
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value"))?
            .clone();
        let int = |v: &str| {
            v.parse::<usize>()
                .map_err(|e| format!("{flag} {v}: {e}"))
                .and_then(|x| {
                    if x == 0 {
                        Err(format!("{flag} must be at least 1"))
                    } else {
                        Ok(x)
                    }
                })
        };
        let real = |v: &str| {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("{flag} {v}: need a positive number"))
        };
        match flag.as_str() {
            "--preset" => a.preset = Preset::parse(&value).map_err(|e| format!("--preset: {e}"))?,
            "--envs" => a.envs = Some(int(&value)?),
            "--iterations" => a.iterations = int(&value)?,
            "--minutes" => a.minutes = real(&value)?,
            "--seed" => a.seed = value.parse().map_err(|e| format!("--seed {value}: {e}"))?,
            "--threads" => a.threads = int(&value)?,
            "--out" => a.out = PathBuf::from(value),
            "--resume" => a.resume = Some(PathBuf::from(value)),
            "--hidden" => {
                let h = value.split(',').map(int).collect::<Result<Vec<_>, _>>()?;
                a.hidden = Some(h);
            }
            "--epochs" => a.epochs = Some(int(&value)?),
            "--mini-batches" => a.mini_batches = Some(int(&value)?),
            "--steps" => a.steps = Some(int(&value)?),
            "--lr" => a.lr = Some(real(&value)?),
            "--entropy" => {
                let e = value
                    .split(',')
                    .map(|v| {
                        v.parse::<f64>()
                            .ok()
                            .filter(|x| x.is_finite() && *x >= 0.0)
                            .ok_or_else(|| format!("--entropy {v}: need numbers >= 0"))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                a.entropy = Some(e);
            }
            "--init-std" => {
                let e = value.split(',').map(real).collect::<Result<Vec<_>, _>>()?;
                a.init_std = Some(e);
            }
            "--max-std" => {
                let e = value
                    .split(',')
                    .map(|v| {
                        if v == "none" {
                            Ok(None)
                        } else {
                            real(v).map(Some)
                        }
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                a.max_std = Some(e);
            }
            "--anneal-std" if value == "none" => a.anneal_std = Some(None),
            "--anneal-std" => {
                let v = value.split(',').map(real).collect::<Result<Vec<_>, _>>()?;
                match v[..] {
                    [level, sigma] if (0.0..=1.0).contains(&level) && sigma > 0.0 => {
                        a.anneal_std = Some(Some(hafo::presets::StdAnneal {
                            agent: 0,
                            from_level: level,
                            max_std: sigma as f32,
                        }));
                    }
                    _ => {
                        return Err(format!(
                        "--anneal-std {value}: need LEVEL,SIGMA with LEVEL in [0, 1] and SIGMA > 0"
                    ))
                    }
                }
            }
            "--solver" => {
                let mut parts = value.split(',');
                let sweeps = int(parts.next().unwrap_or_default())?;
                let tol = parts.next().map(real).transpose()?;
                a.solver = Some((sweeps, tol));
            }
            "--eval-envs" => a.eval_envs = int(&value)?,
            "--motions" => a.motions = Some(PathBuf::from(value)),
            "--save-interval" => a.save_interval = int(&value)?,
            "--variant" => {
                a.variant = Variant::parse(&value).map_err(|e| format!("--variant: {e}"))?;
            }
            "--env-block" => a.env_block = int(&value)?,
            other => return Err(format!("unknown flag {other} (use {FLAGS})")),
        }
    }
    Ok(a)
}

/// `mean±std`, or `n/a`.
fn stat(s: &MeanStd) -> String {
    if s.count == 0 {
        "n/a".into()
    } else {
        format!("{:.3}±{:.3}", s.mean, s.std)
    }
}

/// Index of an episode metric by name.
fn metric(m: &IterationMetrics, names: &[String], name: &str) -> f64 {
    names
        .iter()
        .position(|n| n == name)
        .and_then(|i| m.env_metrics.get(i).copied())
        .unwrap_or(f64::NAN)
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("train_g1: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

/// The processes of this run: under an MPI launcher (`mpirun`, `srun`), MPI's world (built with the `mpi` feature;
/// without it such a start is refused: every copy would train alone, on the same seeds); otherwise this process
/// alone, with the plain single-process numbers whichever way it was built.
fn communicator() -> Result<Arc<dyn Communicator>, Box<dyn std::error::Error>> {
    let launcher = hafo::ppo::dist::mpi_launcher();
    #[cfg(feature = "mpi")]
    if launcher.is_some() {
        return Ok(Arc::new(hafo::ppo::MpiCommunicator::init()?));
    }
    #[cfg(not(feature = "mpi"))]
    if let Some(var) = launcher {
        return Err(format!(
            "started by an MPI launcher ({var} is set) but built without MPI: build with `--features mpi` \
             (docs/scaling.md), or start it without mpirun"
        )
        .into());
    }
    Ok(Arc::new(hafo::ppo::SingleProcess))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    let comm = communicator()?;
    let (rank, ranks) = (comm.rank(), comm.size());
    let lead = rank == 0;
    if lead {
        std::fs::create_dir_all(&args.out)
            .map_err(|e| format!("--out {}: {e}", args.out.display()))?;
    }
    let envs = args.envs.unwrap_or(args.preset.default_envs());
    // The preset for the run's global environments (its penalty curriculum's horizon scales with them); this
    // rank holds `envs` of them, from global index `rank·envs`.
    let mut cfg = args.preset.configs(envs * ranks, args.threads);
    cfg.env.num_envs = envs;
    cfg.env.seed = args.seed;
    cfg.env.first_env = rank * envs;
    cfg.train.env_block = args.env_block;
    if let Some(h) = &args.hidden {
        for a in &mut cfg.train.agents {
            a.actor_hidden = h.clone();
            a.critic_hidden = h.clone();
        }
    }
    if let Some(s) = &args.init_std {
        // One value for every agent, or one per agent (lower body, upper body).
        for (k, a) in cfg.train.agents.iter_mut().enumerate() {
            a.init_std = s[k.min(s.len() - 1)] as f32;
        }
    }
    if let Some(s) = &args.max_std {
        // The same: one bound for every agent or one per agent, `none` for no bound.
        for (k, a) in cfg.train.agents.iter_mut().enumerate() {
            a.max_std = s[k.min(s.len() - 1)].map(|x| x as f32);
        }
    }
    if let Some((sweeps, tol)) = args.solver {
        cfg.env.solver.max_sweeps = sweeps;
        if let Some(t) = tol {
            cfg.env.solver.tol = t;
        }
    }
    let ppo = &mut cfg.train.ppo;
    if let Some(e) = args.epochs {
        ppo.num_learning_epochs = e;
    }
    if let Some(b) = args.mini_batches {
        ppo.num_mini_batches = b;
    }
    if let Some(t) = args.steps {
        ppo.num_steps_per_env = t;
    }
    if let Some(lr) = args.lr {
        ppo.learning_rate = lr;
    }
    if let Some(e) = &args.entropy {
        // One value for every agent, or one per agent (lower body, upper body).
        if e.len() == 1 {
            ppo.entropy_coef = e[0];
        } else {
            ppo.agent_entropy_coefs = e.clone();
        }
    }
    cfg.env.motions = args.motions.clone().map(hafo::motion::MotionConfig::new);
    // The variant last: it trims the per-agent settings above to its agents.
    args.variant.apply(&mut cfg);
    cfg.train.tensorboard = args.tensorboard;
    if lead {
        // Rank 0's configuration (another rank's differs only in `first_env`).
        hafo::ppo::tensors::write_atomic(
            &args.out.join("env_config.json"),
            serde_json::to_string_pretty(&cfg.env)?.as_bytes(),
        )?;
        hafo::ppo::tensors::write_atomic(
            &args.out.join("train_config.json"),
            serde_json::to_string_pretty(&cfg.train)?.as_bytes(),
        )?;
    }
    let mut env = HafoG1Env::new(cfg.env.clone())?;
    if ranks > 1 {
        env.set_communicator(comm.clone());
    }
    let interactive = lead && std::io::stdout().is_terminal();
    let runner_cfg = RunnerConfig {
        seed: args.seed,
        log_dir: Some(args.out.clone()),
        save_interval: args.save_interval,
        print_interval: if interactive { 0 } else { 1 },
        labels: [(VARIANT_LABEL.to_string(), args.variant.name().to_string())].into(),
        ..RunnerConfig::default()
    };
    let mut runner = Runner::with_communicator(env, cfg.train.clone(), runner_cfg, comm)?;
    if let Some(ckpt) = &args.resume {
        let env_restored = runner.load_checkpoint(ckpt).map_err(|e| match e {
            PpoError::CheckpointMismatch {
                ref key, ref saved, ..
            } if key == VARIANT_LABEL => {
                format!(
                    "--resume {}: {e} (resume it with --variant {saved})",
                    ckpt.display()
                )
            }
            e => format!("--resume {}: {e}", ckpt.display()),
        })?;
        if lead {
            println!(
                "resumed from {} at iteration {} (environment state restored: {env_restored})",
                ckpt.display(),
                runner.iteration()
            );
        }
    }
    if lead {
        println!(
            "train_g1: variant {} ({}) | preset {} | {} envs{} × {} steps | networks {:?} | {} threads | budget {} min{} | \
             σ anneal {} | out {}",
            args.variant,
            args.variant.paper_row(),
            args.preset.name(),
            envs * ranks,
            if ranks > 1 {
                format!(" ({ranks} MPI ranks × {envs})")
            } else {
                String::new()
            },
            cfg.train.ppo.num_steps_per_env,
            cfg.train.agents[0].actor_hidden,
            args.threads,
            args.minutes,
            if args.iterations == usize::MAX {
                String::new()
            } else {
                format!(" or {} iterations", args.iterations)
            },
            args.anneal_std.unwrap_or(cfg.anneal_std).map_or("none".into(), |a| format!(
                "lower body ≤ {} from force level {}",
                a.max_std, a.from_level
            )),
            args.out.display()
        );
    }
    // Ctrl-C stops after the current iteration (then checkpoint and export); a second one exits at once.
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\nstopping after this iteration (Ctrl-C again to quit at once)");
        })?;
    }
    let names = runner.ppo.spec.episode_metrics.clone();
    let budget = Duration::from_secs_f64(args.minutes * 60.0);
    let start = Instant::now();
    let bar = interactive.then(|| {
        let b = indicatif::ProgressBar::new(budget.as_secs().max(1));
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] ETA {eta} | {msg}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        b
    });
    let anneal = args.anneal_std.unwrap_or(cfg.anneal_std);
    let adjust = |r: &mut Runner<HafoG1Env>| anneal.map_or(Ok(()), |a| a.apply(r));
    let rows = runner.learn_adjusting(args.iterations, adjust, |m| {
        let elapsed = start.elapsed();
        if let Some(b) = &bar {
            b.set_position(elapsed.as_secs().min(budget.as_secs()));
            b.set_message(format!(
                "it {} | {:.0} steps/s | len {:.0} | force {:.2} | alpha {:.2} | penalty {:.3}",
                m.iteration + 1,
                m.steps_per_second,
                m.mean_episode_length,
                metric(m, &names, "force_level"),
                metric(m, &names, "alpha"),
                metric(m, &names, "penalty_scale"),
            ));
        }
        !stop.load(Ordering::SeqCst) && elapsed < budget
    })?;
    if let Some(b) = bar {
        b.finish();
    }
    if !lead {
        // Rank 0 writes the exports and evaluates.
        return Ok(());
    }
    // ONNX beside the safetensors export: the joint policy and one model per agent.
    let deploy = hafo::deploy::DeploySpec::new(&cfg.env, args.variant)?;
    deploy.write(&args.out.join("deploy.json"))?;
    let onnx = hafo::deploy::export_onnx(
        &args.out.join("policy.json"),
        &args.out,
        vec![
            ("env_config".into(), serde_json::to_string(&cfg.env)?),
            ("deploy".into(), serde_json::to_string(&deploy)?),
        ],
    )?;
    println!(
        "onnx: {}",
        onnx.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let last = rows.last();
    let len = last.map_or(f64::NAN, |m| m.mean_episode_length);
    println!(
        "final: iterations {} transitions {} wall {:.1} min | mean_episode_length {len:.1} | force level {:.3} | \
         alpha {:.3} | penalty scale {:.3} | sim_errors {} | outputs in {}",
        runner.iteration(),
        last.map_or(0, |m| m.total_steps),
        start.elapsed().as_secs_f64() / 60.0,
        runner.env.curriculum().mean_level(),
        runner.env.imitation_curriculum().mean_level(),
        runner.env.penalty_curriculum().scale(),
        runner.env.sim_error_count(),
        args.out.display()
    );
    if args.eval {
        // Table 1 on the export, as evaluate_g1 would run it.
        let policy = args.out.join("policy.json");
        let mut controller = ExportedPolicy::load(&policy)?;
        let eval = EvalConfig {
            num_envs: args.eval_envs,
            threads: args.threads,
            env: cfg.env.clone(),
            ..EvalConfig::default()
        };
        println!(
            "evaluation: Table 1 hand loads on {} ({} envs, {} s)",
            policy.display(),
            eval.num_envs,
            eval.seconds
        );
        // The paper's numbers for the variant's row (its "/" printed as such).
        let row = hafo::report::PAPER_TABLE1
            .iter()
            .find(|r| r.method == args.variant.paper_row());
        let paper = |cell: Option<&hafo::report::PaperCell>| match cell {
            Some(Some((mean, _))) => format!("{mean:.2}"),
            Some(None) => "/".into(),
            None => "n/a".into(),
        };
        for (k, (f, r)) in hand_loads(
            &mut controller,
            &eval,
            &[10.0, 30.0, 50.0],
            HandForceDirection::Down,
        )?
        .into_iter()
        .enumerate()
        {
            println!(
                "table1 hand_force_{f}N e_upper_rad={} e_vel={} fell={:.2} (paper {}: E_upper {} rad, E_vel {} m/s)",
                stat(&r.e_upper),
                stat(&r.e_vel),
                r.fall_fraction,
                args.variant.paper_row(),
                paper(row.map(|r| &r.e_upper[k])),
                paper(row.map(|r| &r.e_vel[k])),
            );
        }
    }
    Ok(())
}
