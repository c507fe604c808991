//! The training variants (`hafo::variant`, `train_g1 --variant`): the lower-only environment pads the arms'
//! residual with zeros, Upper-Fix trains on the held default pose and is evaluated on the moving reference, a
//! variant is recorded in the export and read back (and the export pads the arms for the protocols and
//! deployment), and a checkpoint resumes only into a run of its own variant.

mod common;

use common::{quiet, started, tiny_runner, tiny_trained_variant};

use hafo::deploy::DeploySpec;
use hafo::env::{layout, Agents, NUM_JOINTS, NUM_LOWER, NUM_UPPER};
use hafo::eval::{Controller, EvalConfig, ExportedPolicy};
use hafo::ppo::{PpoError, VecEnv};
use hafo::presets::Preset;
use hafo::variant::Variant;
use hafo::HafoError;
use rand::{Rng, SeedableRng};

/// Lower-body actions for `n` environments, large enough to move every joint (some beyond the clip).
fn lower_actions(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n * NUM_LOWER)
        .map(|_| rng.random_range(-2.0f32..2.0))
        .collect()
}

#[test]
fn lower_only_env_pads_the_arm_residual_with_zeros() {
    let n = 2;
    let lower_cfg = hafo::HafoEnvConfig {
        agents: Agents::LowerOnly,
        ..quiet(n)
    };
    let (mut lower, mut out) = started(lower_cfg);
    let (mut both, mut out_both) = started(quiet(n));
    let spec = lower.spec().clone();
    assert_eq!((spec.agents.len(), spec.num_actions), (1, NUM_LOWER));
    assert_eq!(out.rewards.len(), 1);
    // Whole-body actions are the wrong width for it, and buffers of the two-agent spec are refused.
    match lower.step(&vec![0.0; n * NUM_JOINTS], &mut out) {
        Err(HafoError::BadLength { got, expected, .. }) => {
            assert_eq!((got, expected), (n * NUM_JOINTS, n * NUM_LOWER));
        }
        other => panic!("expected a length error, got {other:?}"),
    }
    assert!(lower
        .step(&vec![0.0; n * NUM_LOWER], &mut out_both)
        .is_err());
    // Stepping it with a is stepping the dual-agent environment with [a, 0]: same observations, same lower
    // reward, arm targets on the reference itself.
    for step in 0..5 {
        let a = lower_actions(n, step);
        let mut joint = vec![0.0f32; n * NUM_JOINTS];
        for i in 0..n {
            joint[i * NUM_JOINTS..i * NUM_JOINTS + NUM_LOWER]
                .copy_from_slice(&a[i * NUM_LOWER..(i + 1) * NUM_LOWER]);
        }
        lower.step(&a, &mut out).unwrap();
        both.step(&joint, &mut out_both).unwrap();
        assert_eq!(out.obs, out_both.obs, "step {step}");
        assert_eq!(out.rewards[0], out_both.rewards[0], "step {step}");
        assert_eq!(out.dones, out_both.dones, "step {step}");
        for i in 0..n {
            let targets = lower.joint_targets(i).unwrap();
            assert_eq!(
                &targets[NUM_LOWER..],
                lower.applied_upper_reference(i).unwrap(),
                "step {step} env {i}: the arm residual is not zero"
            );
            let (actor, _) = lower.observation(i).unwrap();
            let arm_actions = &actor[layout::ACTIONS + NUM_LOWER..layout::ACTIONS + NUM_JOINTS];
            assert!(arm_actions.iter().all(|&x| x == 0.0), "{arm_actions:?}");
        }
    }
}

#[test]
fn upper_fix_trains_on_the_default_pose_and_is_evaluated_on_the_reference() {
    let mut cfg = Preset::Cpu.configs(2, 1);
    Variant::UpperFix.apply(&mut cfg);
    let (mut env, mut out) = started(cfg.env.clone());
    let default_arm = env.layout().default[NUM_LOWER..].to_vec();
    let idx_q = env.layout().idx_q.clone();
    for step in 0..20 {
        for i in 0..2 {
            assert_eq!(
                env.upper_reference(i).unwrap(),
                &default_arm[..],
                "step {step}"
            );
            if step > 0 {
                assert_eq!(
                    env.applied_upper_reference(i).unwrap(),
                    &default_arm[..],
                    "step {step}"
                );
                assert_eq!(
                    &env.joint_targets(i).unwrap()[NUM_LOWER..],
                    &default_arm[..]
                );
            } else {
                // The reset puts the arms on the held pose.
                let (q, _) = env.robot_state(i).unwrap();
                for k in 0..NUM_UPPER {
                    assert_eq!(q[idx_q[NUM_LOWER + k]], default_arm[k]);
                }
            }
        }
        env.step(&lower_actions(2, step), &mut out).unwrap();
    }
    // The protocols' environment plays the moving reference with both agents' action width.
    let eval = EvalConfig {
        env: cfg.env.clone(),
        ..EvalConfig::default()
    }
    .env_config(1);
    assert!(!eval.reference.hold_default_pose);
    assert_eq!(eval.agents, Agents::LowerAndUpper);
    let (mut env, mut out) = started(eval);
    let mut moved = 0.0f64;
    for _ in 0..25 {
        env.step(&[0.0; NUM_JOINTS], &mut out).unwrap();
        let r = env.upper_reference(0).unwrap();
        moved = r
            .iter()
            .zip(&default_arm)
            .map(|(a, b)| (a - b).abs())
            .fold(moved, f64::max);
    }
    assert!(
        moved > 0.01,
        "the evaluation reference never left the default pose ({moved})"
    );
}

#[test]
fn a_variant_round_trips_through_the_export() {
    let root = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("variants_export");
    let _ = std::fs::remove_dir_all(&root);
    let dir = root.join("wo_da");
    let env_cfg = tiny_trained_variant(&dir, Variant::WoDa);
    assert_eq!(env_cfg.agents, Agents::LowerOnly);
    let json = dir.join("policy.json");
    let layout_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(layout_json["variant"], "wo-da");
    assert_eq!(layout_json["num_actions"], NUM_LOWER);
    assert_eq!(hafo::report::policy_name(&json), "wo-da");
    let mut policy = ExportedPolicy::load(&json).unwrap();
    assert_eq!(policy.variant(), Variant::WoDa);
    // The policy's 15 actions, then the arms' zeros.
    let (env, _) = started(env_cfg.clone());
    let (actor, critic) = env.observation(0).unwrap();
    let (actor, critic) = (actor.to_vec(), critic.to_vec());
    let mut actions = vec![f32::NAN; NUM_JOINTS];
    policy.act(&actor, &critic, &mut actions).unwrap();
    assert!(actions[..NUM_LOWER].iter().all(|a| a.is_finite()));
    assert!(actions[..NUM_LOWER].iter().any(|&a| a != 0.0));
    assert!(actions[NUM_LOWER..].iter().all(|&a| a == 0.0));
    let weights = hafo::ppo::tensors::read_safetensors(&dir.join("policy.safetensors")).unwrap();
    let obs = [("actor".to_string(), actor), ("critic".to_string(), critic)].into();
    let own = hafo::ppo::runner::evaluate_export(&weights, &layout_json, &obs).unwrap();
    assert_eq!(own[..], actions[..NUM_LOWER]);
    // The export's variant must fit its action count.
    let mut wrong = layout_json.clone();
    wrong["variant"] = "hafo".into();
    let wrong_json = dir.join("policy_wrong.json");
    std::fs::write(&wrong_json, wrong.to_string()).unwrap();
    let e = ExportedPolicy::load(&wrong_json).unwrap_err().to_string();
    assert!(
        e.contains("num_actions is 15") && e.contains("variant hafo"),
        "{e}"
    );
    wrong["variant"] = "w.o. DA".into();
    std::fs::write(&wrong_json, wrong.to_string()).unwrap();
    let e = ExportedPolicy::load(&wrong_json).unwrap_err().to_string();
    assert!(e.contains("unknown variant"), "{e}");
    // An export without a variant is HAFO's.
    let hafo_dir = root.join("hafo");
    tiny_trained_variant(&hafo_dir, Variant::Hafo);
    let mut layout_hafo: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(hafo_dir.join("policy.json")).unwrap())
            .unwrap();
    layout_hafo.as_object_mut().unwrap().remove("variant");
    std::fs::write(hafo_dir.join("policy.json"), layout_hafo.to_string()).unwrap();
    let old = ExportedPolicy::load(&hafo_dir.join("policy.json")).unwrap();
    assert_eq!(old.variant(), Variant::Hafo);
    // The deployment spec records the variant and must agree with the environment's agents.
    let deploy = DeploySpec::new(&env_cfg, Variant::WoDa).unwrap();
    assert_eq!(deploy.variant, Variant::WoDa);
    assert!(serde_json::to_string(&deploy)
        .unwrap()
        .contains("\"variant\":\"wo-da\""));
    assert!(DeploySpec::new(&env_cfg, Variant::Hafo).is_err());
    let mut old_spec = serde_json::to_value(&deploy).unwrap();
    old_spec.as_object_mut().unwrap().remove("variant");
    let back: DeploySpec = serde_json::from_value(old_spec).unwrap();
    assert_eq!(back.variant, Variant::Hafo);
}

#[test]
fn resuming_needs_the_checkpoints_variant() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("variants_resume");
    let _ = std::fs::remove_dir_all(&dir);
    tiny_trained_variant(&dir, Variant::WoForce);
    let ckpt = dir.join("checkpoint_1.safetensors");
    // The same variant resumes, environment state included.
    let (mut same, _) = tiny_runner(None, Variant::WoForce);
    assert!(same.load_checkpoint(&ckpt).unwrap());
    assert_eq!(same.iteration(), 1);
    // Another one is refused, naming both, whether its networks would fit (hafo) or not (wo-da).
    for other in [Variant::Hafo, Variant::WoDa] {
        let (mut runner, _) = tiny_runner(None, other);
        match runner.load_checkpoint(&ckpt) {
            Err(e @ PpoError::CheckpointMismatch { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("variant = wo-force"), "{msg}");
                assert!(msg.contains(&format!("variant = {other}")), "{msg}");
            }
            r => panic!("{other}: expected a variant mismatch, got {r:?}"),
        }
        assert_eq!(runner.iteration(), 0);
    }
}
