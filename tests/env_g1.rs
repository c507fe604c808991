//! Integration tests of the HAFO G1 environment: spec, observation layout, action mapping, terminations,
//! determinism, and a short PPO run.

mod common;

use common::{quiet, started};

use hafo::env::{layout, HafoEnvConfig, HafoG1Env, NUM_LOWER};
use hafo::ppo::{NetworkConfig, PpoConfig, Runner, RunnerConfig, TrainConfig, VecEnv};
use hafo::HafoError;

#[test]
fn spec_has_paper_dimensions() {
    let env = HafoG1Env::new(quiet(3)).unwrap();
    let s = env.spec();
    s.validate().unwrap();
    assert_eq!(s.num_envs, 3);
    assert_eq!(s.obs_groups.len(), 2);
    assert_eq!(
        (s.obs_groups[0].name.as_str(), s.obs_groups[0].dim),
        ("actor", 111)
    );
    // 111 + base lin vel 3 + spring force 3 + two hand forces 3 + 3.
    assert_eq!(
        (s.obs_groups[1].name.as_str(), s.obs_groups[1].dim),
        ("critic", 123)
    );
    assert_eq!(s.obs_groups[0].feature_names.len(), 111);
    assert_eq!(s.obs_groups[1].feature_names.len(), 123);
    assert_eq!(s.num_actions, 29);
    let (lo, up) = (&s.agents[0], &s.agents[1]);
    assert_eq!((lo.action_start, lo.action_dim), (0, 15));
    assert_eq!((up.action_start, up.action_dim), (15, 14));
    // Both actors read the same shared group; both critics the privileged one.
    assert_eq!(
        (lo.actor_obs, up.actor_obs, lo.critic_obs, up.critic_obs),
        (0, 0, 1, 1)
    );
    // The action order is the robot's lower group then its upper group.
    let names = &env.layout().names;
    assert!(names[..12]
        .iter()
        .all(|n| n.contains("hip") || n.contains("knee") || n.contains("ankle")));
    assert!(names[12..15].iter().all(|n| n.starts_with("waist")));
    assert!(names[15..22].iter().all(|n| n.starts_with("left_")));
    assert!(names[22..].iter().all(|n| n.starts_with("right_")));
}

#[test]
fn default_pose_at_rest_gives_zero_joint_blocks_and_upright_gravity() {
    let (mut env, _) = started(quiet(1));
    let l = env.layout().clone();
    let mut q = vec![0.0; l.nq];
    q[2] = l.base_height;
    q[6] = 1.0;
    for i in 0..29 {
        q[l.idx_q[i]] = l.default[i];
    }
    env.set_robot_state(0, &q, &vec![0.0; l.nv]).unwrap();
    let (a, c) = env.observation(0).unwrap();
    assert_eq!(&a[layout::ANG_VEL..layout::ANG_VEL + 3], &[0.0; 3]);
    assert_eq!(&a[layout::GRAVITY..layout::GRAVITY + 3], &[0.0, 0.0, -1.0]);
    assert!(a[layout::DOF_POS..layout::DOF_POS + 29]
        .iter()
        .all(|&x| x == 0.0));
    assert!(a[layout::DOF_VEL..layout::DOF_VEL + 29]
        .iter()
        .all(|&x| x == 0.0));
    assert!(a[layout::ACTIONS..layout::ACTIONS + 29]
        .iter()
        .all(|&x| x == 0.0));
    // The critic repeats the actor block and adds zero velocity and zero forces here.
    assert_eq!(&c[..111], a);
    assert!(c[111..].iter().all(|&x| x == 0.0));
    // The stand flag is 1 exactly when the velocity commands are zero.
    let cmd = &a[layout::COMMANDS..layout::COMMANDS + 4];
    if cmd[3] == 1.0 {
        assert_eq!(&cmd[..3], &[0.0; 3]);
    }
    // A tilted, spinning base shows up in gravity and (scaled by 0.25) angular velocity.
    let half = 0.3f64;
    q[3] = half.sin(); // rotation of 0.6 rad about x
    q[6] = half.cos();
    let mut v = vec![0.0; l.nv];
    v[5] = 2.0;
    env.set_robot_state(0, &q, &v).unwrap();
    let (a, _) = env.observation(0).unwrap();
    assert!((a[layout::ANG_VEL + 2] - 0.5).abs() < 1e-6);
    assert!((a[layout::GRAVITY + 1] + 0.6f32.sin()).abs() < 1e-5);
    assert!((a[layout::GRAVITY + 2] + 0.6f32.cos()).abs() < 1e-5);
}

#[test]
fn actions_map_to_default_plus_scaled_and_bounded_residual() {
    let cfg = quiet(1);
    let delta = cfg.upper_residual_limit;
    let (mut env, mut out) = started(cfg);
    let mut a = vec![0.0f32; 29];
    for (i, x) in a.iter_mut().enumerate() {
        // Lower: ±1 alternating. Upper: small residuals, then some far beyond Δ / 0.25.
        *x = match i {
            i if i < NUM_LOWER => {
                if i % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            }
            i if i < NUM_LOWER + 7 => 0.4,
            i if i % 2 == 0 => 50.0,
            _ => -50.0,
        };
    }
    env.step(&a, &mut out).unwrap();
    let l = env.layout().clone();
    let t = env.joint_targets(0).unwrap();
    let r = env.applied_upper_reference(0).unwrap();
    for i in 0..NUM_LOWER {
        let want = l.default[i] + 0.25 * f64::from(a[i]);
        assert!((t[i] - want).abs() < 1e-12, "lower {i}: {} vs {want}", t[i]);
    }
    for (k, &rk) in r.iter().enumerate() {
        let i = NUM_LOWER + k;
        let want = rk + (0.25 * f64::from(a[i])).clamp(-delta, delta);
        assert!((t[i] - want).abs() < 1e-12, "upper {k}: {} vs {want}", t[i]);
        assert!((t[i] - rk).abs() <= delta + 1e-12);
    }
    // The previous-action block of the next observation holds the (clipped) actions.
    let (obs, _) = env.observation(0).unwrap();
    assert_eq!(&obs[layout::ACTIONS..layout::ACTIONS + 29], &a[..]);
}

#[test]
fn tilted_robot_terminates_without_time_out() {
    let (mut env, mut out) = started(quiet(2));
    let l = env.layout().clone();
    let (q, _) = env.robot_state(0).unwrap();
    let mut q = q.to_vec();
    // 60° about x: |g_y| = sin 60° ≈ 0.87 > 0.8; lifted so nothing touches the ground.
    let half = std::f64::consts::PI / 6.0;
    q[2] = 1.5;
    q[3] = half.sin();
    q[6] = half.cos();
    env.set_robot_state(0, &q, &vec![0.0; l.nv]).unwrap();
    env.step(&vec![0.0; 2 * 29], &mut out).unwrap();
    assert!(out.dones[0] && !out.time_outs[0]);
    assert!(!out.dones[1], "the upright robot keeps going");
    // The failure's termination penalty goes to the lower agent.
    let (lower, _) = env.last_rewards(0).unwrap();
    let (lower_ok, _) = env.last_rewards(1).unwrap();
    assert!(lower < lower_ok, "terminated {lower} vs running {lower_ok}");
    // The ended environment was reset: upright again.
    let (q, _) = env.robot_state(0).unwrap();
    assert_eq!(q[3], 0.0);
    assert_eq!(env.sim_error_count(), 0);
}

#[test]
fn episode_times_out_after_its_length() {
    let mut cfg = quiet(1);
    cfg.episode_length_s = 0.1; // 5 policy steps of 20 ms
    let (mut env, mut out) = started(cfg);
    for k in 1..=5 {
        env.step(&[0.0; 29], &mut out).unwrap();
        assert_eq!(out.time_outs[0], k == 5, "step {k}");
        assert_eq!(out.dones[0], k == 5, "step {k}");
    }
    // The episode metric saw one episode of length 5.
    assert_eq!(out.metric_counts[0], 1);
    assert_eq!(out.metric_sums[0], 5.0);
    env.step(&[0.0; 29], &mut out).unwrap();
    assert!(!out.dones[0]);
}

fn rollout(threads: usize) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let cfg = HafoEnvConfig {
        num_envs: 3,
        seed: 42,
        threads,
        random_initial_episode_length: true,
        ..HafoEnvConfig::default()
    };
    let (mut env, mut out) = started(cfg);
    let mut obs = vec![out.obs[1].clone()];
    let mut rew = Vec::new();
    for k in 0..6 {
        let a: Vec<f32> = (0..3 * 29)
            .map(|i| ((i * 7 + k * 13) % 11) as f32 / 5.0 - 1.0)
            .collect();
        env.step(&a, &mut out).unwrap();
        obs.push(out.obs[1].clone());
        rew.push(out.rewards.concat());
    }
    (obs, rew)
}

#[test]
fn same_seed_gives_identical_observations_and_rewards() {
    let (o1, r1) = rollout(1);
    let (o2, r2) = rollout(2);
    assert_eq!(o1, o2);
    assert_eq!(r1, r2);
    assert!(r1.iter().flatten().all(|r| r.is_finite()));
    // Environments differ from each other (per-env seeds), so the check is not vacuous.
    assert_ne!(&o1[1][..123], &o1[1][123..246]);
}

#[test]
fn bad_configuration_is_an_error_naming_the_field() {
    let cfg = HafoEnvConfig {
        decimation: 0,
        ..HafoEnvConfig::default()
    };
    match HafoG1Env::new(cfg) {
        Err(HafoError::InvalidConfig { field, .. }) => assert_eq!(field, "decimation"),
        other => panic!("expected an InvalidConfig error, got {other:?}"),
    }
    let mut cfg = HafoEnvConfig::default();
    cfg.randomization.friction = (1.0, 0.5);
    let err = HafoG1Env::new(cfg).unwrap_err().to_string();
    assert!(err.contains("randomization.friction"), "{err}");
    // Wrong action length.
    let (mut env, mut out) = started(quiet(1));
    assert!(matches!(
        env.step(&[0.0; 3], &mut out),
        Err(HafoError::BadLength {
            what: "actions",
            ..
        })
    ));
}

#[test]
fn config_round_trips_through_json() {
    let cfg = HafoEnvConfig::default();
    let text = serde_json::to_string(&cfg).unwrap();
    let back: HafoEnvConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, cfg);
    assert!(serde_json::from_str::<HafoEnvConfig>(r#"{"num_envz": 3}"#).is_err());
}

#[test]
fn ppo_smoke_run_completes() {
    let cfg = HafoEnvConfig {
        num_envs: 4,
        ..HafoEnvConfig::default()
    };
    let env = HafoG1Env::new(cfg).unwrap();
    let net = NetworkConfig {
        actor_hidden: vec![32],
        critic_hidden: vec![32],
        ..NetworkConfig::default()
    };
    let train = TrainConfig {
        ppo: PpoConfig {
            num_steps_per_env: 8,
            ..PpoConfig::default()
        },
        agents: vec![net.clone(), net],
        ..TrainConfig::default()
    };
    let runner_cfg = RunnerConfig {
        print_interval: 0,
        ..RunnerConfig::default()
    };
    let mut runner = Runner::new(env, train, runner_cfg).unwrap();
    let rows = runner.learn(2).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].total_steps, 2 * 8 * 4);
    for m in &rows {
        assert_eq!(m.agents.len(), 2);
        for a in &m.agents {
            assert!(a.update.value_loss.is_finite() && a.mean_step_reward.is_finite());
        }
    }
}

/// A small runner on the default (forces, randomisation, curriculum all on) configuration.
fn small_runner(seed: u64) -> Runner<HafoG1Env> {
    let cfg = HafoEnvConfig {
        num_envs: 4,
        seed,
        random_initial_episode_length: true,
        threads: 1,
        ..HafoEnvConfig::default()
    };
    let env = HafoG1Env::new(cfg).unwrap();
    let net = NetworkConfig {
        actor_hidden: vec![16],
        critic_hidden: vec![16],
        ..NetworkConfig::default()
    };
    let train = TrainConfig {
        ppo: PpoConfig {
            num_steps_per_env: 24,
            ..PpoConfig::default()
        },
        agents: vec![net.clone(), net],
        threads: 1,
        ..TrainConfig::default()
    };
    let runner_cfg = RunnerConfig {
        seed,
        print_interval: 0,
        ..RunnerConfig::default()
    };
    Runner::new(env, train, runner_cfg).unwrap()
}

#[test]
fn resumed_training_is_bit_identical_to_an_uninterrupted_run() {
    let dir = std::env::temp_dir().join(format!("hafo_env_resume_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("ckpt.safetensors");
    // Uninterrupted: 3 iterations, checkpoint after the first 2 (24 steps × 4 envs, forces on; episodes
    // end and reset inside the window thanks to the random initial episode lengths).
    let mut a = small_runner(11);
    a.learn(2).unwrap();
    a.save_checkpoint(&ckpt).unwrap();
    let tail_a: Vec<_> = a
        .learn(2)
        .unwrap()
        .iter()
        .map(|m| m.without_timing())
        .collect();
    let (qa, va) = {
        let (q, v) = a.env.robot_state(3).unwrap();
        (q.to_vec(), v.to_vec())
    };
    // Resumed: a fresh runner restores the checkpoint, environment included.
    let mut b = small_runner(11);
    assert!(
        b.load_checkpoint(&ckpt).unwrap(),
        "environment state not restored"
    );
    let tail_b: Vec<_> = b
        .learn(2)
        .unwrap()
        .iter()
        .map(|m| m.without_timing())
        .collect();
    assert_eq!(tail_a, tail_b);
    let (qb, vb) = b.env.robot_state(3).unwrap();
    assert_eq!((qa.as_slice(), va.as_slice()), (qb, vb));
    assert_eq!(a.env.curriculum().levels(), b.env.curriculum().levels());
    // A state saved for another seed or batch size is refused with an error.
    let state = a.env.save_state().unwrap();
    let mut other = HafoG1Env::new(HafoEnvConfig {
        num_envs: 3,
        ..HafoEnvConfig::default()
    })
    .unwrap();
    assert!(matches!(
        other.load_state(&state),
        Err(HafoError::InvalidConfig { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}
