//! The soak example (`examples/soak.rs`: the G1 environment at force level 1 with the spring always engaged,
//! 50 N hand loads, 300 N thrusts and random actions with rare NaN/inf entries) for 10^4 policy steps on 16
//! environments. Asserts that no step failed in the simulator, that every state, observation and reward stayed
//! finite, that every non-finite action sent was counted, that no body sank through the ground (penetration
//! under 12 cm) and contact forces stayed finite, and that the resident set grew by less than 32 MiB after the
//! warm-up. About 2 s in the test profile (plus building the example when `cargo test` has not); 10^5 steps
//! with `HAFO_LONG_TESTS` set.

mod common;

use std::collections::BTreeMap;
use std::process::Command;

#[test]
fn ten_thousand_harsh_steps() {
    let bin = common::example_binary("soak");
    // 10^5 with HAFO_LONG_TESTS.
    let steps = 10_000 * i64::from(common::long_factor());
    let out = Command::new(bin)
        .args(["--envs", "16", "--threads", "2", "--seed", "3", "--steps"])
        .arg(steps.to_string())
        .output()
        .expect("soak runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "soak failed: {}\n{stdout}\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let kv: BTreeMap<&str, &str> = stdout.lines().filter_map(|l| l.split_once('=')).collect();
    println!("{stdout}");
    let int = |k: &str| -> i64 {
        kv.get(k)
            .unwrap_or_else(|| panic!("no {k} in\n{stdout}"))
            .parse()
            .unwrap_or_else(|e| panic!("{k}: {e}"))
    };
    let real = |k: &str| -> f64 {
        kv.get(k)
            .unwrap_or_else(|| panic!("no {k} in\n{stdout}"))
            .parse()
            .unwrap_or_else(|e| panic!("{k}: {e}"))
    };
    assert_eq!(int("steps"), steps);
    assert!(int("episodes") > 0, "the harsh settings end episodes");
    assert_eq!(int("sim_errors"), 0, "last failure: {}", kv["last_failure"]);
    assert_eq!(int("non_finite_states"), 0);
    assert_eq!(int("non_finite_observations"), 0);
    assert_eq!(int("non_finite_rewards"), 0);
    assert!(
        int("non_finite_actions_sent") > 0,
        "the run sends some NaN/inf actions"
    );
    assert_eq!(
        int("non_finite_actions_counted"),
        int("non_finite_actions_sent")
    );
    // The contacts are soft (MuJoCo's default solref, 0.02 s): a contact sinks in proportion to its force, and
    // random ankle targets at full PD gain press a foot in by several centimetres (7.7 cm at most in 10^6
    // steps, docs/reliability.md). A body falling through the ground would sink without bound.
    let depth = real("max_penetration_m");
    assert!(depth > 0.0 && depth < 0.12, "max penetration {depth} m");
    let force = real("max_contact_force_n");
    assert!(
        force.is_finite() && force > 0.0,
        "max contact force {force} N"
    );
    if kv.get("rss_kb") != Some(&"n/a") {
        let growth = int("rss_growth_after_warmup_kb");
        assert!(
            growth < 32 * 1024,
            "resident set grew by {growth} kB after the warm-up"
        );
    }
}
