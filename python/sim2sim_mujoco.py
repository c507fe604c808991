#!/usr/bin/env python3
"""Runs a hafo policy (``policy.onnx``) on the G1 in MuJoCo: the sim2sim check of ``evaluate_g1``.

The harness rebuilds, in MuJoCo, the pipeline of ``hafo::env::HafoG1Env`` as the evaluation protocols of
``hafo::eval`` run it (forces of the training curriculum off, no domain randomisation, a fixed random velocity
command per episode, the arms on a random sum-of-sinusoids reference at α = 1):

* observations: base angular velocity (pelvis frame) × ang_vel_scale, projected gravity, the command
  (vx, vy, yaw rate, stand flag), the arm reference, joint positions minus default, joint velocities ×
  dof_vel_scale, the previous clipped actions, each entry clipped to ± observation_clip;
* actions: clipped, then PD targets default + scale · a (legs, waist) and ref + clamp(scale · a, ±Δ) (arms);
  the PD law tau = kp (target − q) − kd q̇, clipped to the torque limit, is evaluated at every physics step,
  ``decimation`` physics steps per policy step, with kd integrated implicitly (as MuJoCo joint damping) while
  the torque is not clipped, as our simulator does;
* a fall: |g_x| or |g_y| above max_gravity_xy, or the pelvis below min_base_height.

Everything robot-specific comes from ``deploy.json`` (written by ``train_g1`` beside ``policy.onnx``) and
``env_config.json``; the robot itself from an MJCF: ours (``cargo run --release --example export_mjcf``) or
a user's (Unitree's ``g1_29dof_rev_1_0.xml``), joints mapped by name (``x`` or ``x_joint``).

Protocols (``--protocol``): ``hand-loads`` (Table 1: a downward force of 10, 30, 50 N on each rubber hand,
rising linearly from zero over ``--hand-ramp`` seconds, 2 by default as in ``evaluate_g1``; 0 for a step),
``suspension`` (Table 2: the pelvis spring-damper always engaged on its lift-hold-lower schedule at
level 1, lifted high enough that every episode is suspended), ``thrust`` (Figure 4: pelvis thrusts from 8 directions, sustained and for 1 s, 25-300 N, standing
command), ``none`` (no external force). Each prints one line per case in ``evaluate_g1``'s format:
``table1 hand_force_10N e_upper_rad=.. e_vel=.. delta_a=.. fell=.. fall_time_s=.. episodes=..``.

    python python/sim2sim_mujoco.py --policy policies/g1_hafo/policy.onnx --mjcf runs/g1.xml \
        --protocol hand-loads [--envs 16] [--seconds 10] [--zero-actions]
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys

import numpy as np


def fail(msg: str) -> None:
    print(f"sim2sim_mujoco: {msg}", file=sys.stderr)
    sys.exit(2)


try:
    import mujoco
except ImportError as e:  # pragma: no cover - a missing install is a clear error, not a crash
    fail(f"cannot import mujoco ({e}); pip install -r python/requirements.txt")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mujoco_fall import load as load_model  # noqa: E402 - the MJCF loader shared with the fall-time check


class Robot:
    """The MJCF model and the index maps from the policy's joint order into MuJoCo's arrays."""

    def __init__(self, mjcf: str, spec: dict, sim_dt: float):
        self.model = load_model(mjcf, "auto")
        m = self.model
        m.opt.timestep = sim_dt
        names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(m.njnt)}
        self.qadr, self.vadr = [], []
        for n in spec["joint_names"]:
            cands = [n, n + "_joint", n.removesuffix("_joint")]
            j = next((names[c] for c in cands if c in names), None)
            if j is None:
                fail(f"joint {n} of the policy is not in {mjcf}")
            if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                fail(f"joint {n} in {mjcf} is not a hinge")
            self.qadr.append(int(m.jnt_qposadr[j]))
            self.vadr.append(int(m.jnt_dofadr[j]))
        self.qadr = np.array(self.qadr)
        self.vadr = np.array(self.vadr)
        free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            fail(f"{mjcf} must have exactly one free joint (the pelvis), found {len(free)}")
        self.root_q = int(m.jnt_qposadr[free[0]])
        self.root_v = int(m.jnt_dofadr[free[0]])
        self.root_body = int(m.jnt_bodyid[free[0]])

        def body(name: str) -> int:
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            if b < 0:
                fail(f"body {name} is not in {mjcf}")
            return b

        self.hand_bodies = [body(spec["bodies"]["left_hand"]), body(spec["bodies"]["right_hand"])]
        self.hand_points = [np.array(p, dtype=float) for p in spec["hand_points"]]
        if spec["bodies"]["pelvis"] != mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, self.root_body):
            print(
                f"# note: the free joint's body is "
                f"{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, self.root_body)}, "
                f"the policy's pelvis is {spec['bodies']['pelvis']}",
            )


class Reference:
    """A random arm reference: per joint a centre plus a sum of sinusoids inside shrunk limits (the same
    distribution as ``hafo::env::reference::ArmReference``, drawn with numpy's generator)."""

    def __init__(self, cfg: dict, default, lower, upper, rng: np.random.Generator):
        fixed = rng.random() < cfg["static_probability"]
        self.centre, self.terms = [], []
        n = max(cfg["sinusoids"], 1)
        f0, f1 = cfg["frequency_hz"]
        for d, lo, hi in zip(default, lower, upper):
            m = cfg["limit_margin"] * (hi - lo)
            lo, hi = lo + m, hi - m
            d = min(max(d, lo), hi)
            u = lo + (hi - lo) * rng.random()
            c = d + cfg["centre_spread"] * (u - d)
            room = max(min(c - lo, hi - c), 0.0) * cfg["amplitude_fraction"]
            terms = []
            for _ in range(cfg["sinusoids"]):
                a = room * rng.random() / n
                f = f0 + (f1 - f0) * rng.random()
                ph = 2.0 * math.pi * rng.random()
                terms.append((0.0 if fixed else a, 2.0 * math.pi * f, ph))
            self.centre.append(c)
            self.terms.append(terms)

    def position(self, t: float) -> np.ndarray:
        return np.array(
            [c + sum(a * math.sin(w * t + p) for a, w, p in ts) for c, ts in zip(self.centre, self.terms)]
        )

    def velocity(self, t: float) -> np.ndarray:
        return np.array([sum(a * w * math.cos(w * t + p) for a, w, p in ts) for ts in self.terms])


class Suspension:
    """The pelvis spring-damper on its suspension schedule at curriculum level 1, always engaged (the set-up of
    ``hafo::eval::suspension``): F = K (x_des − x) + D (ẋ_des − ẋ) at the attachment point, evaluated once per
    policy step; the anchor holds, lifts by h ~ U(height_m) (smoothstep), holds, lowers and releases, and a new
    schedule starts at the current pelvis when one ends or when the spring re-engages."""

    def __init__(self, forces: dict, rng: np.random.Generator):
        sp = forces["spring"]
        self.k = np.array(sp["stiffness"], dtype=float)
        self.c = np.array(sp["damping"], dtype=float)
        self.offset = np.array(sp["attach_offset"], dtype=float)
        self.max_force = sp["max_force"]
        self.ranges = forces["suspension"]
        self.rng = rng
        self.phases = None
        self.t = 0.0

    def sample(self, start: np.ndarray) -> None:
        r, u = self.ranges, (lambda p: self.rng.uniform(p[0], p[1]))
        hold_before, h, lift, hold, lower = (
            u(r["hold_before_s"]), u(r["height_m"]), u(r["lift_s"]), u(r["hold_s"]), u(r["lower_s"]))
        self.start = start + np.array(r["start_offset"], dtype=float)
        self.phases = [("hold", hold_before, 0.0), ("move", lift, h), ("hold", hold, 0.0), ("move", lower, -h),
                       ("release", 0.0, 0.0)]
        self.t = 0.0

    def duration(self) -> float:
        return sum(d for _, d, _ in self.phases)

    def target(self, t: float):
        origin, t0, active = self.start.copy(), 0.0, True
        for kind, d, dz in self.phases:
            inside = t < t0 + d
            if kind == "hold":
                active = True
            elif kind == "release":
                active = False
            else:
                active = True
                if inside:
                    tau = (t - t0) / d
                    s, ds = tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)
                    return origin + np.array([0.0, 0.0, dz * s]), np.array([0.0, 0.0, dz * ds / d]), True
                origin = origin + np.array([0.0, 0.0, dz])
            if inside:
                break
            t0 += d
        return origin, np.zeros(3), active

    def force(self, d, root_body: int, root_v: int, dt: float):
        """(force, world point) of this policy step, and advances the schedule clock."""
        rot = d.xmat[root_body].reshape(3, 3)
        point = d.xpos[root_body] + rot @ self.offset
        if self.phases is None or self.t > self.duration():
            self.sample(d.xpos[root_body] + rot @ self.offset)
        pos, vel, active = self.target(self.t)
        self.t += dt
        if not active:
            return np.zeros(3), point
        # Velocity of the attachment point: v + ω × r (MuJoCo's free joint: world linear, body angular velocity).
        v_lin = d.qvel[root_v:root_v + 3]
        w = rot @ d.qvel[root_v + 3:root_v + 6]
        v = v_lin + np.cross(w, rot @ self.offset)
        spring = self.k * (pos - point)
        damper = self.c * (vel - v)
        f = spring + damper
        if self.max_force is not None and np.linalg.norm(f) > self.max_force:
            f = f * (self.max_force / np.linalg.norm(f))
        return f, point


def quat_rotate_inverse(q_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q)ᵀ v for a unit quaternion (w, x, y, z)."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, q_wxyz)
    return r.reshape(3, 3).T @ v


class Episode:
    """One environment: MuJoCo data, command, reference, hand forces and the running metrics."""

    def __init__(self, robot: Robot, spec: dict, env_cfg: dict, command, hand_forces, alpha: float,
                 rng: np.random.Generator, thrust=None, suspension=None):
        self.r, self.spec = robot, spec
        # A model of its own: the PD damping is written into its joint damping at every physics step.
        self.m = copy.deepcopy(robot.model)
        self.base_damping = self.m.dof_damping.copy()
        self.d = mujoco.MjData(self.m)
        nl = spec["num_lower"]
        self.default = np.array(spec["default_dof_pos"])
        self.lower = np.array(spec["dof_lower"])
        self.upper = np.array(spec["dof_upper"])
        self.kp, self.kd = np.array(spec["kp"]), np.array(spec["kd"])
        self.tau_max = np.array(spec["torque_limit"])
        ref_cfg = dict(env_cfg["reference"])
        ref_cfg["static_probability"] = 0.0  # the protocols never hold a static arm pose
        self.ref = Reference(ref_cfg, self.default[nl:], self.lower[nl:], self.upper[nl:], rng)
        self.alpha = alpha
        self.command = np.array(command, dtype=float)
        self.stand = 1.0 if not np.any(self.command) else 0.0
        self.hand_forces = [np.array(f, dtype=float) for f in hand_forces]
        self.hand_ramp = 0.0  # seconds over which the hand forces rise from zero (run_case sets it)
        # (world force, start s, duration s) on the pelvis origin, or None.
        self.thrust = thrust
        # The pelvis spring-damper of Table 2, or None.
        self.suspension = suspension
        self.actions = np.zeros(len(self.default))
        self.time = 0.0
        self.fell_at = None
        self.sums = np.zeros(3)
        self.count = 0
        # Reset: lower joints default × U(scale), arms on the reference, root at rest height with a random twist.
        d, r = self.d, robot
        lo_s, hi_s = env_cfg["reset"]["lower_dof_scale"]
        q = self.default.copy()
        q[:nl] = self.default[:nl] * rng.uniform(lo_s, hi_s, nl)
        q[nl:] = self.ref.position(0.0)
        q = np.clip(q, self.lower, self.upper)
        d.qpos[:] = robot.model.qpos0
        d.qvel[:] = 0.0
        d.qpos[r.root_q:r.root_q + 3] = [0.0, 0.0, spec["base_height"]]
        d.qpos[r.root_q + 3:r.root_q + 7] = [1.0, 0.0, 0.0, 0.0]
        d.qpos[r.qadr] = q
        d.qvel[r.vadr[nl:]] = self.ref.velocity(0.0)
        rv = env_cfg["reset"]["root_velocity"]
        d.qvel[r.root_v:r.root_v + 6] = rng.uniform(-rv, rv, 6)
        mujoco.mj_forward(self.m, d)

    def arm_reference(self) -> np.ndarray:
        q0 = self.d.qpos[self.r.qadr[self.spec["num_lower"]:]]
        return q0 + self.alpha * (self.ref.position(self.time) - q0)

    def observe(self) -> np.ndarray:
        s, d, r = self.spec, self.d, self.r
        off = s["observation_offsets"]
        o = np.zeros(s["observation_dim"], dtype=np.float64)
        quat = d.qpos[r.root_q + 3:r.root_q + 7]
        o[off["ang_vel"]:off["ang_vel"] + 3] = d.qvel[r.root_v + 3:r.root_v + 6] * s["ang_vel_scale"]
        o[off["gravity"]:off["gravity"] + 3] = quat_rotate_inverse(quat, np.array([0.0, 0.0, -1.0]))
        o[off["commands"]:off["commands"] + 4] = [*self.command, self.stand]
        self.ref_alpha = self.arm_reference()
        o[off["upper_ref"]:off["upper_ref"] + len(self.ref_alpha)] = self.ref_alpha
        n = len(self.default)
        o[off["dof_pos"]:off["dof_pos"] + n] = d.qpos[r.qadr] - self.default
        o[off["dof_vel"]:off["dof_vel"] + n] = d.qvel[r.vadr] * s["dof_vel_scale"]
        o[off["actions"]:off["actions"] + n] = self.actions
        c = s["observation_clip"]
        return np.clip(o, -c, c).astype(np.float32)

    def step(self, raw_actions: np.ndarray, settle_s: float) -> None:
        """One policy step; updates the metrics after ``settle_s``."""
        s, d, r, m = self.spec, self.d, self.r, self.m
        if self.fell_at is not None:
            return
        prev = self.actions.copy()
        self.actions = np.clip(raw_actions.astype(np.float64), -s["action_clip"], s["action_clip"])
        nl = s["num_lower"]
        off = s["action_scale"] * self.actions
        target = np.empty_like(self.default)
        target[:nl] = self.default[:nl] + off[:nl]
        lim = s["upper_residual_limit"]
        target[nl:] = self.ref_alpha + np.clip(off[nl:], -lim, lim)
        thrust = None
        if self.thrust is not None:
            force, start, duration = self.thrust
            if self.time >= start and self.time - start < duration:
                thrust = np.asarray(force, dtype=float)
        pelvis_force = None
        if self.suspension is not None:
            pelvis_force = self.suspension.force(d, r.root_body, r.root_v, s["sim_dt"] * s["decimation"])
        for _ in range(s["decimation"]):
            d.qfrc_applied[:] = 0.0
            d.xfrc_applied[:] = 0.0
            # Our PD law with kd implicit while the torque is not clipped (joint damping in MuJoCo's Euler step),
            # the clipped torque alone when it is, as hafo-dynamics' actuator and python/mujoco_fall.py do.
            spring = self.kp * (target - d.qpos[r.qadr])
            raw = spring - self.kd * d.qvel[r.vadr]
            free = np.abs(raw) <= self.tau_max
            d.qfrc_applied[r.vadr] = np.where(free, spring, np.clip(raw, -self.tau_max, self.tau_max))
            m.dof_damping[r.vadr] = self.base_damping[r.vadr] + np.where(free, self.kd, 0.0)
            ramp = 1.0 if self.hand_ramp <= 0.0 else min(1.0, self.time / self.hand_ramp)
            for side in range(2):
                f = ramp * self.hand_forces[side]
                if np.any(f):
                    b = r.hand_bodies[side]
                    p = d.xpos[b] + d.xmat[b].reshape(3, 3) @ r.hand_points[side]
                    mujoco.mj_applyFT(m, d, f, np.zeros(3), p, b, d.qfrc_applied)
            if pelvis_force is not None and np.any(pelvis_force[0]):
                f, p = pelvis_force
                mujoco.mj_applyFT(m, d, f, np.zeros(3), p, r.root_body, d.qfrc_applied)
            if thrust is not None:
                b = r.root_body
                mujoco.mj_applyFT(m, d, thrust, np.zeros(3), d.xpos[b].copy(), b, d.qfrc_applied)
            mujoco.mj_step(m, d)
        t_before = self.time
        self.time += s["sim_dt"] * s["decimation"]
        quat = d.qpos[r.root_q + 3:r.root_q + 7]
        g = quat_rotate_inverse(quat, np.array([0.0, 0.0, -1.0]))
        z = d.qpos[r.root_q + 2]
        if abs(g[0]) > s["max_gravity_xy"] or abs(g[1]) > s["max_gravity_xy"] or z < s["min_base_height"]:
            self.fell_at = t_before + s["sim_dt"] * s["decimation"]
            return
        if self.time <= settle_s:
            return
        nl = s["num_lower"]
        q_arm = d.qpos[r.qadr[nl:]]
        # E_upper is measured against the full reference, as hafo::eval does (ref_α only at α = 1).
        ref = self.ref.position(self.time)
        v_base = quat_rotate_inverse(quat, d.qvel[r.root_v:r.root_v + 3])
        measured = np.array([v_base[0], v_base[1], d.qvel[r.root_v + 5]])
        self.sums += [
            np.mean(np.abs(ref - q_arm)),
            float(np.linalg.norm(self.command - measured)),
            float(np.mean(np.abs(self.actions - prev))),
        ]
        self.count += 1


def stat(values) -> str:
    if len(values) == 0:
        return "n/a"
    v = np.asarray(values, dtype=float)
    return f"{v.mean():.3f}±{v.std():.3f}"


def commands(n: int, r: float, small: float, rng: np.random.Generator):
    out = []
    for _ in range(n):
        c = rng.uniform(-r, r, 3) if r > 0 else np.zeros(3)
        if math.hypot(c[0], c[1]) < small:
            c[0] = c[1] = 0.0
        out.append(c)
    return out


def run_case(robot, spec, env_cfg, policy, cmds, hand_forces, args, rng, thrusts=None, suspension=False):
    thrusts = thrusts or [None] * len(cmds)
    eps = [
        Episode(robot, spec, env_cfg, c, hand_forces, args.alpha, rng, t,
                Suspension(env_cfg["forces"], rng) if suspension else None)
        for c, t in zip(cmds, thrusts)
    ]
    for e in eps:
        e.hand_ramp = args.hand_ramp
    steps = round(args.seconds / (spec["sim_dt"] * spec["decimation"]))
    n_act = len(spec["joint_names"])
    for _ in range(steps):
        live = [e for e in eps if e.fell_at is None]
        if not live:
            break
        obs = np.stack([e.observe() for e in live])
        if policy is None:
            acts = np.zeros((len(live), n_act), dtype=np.float32)
        else:
            acts = policy(obs)
        for e, a in zip(live, acts):
            e.step(a, args.settle)
    measured = [e for e in eps if e.count > 0]
    falls = [e.fell_at for e in eps if e.fell_at is not None]
    return {
        "e_upper": [e.sums[0] / e.count for e in measured],
        "e_vel": [e.sums[1] / e.count for e in measured],
        "delta_a": [e.sums[2] / e.count for e in measured],
        "fell": len(falls) / len(eps),
        "fall_times": falls,
        "episodes": len(eps),
        "fell_at": [e.fell_at for e in eps],
    }


def line(protocol: str, case: str, r: dict) -> None:
    print(
        f"{protocol} {case} e_upper_rad={stat(r['e_upper'])} e_vel={stat(r['e_vel'])} "
        f"delta_a={stat(r['delta_a'])} fell={r['fell']:.2f} fall_time_s={stat(r['fall_times'])} "
        f"episodes={r['episodes']}",
        flush=True,
    )


def load_policy(path: str):
    try:
        import onnxruntime as ort
    except ImportError as e:
        fail(f"cannot import onnxruntime ({e}); pip install -r python/requirements.txt")
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    name = sess.get_inputs()[0].name
    out = sess.get_outputs()[0].name
    return lambda obs: sess.run([out], {name: obs.astype(np.float32)})[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", help="policy.onnx (deploy.json and env_config.json are read beside it)")
    ap.add_argument("--deploy", help="deploy.json (default: beside --policy)")
    ap.add_argument("--env-config", help="env_config.json (default: beside --policy / --deploy)")
    ap.add_argument("--mjcf", required=True, help="the robot's MJCF (ours from export_mjcf, or Unitree's)")
    ap.add_argument("--protocol", default="hand-loads", choices=["hand-loads", "suspension", "thrust", "none"])
    ap.add_argument("--zero-actions", action="store_true", help="every action 0 (no policy)")
    ap.add_argument("--envs", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--settle", type=float, default=2.0)
    ap.add_argument("--alpha", type=float, default=1.0)
    ap.add_argument("--hand-ramp", type=float, default=2.0,
                    help="Table 1: seconds over which the hand loads rise from zero (0: a step at the reset)")
    ap.add_argument("--command-range", type=float, default=0.5)
    ap.add_argument("--sim-dt", type=float, help="physics step (default: the deploy spec's)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if args.envs < 1 or not (args.seconds > 0) or not (0 <= args.settle < args.seconds):
        fail("need --envs >= 1, --seconds > 0 and 0 <= --settle < --seconds")
    if not 0.0 <= args.alpha <= 1.0:
        fail("--alpha must be in [0, 1]")
    if not (args.hand_ramp >= 0.0 and math.isfinite(args.hand_ramp)):
        fail("--hand-ramp must be finite and >= 0")
    if args.policy is None and not args.zero_actions:
        fail("pass --policy PATH/policy.onnx or --zero-actions")
    base = os.path.dirname(args.policy or args.deploy or ".")
    deploy = args.deploy or os.path.join(base, "deploy.json")
    env_file = args.env_config or os.path.join(os.path.dirname(deploy), "env_config.json")
    for p in (deploy, env_file):
        if not os.path.exists(p):
            fail(f"{p} not found (train_g1 writes deploy.json and env_config.json beside policy.onnx)")
    spec = json.load(open(deploy))
    if spec.get("format") != "hafo deploy spec v1":
        fail(f"{deploy}: not a hafo deploy spec v1 (format {spec.get('format')!r})")
    env_cfg = json.load(open(env_file))
    if args.sim_dt:
        spec["decimation"] = max(1, round(spec["sim_dt"] * spec["decimation"] / args.sim_dt))
        spec["sim_dt"] = args.sim_dt
    robot = Robot(args.mjcf, spec, spec["sim_dt"])
    policy = None if args.zero_actions else load_policy(args.policy)
    print(f"# mjcf: {args.mjcf}; policy: {'none (zero actions)' if policy is None else args.policy}; "
          f"mujoco {mujoco.__version__}, dt {spec['sim_dt']}, decimation {spec['decimation']}")
    rng = np.random.default_rng(args.seed)
    small = env_cfg["commands"]["small_command_threshold"]
    cmds = commands(args.envs, args.command_range, small, rng)
    if args.protocol == "hand-loads":
        for f in (10.0, 30.0, 50.0):
            forces = [np.array([0.0, 0.0, -f]), np.array([0.0, 0.0, -f])]
            r = run_case(robot, spec, env_cfg, policy, cmds, forces, args, rng)
            line("table1", f"hand_force_{f:g}N", r)
    elif args.protocol == "suspension":
        # hafo::eval::suspension_lift_m: the lift is the spring's stretch at the robot's weight plus U(0.2, 0.5) m,
        # so that every episode is suspended (the other schedule ranges as configured).
        stretch = float(robot.model.body_mass.sum()) * 9.81 / float(env_cfg["forces"]["spring"]["stiffness"][2])
        env_cfg["forces"]["suspension"]["height_m"] = [stretch + 0.2, stretch + 0.5]
        r = run_case(robot, spec, env_cfg, policy, cmds, [np.zeros(3), np.zeros(3)], args, rng, suspension=True)
        line("table2", "suspension", r)
    elif args.protocol == "thrust":
        # Figure 4 as hafo::eval::thrust_tolerance: a standing command, a pelvis thrust from each of 8 horizontal
        # directions from the settling time on, sustained or for 1 s, magnitudes 25..300 N; per direction the
        # largest magnitude survived with every smaller one survived too.
        magnitudes = [25.0 * k for k in range(1, 13)]
        directions = 8
        for name, duration in (("sustained", math.inf), ("transient_1s", 1.0)):
            thrusts, cmd = [], []
            for dd in range(directions):
                ang = 2.0 * math.pi * dd / directions
                for mag in magnitudes:
                    thrusts.append(([mag * math.cos(ang), mag * math.sin(ang), 0.0], args.settle, duration))
                    cmd.append(np.zeros(3))
            r = run_case(robot, spec, env_cfg, policy, cmd, [np.zeros(3), np.zeros(3)], args, rng, thrusts)
            cells, early = [], 0
            for dd in range(directions):
                fell = r["fell_at"][dd * len(magnitudes):(dd + 1) * len(magnitudes)]
                best = 0.0
                for mag, f in zip(magnitudes, fell):
                    if f is not None:
                        break
                    best = mag
                early += sum(1 for f in fell if f is not None and f <= args.settle)
                cells.append(f"{360.0 * dd / directions:.0f}deg={best:.0f}N")
            print(f"figure4 {name} max_survived {' '.join(cells)} "
                  f"fell_before_thrust={early}/{directions * len(magnitudes)}", flush=True)
    else:
        r = run_case(robot, spec, env_cfg, policy, cmds, [np.zeros(3), np.zeros(3)], args, rng)
        line("none", "no_force", r)


if __name__ == "__main__":
    main()
