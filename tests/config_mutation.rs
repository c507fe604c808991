//! No panic on any configuration: a proptest mutation harness for every serde configuration of the workspace.
//!
//! Each configuration's default (and, for the environment and the trainer, the `cpu` preset's) is serialised to
//! JSON and mutated one to four times. Half of the mutations replace a number by a bad one of its kind (huge:
//! 1e300, f64::MAX, u64::MAX, 2^32, 1e9; negative, zero, subnormal, tiny; whole numbers for whole numbers), so
//! that most cases get past the parser into the validation and the constructors; the others replace any node
//! (leaf or whole sub-object) by garbage (NaN-like strings `"NaN"`, `"inf"`, `"-Infinity"`, another type: bool,
//! null, string, array, object), negate a number, scale it by 1e12 or write it as a string, remove a field or
//! an element, add an unknown field, append to or empty an array; or truncate the text, or write a field twice.
//! The result is deserialised and validated, and a configuration that deserialises is handed to the
//! constructor a user would call with it (with small sizes: 2 environments, at most 2 threads) and the object
//! built is run for a few steps where that is cheap. Every stage must end in `Ok` or a typed error with a
//! message; a panic is caught with `catch_unwind` and fails the test with the offending JSON printed. Each
//! harness also checks that some of its cases get past the parser and build, so it is not vacuous, and
//! prints how its cases ended. About 2 s in the test profile on 2 cores (2 880 cases; ten times as many with
//! `HAFO_LONG_TESTS` set, about 25 s).
//!
//! Found this way (and fixed): an activation period below about 1e-18 s (`0.02 - period == 0.02`) hung
//! `Activation::step` (hafo-forces), and `IkSettings::restart_candidates` of 2^32 stalled `IkSolver::solve`
//! (now at most 10 000).

mod common;

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use hafo::env::{HafoEnvConfig, HafoG1Env};
use hafo::eval::EvalConfig;
use hafo::ppo::envs::{PointMassConfig, PointMassEnv};
use hafo::ppo::{
    AdamWConfig, MlpActorCritic, NetworkConfig, PpoConfig, Rng, Runner, RunnerConfig, StepBuffers,
    TrainConfig, VecEnv,
};
use hafo::presets::Preset;
use hafo_forces::{
    Activation, ActivationConfig, AnchorTarget, BodyState, CurriculumConfig, ForceCurriculum,
    HandInput, HandLoadConfig, HandLoads, Payload, PayloadConfig, PointSampler, PointSamplerConfig,
    RandomThrust, RandomThrustConfig, Rope, RopeConfig, ScheduleSampler, SpringDamper,
    SpringDamperConfig, SuspensionRanges, ThrustRamp, ThrustRampConfig, VelocityPush,
    VelocityPushConfig,
};
use hafo_ik::ik::{FrameTask, IkSettings, IkSolver, JointSet, TaskKind};
use hafo_rewards::{
    PenaltyCurriculum, PenaltyCurriculumConfig, RewardConfig, RewardModel, RewardSnapshot,
};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Value};

/// One step of a path into a JSON tree.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

/// Every node of `v` (the root is the empty path), depth first.
fn paths(v: &Value) -> Vec<Vec<Step>> {
    let mut out = vec![Vec::new()];
    let children: Vec<(Step, &Value)> = match v {
        Value::Object(m) => m.iter().map(|(k, c)| (Step::Key(k.clone()), c)).collect(),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, c)| (Step::Index(i), c))
            .collect(),
        _ => Vec::new(),
    };
    for (s, c) in children {
        for mut p in paths(c) {
            p.insert(0, s.clone());
            out.push(p);
        }
    }
    out
}

fn node_ref<'a>(v: &'a Value, path: &[Step]) -> Option<&'a Value> {
    match path.split_first() {
        None => Some(v),
        Some((Step::Key(k), rest)) => node_ref(v.get(k.as_str())?, rest),
        Some((Step::Index(i), rest)) => node_ref(v.get(*i)?, rest),
    }
}

fn node<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    match path.split_first() {
        None => Some(v),
        Some((Step::Key(k), rest)) => node(v.get_mut(k.as_str())?, rest),
        Some((Step::Index(i), rest)) => node(v.get_mut(*i)?, rest),
    }
}

/// Numbers a configuration should refuse or survive: huge, tiny, negative, zero, fractional (JSON has no NaN
/// or infinity; those come as strings from [`garbage`]).
fn bad_number(k: usize) -> Value {
    let all = [
        json!(1e300),
        json!(-1e300),
        json!(f64::MAX),
        json!(f64::MIN_POSITIVE),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(4_294_967_296u64),
        json!(1_000_000_000u64),
        json!(100_000),
        json!(-1),
        json!(-1e-9),
        json!(0),
        json!(0.0),
        json!(0.5),
        json!(1),
        json!(2),
        json!(1e-310),
        json!(1e-6),
        json!(1e6),
    ];
    all[k % all.len()].clone()
}

/// Whole numbers a count, size or seed should refuse or survive (a negative one is a parse error for the
/// unsigned ones).
fn bad_whole(k: usize) -> Value {
    let all = [
        json!(0),
        json!(1),
        json!(2),
        json!(3),
        json!(100_000),
        json!(1_000_000_000u64),
        json!(4_294_967_296u64),
        json!(u64::MAX),
        json!(-1),
    ];
    all[k % all.len()].clone()
}

/// Replacement values: NaN-like strings, huge, tiny, negative and zero numbers, other types.
fn garbage(k: usize) -> Value {
    let all = [
        json!("NaN"),
        json!("nan"),
        json!("inf"),
        json!("-inf"),
        json!("-Infinity"),
        json!(1e300),
        json!(-1e300),
        json!(f64::MAX),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(4_294_967_296u64),
        json!(1_000_000_000u64),
        json!(-1),
        json!(-1e-9),
        json!(0),
        json!(0.0),
        json!(0.5),
        json!(1),
        json!(2),
        json!(1e-310),
        json!(true),
        json!(null),
        json!(""),
        json!("garbage"),
        json!([]),
        json!([1, 2, 3]),
        json!([null]),
        json!({}),
        json!({"unknown_field": 1}),
    ];
    all[k % all.len()].clone()
}

/// One mutation of the serialised configuration.
#[derive(Clone, Debug)]
struct Mutation {
    op: u8,
    target: usize,
    value: usize,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // Half of the mutations replace a number by a bad one of its kind (op 0), which the parser lets through
    // to the validation and the constructors; each other operation (ops 3-11, see `mutate`) has a twentieth.
    (0u8..20, any::<usize>(), any::<usize>()).prop_map(|(op, target, value)| Mutation {
        op: match op {
            0..=9 | 17 => 0,
            10 => 3,
            11 => 4,
            12 => 5,
            13 => 6,
            14 => 7,
            15 => 8,
            16 => 9,
            18 => 10,
            _ => 11,
        },
        target,
        value,
    })
}

/// Applies the mutations to `base`; returns the JSON text.
fn mutate(base: &Value, mutations: &[Mutation]) -> String {
    let mut v = base.clone();
    let mut text_ops = Vec::new();
    for m in mutations {
        if m.op >= 10 {
            text_ops.push(m);
            continue;
        }
        let all = paths(&v);
        let path = if m.op == 0 {
            // A number of the tree (any node when there is none).
            let numbers: Vec<&Vec<Step>> = all
                .iter()
                .filter(|p| matches!(node_ref(&v, p), Some(Value::Number(_))))
                .collect();
            if numbers.is_empty() {
                all[m.target % all.len()].clone()
            } else {
                numbers[m.target % numbers.len()].clone()
            }
        } else {
            all[m.target % all.len()].clone()
        };
        match m.op {
            // Replace (the most common mutation): op 0 replaces a number by a bad number of its kind (whole
            // numbers by whole numbers), which the parser lets through to the validation and the constructors;
            // op 3 puts any garbage anywhere.
            0..=3 => {
                if let Some(n) = node(&mut v, &path) {
                    *n = match (m.op, &*n) {
                        (0, Value::Number(x)) if x.is_u64() || x.is_i64() => bad_whole(m.value),
                        (0, Value::Number(_)) => bad_number(m.value),
                        _ => garbage(m.value),
                    };
                }
            }
            // Remove a field or an element.
            4 => {
                if let Some((last, parent)) = path.split_last() {
                    match (node(&mut v, parent), last) {
                        (Some(Value::Object(o)), Step::Key(k)) => {
                            o.remove(k);
                        }
                        (Some(Value::Array(a)), Step::Index(i)) if *i < a.len() => {
                            a.remove(*i);
                        }
                        _ => {}
                    }
                }
            }
            // Add an unknown field to the object at the path (or to the root).
            5 => {
                let target = match node(&mut v, &path) {
                    Some(Value::Object(_)) => path.clone(),
                    _ => Vec::new(),
                };
                if let Some(Value::Object(o)) = node(&mut v, &target) {
                    o.insert("not_a_field".into(), garbage(m.value));
                }
            }
            // Negate, scale by 1e12, or write the number as a string.
            6..=8 => {
                if let Some(n) = node(&mut v, &path) {
                    if let Some(x) = n.as_f64() {
                        *n = match m.op {
                            6 => json!(-x),
                            7 => json!(x * 1e12),
                            _ => json!(x.to_string()),
                        };
                    } else {
                        *n = garbage(m.value);
                    }
                }
            }
            // Append to / empty an array, or wrap a value in one.
            _ => {
                if let Some(n) = node(&mut v, &path) {
                    match n {
                        Value::Array(a) if m.value % 2 == 0 => a.push(garbage(m.value / 2)),
                        Value::Array(a) => a.clear(),
                        other => *other = json!([other.clone()]),
                    }
                }
            }
        }
    }
    let mut text = serde_json::to_string(&v).expect("a Value serialises");
    for m in text_ops {
        if m.op == 10 {
            // Truncate at a char boundary.
            let mut at = m.target % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text.truncate(at);
        } else if let Value::Object(o) = &v {
            // Write the first field twice.
            if let Some((k, val)) = o.iter().next() {
                let dup = format!("{}:{},", json!(k), val);
                text.insert_str(1.min(text.len()), &dup);
            }
        }
    }
    text
}

/// What the cases came to: how many were refused by the parser, how many typed errors the later stages
/// (validation, constructors, running) returned, and how many objects were built.
#[derive(Default)]
struct Tally {
    unparsed: Cell<u32>,
    refused: Cell<u32>,
    built: Cell<u32>,
}

impl Tally {
    fn refuse(&self, e: &dyn std::fmt::Display) -> Result<(), String> {
        self.refused.set(self.refused.get() + 1);
        let msg = e.to_string();
        if msg.trim().is_empty() {
            Err("an error without a message".into())
        } else {
            Ok(())
        }
    }
    fn unparsed(&self, e: &serde_json::Error) -> Result<(), String> {
        self.unparsed.set(self.unparsed.get() + 1);
        if e.to_string().trim().is_empty() {
            Err("a parse error without a message".into())
        } else {
            Ok(())
        }
    }
    fn build(&self) {
        self.built.set(self.built.get() + 1);
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "<non-string panic payload>".to_owned())
}

/// Deserialises `text` as `T`; a serde error is a (typed) refusal.
fn parse<T: DeserializeOwned>(text: &str, tally: &Tally) -> Result<Option<T>, String> {
    match serde_json::from_str::<T>(text) {
        Ok(v) => Ok(Some(v)),
        Err(e) => tally.unparsed(&e).map(|()| None),
    }
}

/// Runs `cases` mutated versions of each base through `check`; panics (with the input) on a violation.
fn harness(
    name: &str,
    bases: &[Value],
    cases: u32,
    check: impl Fn(&str, &Tally) -> Result<(), String>,
) {
    let tally = Tally::default();
    let cases = cases * common::long_factor();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (proptest::collection::vec(mutation(), 1..5), 0..bases.len());
    let result = runner.run(&strategy, |(mutations, b)| {
        let text = mutate(&bases[b], &mutations);
        match catch_unwind(AssertUnwindSafe(|| check(&text, &tally))) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(violation)) => Err(TestCaseError::fail(format!(
                "{name}: {violation}\n--- input ---\n{text}"
            ))),
            Err(p) => Err(TestCaseError::fail(format!(
                "{name}: panicked: {}\n--- input ---\n{text}",
                panic_message(p.as_ref())
            ))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (unparsed, refused, built) = (tally.unparsed.get(), tally.refused.get(), tally.built.get());
    println!(
        "{name}: {cases} cases: {unparsed} parse errors; then {refused} typed errors (validation, construction, \
         running) and {built} objects built"
    );
    // Not vacuous: some mutated configurations get past the parser and build. (Typed errors after the parser
    // are expected of most configurations, but not of all: every RunnerConfig that parses is valid.)
    assert!(
        built > 0 && unparsed < cases,
        "{name}: the mutations should reach the constructors ({unparsed} parse errors, {refused} later \
         errors, {built} built)"
    );
}

fn value<T: Serialize>(t: &T) -> Value {
    serde_json::to_value(t).expect("configurations serialise")
}

/// The two-agent point-mass task with 2 environments (cheap to build and step).
fn point_mass() -> PointMassEnv {
    PointMassEnv::new(PointMassConfig {
        num_envs: 2,
        two_agents: true,
        ..PointMassConfig::default()
    })
}

/// Builds a runner on the point-mass task and, when the rollout is small, runs one iteration.
fn train(train: TrainConfig, runner: RunnerConfig, tally: &Tally) -> Result<(), String> {
    // A valid but large configuration (a 100 000-wide layer, thousands of epochs) would only take long.
    let small = train.ppo.num_steps_per_env <= 64
        && train
            .ppo
            .num_learning_epochs
            .saturating_mul(train.ppo.num_mini_batches)
            <= 64
        && train
            .agents
            .iter()
            .flat_map(|a| a.actor_hidden.iter().chain(&a.critic_hidden))
            .all(|&width| width <= 1024);
    match Runner::new(point_mass(), train, runner) {
        Ok(mut r) => {
            tally.build();
            if small {
                if let Err(e) = r.learn(1) {
                    tally.refuse(&e)?;
                }
            }
            Ok(())
        }
        Err(e) => tally.refuse(&e),
    }
}

fn small_networks() -> Vec<NetworkConfig> {
    vec![
        NetworkConfig {
            actor_hidden: vec![16, 8],
            critic_hidden: vec![16, 8],
            ..NetworkConfig::default()
        };
        2
    ]
}

/// Builds the G1 environment from `cfg` with 2 environments and at most 2 threads, resets it and (when a step
/// is cheap) steps it with zero and with NaN actions.
fn env_from(mut cfg: HafoEnvConfig, tally: &Tally) -> Result<(), String> {
    cfg.num_envs = 2;
    cfg.threads = cfg.threads.min(2);
    let cheap = cfg.decimation <= 8;
    match HafoG1Env::new(cfg) {
        Ok(mut env) => {
            tally.build();
            let mut out = StepBuffers::new(env.spec());
            if let Err(e) = env.reset(&mut out) {
                return tally.refuse(&e);
            }
            if cheap {
                let mut actions = vec![0.0f32; 2 * 29];
                for k in 0..3 {
                    if k == 2 {
                        actions[3] = f32::NAN;
                    }
                    if let Err(e) = env.step(&actions, &mut out) {
                        tally.refuse(&e)?;
                    }
                }
            }
            Ok(())
        }
        Err(e) => tally.refuse(&e),
    }
}

#[test]
fn env_config() {
    let bases = [
        value(&HafoEnvConfig::default()),
        value(&Preset::Cpu.configs(2, 1).env),
    ];
    harness("HafoEnvConfig", &bases, 256, |text, tally| {
        let Some(cfg) = parse::<HafoEnvConfig>(text, tally)? else {
            return Ok(());
        };
        if let Err(e) = cfg.validate() {
            tally.refuse(&e)?;
        }
        env_from(cfg, tally)
    });
}

#[test]
fn eval_config() {
    harness(
        "EvalConfig",
        &[value(&EvalConfig::default())],
        128,
        |text, tally| {
            let Some(cfg) = parse::<EvalConfig>(text, tally)? else {
                return Ok(());
            };
            match cfg.validate() {
                Ok(()) => env_from(cfg.env_config(2), tally),
                Err(e) => tally.refuse(&e),
            }
        },
    );
}

#[test]
fn train_and_ppo_configs() {
    let mut cpu = Preset::Cpu.configs(2, 1).train;
    cpu.agents = small_networks();
    let default = TrainConfig {
        agents: small_networks(),
        ..TrainConfig::default()
    };
    harness(
        "TrainConfig",
        &[value(&default), value(&cpu)],
        256,
        |text, tally| {
            let Some(cfg) = parse::<TrainConfig>(text, tally)? else {
                return Ok(());
            };
            let runner = RunnerConfig {
                print_interval: 0,
                ..RunnerConfig::default()
            };
            train(cfg, runner, tally)
        },
    );
    harness(
        "PpoConfig",
        &[value(&PpoConfig::default())],
        128,
        |text, tally| {
            let Some(ppo) = parse::<PpoConfig>(text, tally)? else {
                return Ok(());
            };
            if let Err(e) = ppo.validate() {
                tally.refuse(&e)?;
            }
            let cfg = TrainConfig {
                ppo,
                agents: small_networks(),
                ..TrainConfig::default()
            };
            let runner = RunnerConfig {
                print_interval: 0,
                ..RunnerConfig::default()
            };
            train(cfg, runner, tally)
        },
    );
    harness(
        "NetworkConfig",
        &[
            value(&small_networks()[0]),
            value(&NetworkConfig::default()),
        ],
        128,
        |text, tally| {
            let Some(net) = parse::<NetworkConfig>(text, tally)? else {
                return Ok(());
            };
            let mut rng = Rng::new(1);
            if let Err(e) = MlpActorCritic::new(4, 6, 2, &net, AdamWConfig::default(), &mut rng) {
                tally.refuse(&e)?;
            }
            let cfg = TrainConfig {
                agents: vec![net; 2],
                ..TrainConfig::default()
            };
            let runner = RunnerConfig {
                print_interval: 0,
                ..RunnerConfig::default()
            };
            train(cfg, runner, tally)
        },
    );
}

#[test]
fn runner_config() {
    let dir = std::env::temp_dir().join(format!("hafo_runner_mutation_{}", std::process::id()));
    let base = RunnerConfig {
        log_dir: Some(dir.clone()),
        print_interval: 0,
        ..RunnerConfig::default()
    };
    harness("RunnerConfig", &[value(&base)], 128, |text, tally| {
        let Some(mut cfg) = parse::<RunnerConfig>(text, tally)? else {
            return Ok(());
        };
        // Whatever directory the mutation names, write into ours.
        if cfg.log_dir.is_some() {
            cfg.log_dir = Some(dir.clone());
        }
        cfg.print_interval = 0;
        let train_cfg = TrainConfig {
            agents: small_networks(),
            ppo: PpoConfig {
                num_steps_per_env: 4,
                ..PpoConfig::default()
            },
            ..TrainConfig::default()
        };
        train(train_cfg, cfg, tally)
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// A body at rest at `z`, for the force models.
fn body(z: f64) -> BodyState {
    BodyState::at_rest(Vector3::new(0.0, 0.0, z))
}

/// Builds a force model from `T` and steps it 200 times at 50 Hz with level 1.
fn force_harness<T, M>(
    name: &str,
    base: T,
    build: impl Fn(T) -> Result<M, hafo_forces::ForceError>,
    run: impl Fn(&mut M) -> Result<(), hafo_forces::ForceError>,
) where
    T: Serialize + DeserializeOwned,
{
    harness(name, &[value(&base)], 128, |text, tally| {
        let Some(cfg) = parse::<T>(text, tally)? else {
            return Ok(());
        };
        match build(cfg) {
            Ok(mut m) => {
                tally.build();
                match run(&mut m) {
                    Ok(()) => Ok(()),
                    Err(e) => tally.refuse(&e),
                }
            }
            Err(e) => tally.refuse(&e),
        }
    });
}

#[test]
fn force_configs() {
    let dt = 0.02;
    force_harness(
        "SpringDamperConfig",
        SpringDamperConfig::default(),
        SpringDamper::new,
        |s| {
            let target = AnchorTarget::fixed(Vector3::new(0.0, 0.0, 1.5));
            s.evaluate(&body(0.7), &target).map(|_| ())
        },
    );
    force_harness("RopeConfig", RopeConfig::default(), Rope::new, |r| {
        let anchor = AnchorTarget::fixed(Vector3::new(0.0, 0.0, 2.0));
        r.evaluate(&body(0.7), &anchor).map(|_| ())
    });
    force_harness(
        "HandLoadConfig",
        HandLoadConfig::default(),
        |c| HandLoads::new(c, 2, 7),
        |h| {
            let hands = [
                HandInput {
                    body: body(1.0),
                    arm: None,
                },
                HandInput {
                    body: body(1.0),
                    arm: None,
                },
            ];
            for k in 0..200 {
                let walk = (k % 2 == 0).then(|| Vector3::new(1.0, 0.0, 0.0));
                h.step(dt, 1.0, walk, &hands)?;
            }
            h.reset();
            Ok(())
        },
    );
    force_harness(
        "PayloadConfig",
        PayloadConfig::default(),
        |c| Payload::new(c, 3),
        |p| {
            for _ in 0..200 {
                p.step(dt, 1.0, &body(1.0))?;
            }
            p.reset();
            Ok(())
        },
    );
    force_harness(
        "VelocityPushConfig",
        VelocityPushConfig::default(),
        |c| VelocityPush::new(c, 5),
        |p| {
            for _ in 0..200 {
                p.step(dt, 1.0, &body(0.8))?;
            }
            Ok(())
        },
    );
    force_harness(
        "RandomThrustConfig",
        RandomThrustConfig::default(),
        |c| RandomThrust::new(c, 9),
        |t| {
            for _ in 0..200 {
                t.step(dt, 1.0, &body(0.8))?;
            }
            Ok(())
        },
    );
    force_harness(
        "ThrustRampConfig",
        ThrustRampConfig::default(),
        ThrustRamp::new,
        |r| {
            let results = r.run_all(|thrust| thrust.magnitude < 120.0);
            assert_eq!(results.len(), 8);
            Ok(())
        },
    );
    force_harness(
        "PointSamplerConfig",
        PointSamplerConfig::default(),
        |c| PointSampler::new(c, 11),
        |s| {
            for _ in 0..50 {
                let p = s.sample();
                let _ = s.body_name(&p);
            }
            Ok(())
        },
    );
    force_harness(
        "ActivationConfig",
        ActivationConfig::default(),
        |c| Activation::new(c, 13),
        |a| {
            for _ in 0..1000 {
                a.step(dt)?;
            }
            a.reset();
            Ok(())
        },
    );
    force_harness(
        "SuspensionRanges",
        SuspensionRanges::default(),
        |r| ScheduleSampler::new(r, 17),
        |s| {
            for _ in 0..20 {
                let schedule = s.sample(Vector3::new(0.0, 0.0, 0.8), 1.0)?;
                let total = schedule.total_duration();
                for k in 0..=10 {
                    schedule.at(total * f64::from(k) / 10.0)?;
                }
            }
            Ok(())
        },
    );
    force_harness(
        "CurriculumConfig",
        CurriculumConfig::default(),
        |c| ForceCurriculum::new(c, 2),
        |c| {
            for k in 0..50 {
                c.on_episode_end(k % 2, if k % 3 == 0 { 10.0 } else { 400.0 })?;
            }
            let _ = c.mean_level();
            Ok(())
        },
    );
}

#[test]
fn reward_configs() {
    harness(
        "RewardConfig",
        &[value(&RewardConfig::default())],
        192,
        |text, tally| {
            let Some(cfg) = parse::<RewardConfig>(text, tally)? else {
                return Ok(());
            };
            match RewardModel::new(cfg) {
                Ok(model) => {
                    tally.build();
                    let snap = RewardSnapshot::standing(15, 14);
                    match model.evaluate(&snap.as_inputs()) {
                        Ok(_) => Ok(()),
                        Err(e) => tally.refuse(&e),
                    }
                }
                Err(e) => tally.refuse(&e),
            }
        },
    );
    harness(
        "PenaltyCurriculumConfig",
        &[value(&PenaltyCurriculumConfig::default())],
        128,
        |text, tally| {
            let Some(cfg) = parse::<PenaltyCurriculumConfig>(text, tally)? else {
                return Ok(());
            };
            match PenaltyCurriculum::new(cfg) {
                Ok(mut c) => {
                    tally.build();
                    for lengths in [[10.0, 20.0], [400.0, 500.0], [0.0, 1e6]] {
                        if let Err(e) = c.on_episodes_end(&lengths) {
                            return tally.refuse(&e);
                        }
                    }
                    let _ = (c.scale(), c.multipliers());
                    Ok(())
                }
                Err(e) => tally.refuse(&e),
            }
        },
    );
}

/// The G1, built once.
fn g1() -> &'static hafo_robots::RobotSpec {
    static G1: OnceLock<hafo_robots::RobotSpec> = OnceLock::new();
    G1.get_or_init(hafo_robots::g1_29dof)
}

#[test]
fn ik_settings() {
    harness(
        "IkSettings",
        &[value(&IkSettings::default())],
        128,
        |text, tally| {
            let Some(settings) = parse::<IkSettings>(text, tally)? else {
                return Ok(());
            };
            let g1 = g1();
            let arms = &g1.group("upper").expect("G1 has an upper group").joints;
            let joints = JointSet::new(&g1.model, arms).expect("the G1 arm joints exist");
            let tasks = ["left_rubber_hand", "right_rubber_hand"]
                .iter()
                .map(|f| {
                    FrameTask::new(&g1.model, f, Some("torso_link"), TaskKind::Pose)
                        .expect("the G1 hand frames exist")
                })
                .collect();
            let q0 = g1.default_configuration();
            match IkSolver::new(&g1.model, joints, tasks, q0.as_slice(), settings) {
                Ok(mut ik) => {
                    tally.build();
                    let mut q = q0.as_slice().to_vec();
                    // A target 5 cm off the left hand's default pose, then a few ticks and a short solve.
                    let result = ik.task_pose(0, &q).and_then(|mut pose| {
                        pose.translation.x += 0.05;
                        ik.set_target(0, pose)?;
                        for _ in 0..3 {
                            ik.tick(&mut q)?;
                        }
                        ik.solve(&mut q, 10).map(|_| ())
                    });
                    match result {
                        Ok(()) => Ok(()),
                        Err(e) => tally.refuse(&e),
                    }
                }
                Err(e) => tally.refuse(&e),
            }
        },
    );
}

/// The mutator itself: every operation keeps the text a string, and the default texts round-trip.
#[test]
fn the_bases_round_trip() {
    let cfg = HafoEnvConfig::default();
    let back: HafoEnvConfig = serde_json::from_str(&serde_json::to_string(&cfg).unwrap()).unwrap();
    assert_eq!(back, cfg);
    let v = value(&cfg);
    let m = Mutation {
        op: 4,
        target: 1,
        value: 0,
    };
    let text = mutate(&v, &[m]);
    let mutated: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        mutated.as_object().unwrap().len() + 1,
        v.as_object().unwrap().len(),
        "op 4 removes one field"
    );
}
