//! Writes the deployment files of a `train_g1` export: `policy.onnx` (every agent, normaliser and clip folded in;
//! always the 29 joint actions, a lower-body-only variant's padded with the arms' zeros),
//! one ONNX model per agent, and `deploy.json` (joint order, gains, action and observation layout, bodies; see
//! `hafo::deploy::DeploySpec`), from `policy.json` and the `env_config.json` beside it.
//!
//! `cargo run --release --example export_deploy -- --policy runs/train_g1/policy.json [--out DIR]`
//! (default DIR: the policy's folder). `train_g1` writes the same files at the end of a run; this is for older
//! exports and for re-exporting after a format change.

use std::path::PathBuf;

use hafo::deploy::{export_onnx, DeploySpec};
use hafo::variant::recorded_variant;
use hafo::HafoEnvConfig;

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("export_deploy: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let (mut policy, mut out) = (None, None);
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let v = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--policy" => policy = Some(PathBuf::from(v)),
            "--out" => out = Some(PathBuf::from(v)),
            other => return Err(format!("unknown flag {other} (use --policy --out)").into()),
        }
    }
    let policy = policy.ok_or("--policy PATH/policy.json is required")?;
    let out = out.unwrap_or_else(|| policy.parent().map(PathBuf::from).unwrap_or_default());
    let env_file = policy.with_file_name("env_config.json");
    let env: HafoEnvConfig = match std::fs::read_to_string(&env_file) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| {
            format!(
                "--policy {}: {}: not an environment configuration: {e}",
                policy.display(),
                env_file.display()
            )
        })?,
        Err(e) => {
            return Err(format!(
                "--policy {}: {}: {e} (train_g1 writes it beside policy.json)",
                policy.display(),
                env_file.display()
            )
            .into())
        }
    };
    // The training variant the export records (none: HAFO).
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&policy)
            .map_err(|e| format!("--policy {}: {e}", policy.display()))?,
    )
    .map_err(|e| format!("--policy {}: not a policy export: {e}", policy.display()))?;
    let variant =
        recorded_variant(&layout).map_err(|e| format!("--policy {}: {e}", policy.display()))?;
    let deploy = DeploySpec::new(&env, variant)?;
    std::fs::create_dir_all(&out)?;
    deploy.write(&out.join("deploy.json"))?;
    if out != policy.parent().map(PathBuf::from).unwrap_or_default() {
        std::fs::write(
            out.join("env_config.json"),
            serde_json::to_string_pretty(&env)?,
        )?;
    }
    let written = export_onnx(
        &policy,
        &out,
        vec![
            ("env_config".into(), serde_json::to_string(&env)?),
            ("deploy".into(), serde_json::to_string(&deploy)?),
        ],
    )?;
    for p in written.iter().chain([&out.join("deploy.json")]) {
        println!("wrote {}", p.display());
    }
    Ok(())
}
