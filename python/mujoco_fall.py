#!/usr/bin/env python3
"""The zero-action fall of a humanoid in MuJoCo, under our PD law: the MuJoCo side of the fall-time check.

    python python/mujoco_fall.py MODEL.xml [--pd-from EXPORTED.xml] [--dt 0.005] [--seconds 3]
        [--z0 0.8] [--gains-scale 1] [--cone keep|elliptic|pyramidal] [--integrator keep|euler|implicitfast]
        [--strip-meshes auto|yes|no]

MODEL.xml is any MJCF of the robot: one written by `cargo run --release --example export_mjcf`, or another one
(Unitree's `g1_29dof_rev_1_0.xml`, say) with `--pd-from` naming an exported file. The PD set-up (kp, kd, target
per joint, and the torque limit = the exported motors' ctrlrange) is read from the `hafo_kp`, `hafo_kd` and
`hafo_q_target` custom numerics of the exported file (one entry per actuator) and applied to MODEL's joints by
name. The free-joint root starts at (0, 0, z0), upright, at rest, every joint at its target.

At every physics step, for each joint, as our simulator does (`hafo-dynamics/src/sim/actuator.rs`):

    tau = clip(kp (q* - q) - kd v, -effort, effort)

with kd integrated implicitly while the torque is not clipped. In MuJoCo that is: motor ctrl = kp (q* - q) and
joint damping = kd (MuJoCo's Euler and implicitfast integrators treat joint damping implicitly) when
|kp (q* - q) - kd v| <= effort; ctrl = +-effort and no added damping when clipped. The clipping is done here, so
MuJoCo's own ctrl and actuator-force clamps are switched off (they would clip the ctrl part alone).

Prints `t S pelvis_z Z` at every whole second, then `fell_at_s X` (first time the root is below 0.5 m, or
`never`) and `final_pelvis_z Z`; notes about the set-up go to stderr. Exit status 2 on bad input.
"""

import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

FALL_HEIGHT = 0.5


def fail(message):
    print(f"mujoco_fall: {message}", file=sys.stderr)
    sys.exit(2)


def missing_mesh_files(path, root):
    """Mesh files the model names that do not exist (resolved as MuJoCo does: model dir / meshdir / file)."""
    compiler = root.find("compiler")
    base = os.path.dirname(os.path.abspath(path))
    meshdir = compiler.get("meshdir", "") if compiler is not None else ""
    if compiler is not None and compiler.get("assetdir") and not meshdir:
        meshdir = compiler.get("assetdir")
    missing = []
    for mesh in root.iter("mesh"):
        f = mesh.get("file")
        if f and not os.path.exists(os.path.join(base, meshdir, f)):
            missing.append(f)
    return missing


def strip_meshes(root):
    """Removes file meshes and every geom that uses one (collision and visual alike); returns the count."""
    names = set()
    for parent in root.iter():
        for child in list(parent):
            if child.tag == "mesh" and child.get("file"):
                names.add(child.get("name") or os.path.splitext(os.path.basename(child.get("file")))[0])
                parent.remove(child)
    removed = 0
    for parent in root.iter():
        for child in list(parent):
            if child.tag == "geom" and (child.get("type") == "mesh" or child.get("mesh") in names):
                parent.remove(child)
                removed += 1
    return removed


def load(path, strip):
    """The compiled model; file meshes removed when asked to or (auto) when their files are missing."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        fail(f"cannot read {path}: {e}")
    missing = missing_mesh_files(path, root)
    if strip == "yes" or (strip == "auto" and missing):
        removed = strip_meshes(root)
        why = f"{len(missing)} mesh files are missing" if missing else "--strip-meshes yes"
        print(f"# {path}: {why}; removed {removed} mesh geoms (collisions: primitives only)", file=sys.stderr)
        text = ET.tostring(root, encoding="unicode")
        try:
            return mujoco.MjModel.from_xml_string(text)
        except ValueError as e:
            fail(f"MuJoCo rejects {path} without its meshes: {e}")
    try:
        return mujoco.MjModel.from_xml_path(path)
    except ValueError as e:
        fail(f"MuJoCo rejects {path}: {e}")


def name(m, kind, i):
    return mujoco.mj_id2name(m, kind, i)


def pd_setup(m, path):
    """joint name -> (kp, kd, target, effort_lo, effort_hi) from the hafo custom numerics of model m."""
    data = {}
    for key in ("hafo_kp", "hafo_kd", "hafo_q_target"):
        try:
            values = np.array(m.numeric(key).data)
        except KeyError:
            fail(f"{path} has no `{key}` custom numeric: write it with examples/export_mjcf, or pass --pd-from")
        if len(values) != m.nu:
            fail(f"{path}: `{key}` has {len(values)} entries for {m.nu} actuators")
        data[key] = values
    out = {}
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            fail(f"{path}: actuator {name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)} does not drive a joint")
        j = m.actuator_trnid[a, 0]
        lo, hi = -math.inf, math.inf
        if m.actuator_ctrllimited[a]:
            lo, hi = m.actuator_ctrlrange[a] * m.actuator_gear[a, 0]
        out[name(m, mujoco.mjtObj.mjOBJ_JOINT, j)] = (
            data["hafo_kp"][a],
            data["hafo_kd"][a],
            data["hafo_q_target"][a],
            lo,
            hi,
        )
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model", help="MJCF of the robot")
    p.add_argument("--pd-from", help="exported MJCF with the hafo_* PD set-up (default: MODEL itself)")
    p.add_argument("--dt", type=float, help="time step (default: the model's)")
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--z0", type=float, default=0.8, help="initial root height (m)")
    p.add_argument("--gains-scale", type=float, default=1.0, help="kp x S, kd x sqrt(S)")
    p.add_argument("--cone", choices=["keep", "elliptic", "pyramidal"], default="keep")
    p.add_argument("--integrator", choices=["keep", "euler", "implicitfast"], default="keep")
    p.add_argument("--strip-meshes", choices=["auto", "yes", "no"], default="auto")
    a = p.parse_args()
    if a.dt is not None and not (math.isfinite(a.dt) and a.dt > 0):
        fail(f"--dt must be > 0, got {a.dt}")
    if not (math.isfinite(a.seconds) and a.seconds >= 0):
        fail(f"--seconds must be >= 0, got {a.seconds}")
    if not (math.isfinite(a.gains_scale) and a.gains_scale >= 0):
        fail(f"--gains-scale must be >= 0, got {a.gains_scale}")

    m = load(a.model, a.strip_meshes)
    pd_model = m if a.pd_from is None else load(a.pd_from, "auto")
    pd = pd_setup(pd_model, a.pd_from or a.model)
    if a.dt is not None:
        m.opt.timestep = a.dt
    if a.cone != "keep":
        m.opt.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[a.cone]
    if a.integrator != "keep":
        m.opt.integrator = {
            "euler": mujoco.mjtIntegrator.mjINT_EULER,
            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        }[a.integrator]
    dt = m.opt.timestep

    # Joints of MODEL mapped by name to their PD set-up and to the motor that drives them.
    free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        fail(f"{a.model} has {len(free)} free joints, expected one (the floating base)")
    root_q = m.jnt_qposadr[free[0]]
    motor_of = {}
    for act in range(m.nu):
        if m.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT:
            motor_of[m.actuator_trnid[act, 0]] = act
    joints = []
    for j in range(m.njnt):
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            continue
        jname = name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if jname not in pd:
            fail(f"joint `{jname}` of {a.model} has no PD set-up in {a.pd_from or a.model}")
        if j not in motor_of:
            fail(f"joint `{jname}` of {a.model} has no motor")
        act = motor_of[j]
        gear = m.actuator_gear[act, 0]
        kp, kd, target, lo, hi = pd.pop(jname)
        s = a.gains_scale
        joints.append((act, gear, m.jnt_qposadr[j], m.jnt_dofadr[j], kp * s, kd * math.sqrt(s), target, lo, hi))
    if pd:
        fail(f"{a.model} has no joint named {', '.join(sorted(pd))}")
    # Our clamp replaces MuJoCo's (see the module docs); the model's own joint damping is kept.
    m.actuator_ctrllimited[:] = 0
    m.actuator_forcelimited[:] = 0
    m.jnt_actfrclimited[:] = 0
    base_damping = m.dof_damping.copy()
    print(
        f"# {a.model}: dt {dt}, integrator {mujoco.mjtIntegrator(m.opt.integrator).name}, "
        f"cone {mujoco.mjtCone(m.opt.cone).name}, {len(joints)} PD joints, {m.ngeom} geoms",
        file=sys.stderr,
    )

    # Start: root at (0, 0, z0), upright, at rest; joints at their targets.
    d = mujoco.MjData(m)
    d.qpos[root_q : root_q + 7] = [0.0, 0.0, a.z0, 1.0, 0.0, 0.0, 0.0]
    for (_, _, qa, _, _, _, target, _, _) in joints:
        d.qpos[qa] = target
    mujoco.mj_forward(m, d)

    steps = int(round(a.seconds / dt))
    per_second = max(1, int(round(1.0 / dt)))
    fell_at = None
    for i in range(1, steps + 1):
        # Our PD law: kd implicit (as joint damping) unless the torque is clipped.
        for (act, gear, qa, va, kp, kd, target, lo, hi) in joints:
            spring = kp * (target - d.qpos[qa])
            raw = spring - kd * d.qvel[va]
            if lo <= raw <= hi:
                d.ctrl[act] = spring / gear
                m.dof_damping[va] = base_damping[va] + kd
            else:
                d.ctrl[act] = (hi if raw > hi else lo) / gear
                m.dof_damping[va] = base_damping[va]
        mujoco.mj_step(m, d)
        z = d.qpos[root_q + 2]
        if not np.all(np.isfinite(d.qpos)):
            fail(f"the state became non-finite at step {i}")
        if fell_at is None and z < FALL_HEIGHT:
            fell_at = i * dt
        if i % per_second == 0:
            print(f"t {i * dt:.0f} pelvis_z {z:.4f}")
    print("fell_at_s never" if fell_at is None else f"fell_at_s {fell_at:.3f}")
    print(f"final_pelvis_z {d.qpos[root_q + 2]:.4f}")


if __name__ == "__main__":
    main()
