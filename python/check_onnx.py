#!/usr/bin/env python3
"""ONNX equivalence check: onnxruntime's actions against hafo-rs's Rust inference.

Usage: python python/check_onnx.py DIR   (DIR written by `cargo run --release --example onnx_check -- --out DIR`)

Loads DIR/policy.onnx (the joint policy, observation clip and normaliser folded in) with onnxruntime, runs it on
the observations of DIR/onnx_case.json, and compares with the actions our Rust inference wrote there; then each
agent's model against its slice. On the random observations every action must agree to 1e-5 (absolute). The
rows at and beyond the clip bound (appended after them) check that the clip is folded in: their actions reach
several hundred, where f32 summation order alone moves the fifth significant digit, so they are compared to
1e-4 relative. Prints the largest differences.
"""
import json
import sys

import numpy as np
import onnxruntime as ort

TOL = 1e-5
CLIP_RTOL = 1e-4
SAMPLES = 0


def compare(label, got, want):
    diff = np.abs(got - want)
    random_rows = float(diff[:SAMPLES].max())
    clip_rel = float(np.max(diff[SAMPLES:] / np.maximum(1.0, np.abs(want[SAMPLES:])))) if len(diff) > SAMPLES else 0.0
    ok = random_rows <= TOL and clip_rel <= CLIP_RTOL
    print(f"{label}: random observations max |onnxruntime - rust| = {random_rows:.3e}; "
          f"clip rows max relative {clip_rel:.3e}: {'ok' if ok else 'FAIL'}")
    return ok


def run(path, obs):
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    meta = sess.get_modelmeta().custom_metadata_map
    (inp,) = sess.get_inputs()
    (out,) = sess.get_outputs()
    return sess.run([out.name], {inp.name: obs})[0], meta


def main(d):
    global SAMPLES
    case = json.load(open(f"{d}/onnx_case.json"))
    SAMPLES = case["samples"]
    n, dim, na = case["samples"] + case["clip_rows"], case["observation_dim"], case["num_actions"]
    obs = np.asarray(case["observations"], dtype=np.float32).reshape(n, dim)
    want = np.asarray(case["actions"], dtype=np.float32).reshape(n, na)
    got, meta = run(f"{d}/policy.onnx", obs)
    names = json.loads(meta["action_names"])
    assert len(names) == na, f"metadata lists {len(names)} joint names"
    print(f"{SAMPLES} random observations + {n - SAMPLES} at the clip bound, {na} actions ({names[0]} .. {names[-1]})")
    failures = [] if compare("policy.onnx", got, want) else ["policy.onnx"]
    for agent in json.loads(meta["agents"]):
        name = f"policy_{agent['name']}.onnx"
        a0, ad = agent["action_start"], agent["action_dim"]
        part, _ = run(f"{d}/{name}", obs)
        if not compare(f"{name} (actions {a0}..{a0 + ad})", part, want[:, a0:a0 + ad]):
            failures.append(name)
    if failures:
        sys.exit(f"ONNX check FAILED (random observations to {TOL}, clip rows to {CLIP_RTOL} relative): " + ", ".join(failures))
    print(f"ONNX check passed (random observations to {TOL}, clip rows to {CLIP_RTOL} relative)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
