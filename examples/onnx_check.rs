//! Writes the inputs of the ONNX equivalence check: a policy's ONNX models, random observations and the joint
//! actions our Rust inference gives for them.
//!
//! `cargo run --release --example onnx_check -- [--policy policies/g1_hafo/policy.json] [--out DIR]
//! [--samples 1000] [--seed 1]`, then `python python/check_onnx.py DIR` compares onnxruntime's actions with
//! ours (to 1e-5). See `hafo::deploy::write_onnx_case`.

use std::path::PathBuf;

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("onnx_check: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut policy = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/policies/g1_hafo/policy.json"
    ));
    let mut out = PathBuf::from("runs/onnx_check");
    let (mut samples, mut seed) = (1000usize, 1u64);
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let v = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--policy" => policy = PathBuf::from(v),
            "--out" => out = PathBuf::from(v),
            "--samples" => samples = v.parse().map_err(|e| format!("--samples {v}: {e}"))?,
            "--seed" => seed = v.parse().map_err(|e| format!("--seed {v}: {e}"))?,
            other => {
                return Err(
                    format!("unknown flag {other} (use --policy --out --samples --seed)").into(),
                )
            }
        }
    }
    if !(1..=1_000_000).contains(&samples) {
        return Err(format!("--samples {samples}: need 1 to 1000000").into());
    }
    let written = hafo::deploy::write_onnx_case(&policy, &out, samples, seed)?;
    println!(
        "wrote {} ONNX models and {samples} observations with their actions to {}",
        written.len(),
        out.display()
    );
    Ok(())
}
