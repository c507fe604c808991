"""Pinocchio reference files for the synthetic URDFs that reproduce public robot files' quirks.

Writes, next to this script:
  quirk_arm_on_world_pinocchio.json        fixed base, URDF root link `world` (UR-style), continuous, prismatic
                                           and unaligned joints, mimic, <texture/> without filename, mirrored
                                           and flat collision meshes, a collision mesh without filename,
                                           <transmission>, <gazebo>, <safety_controller>
  quirk_quadruped_pinocchio.json           free flyer on a 1e-6 kg zero-inertia `base` welded to the trunk
                                           (Gazebo export style), continuous wheels, a near-massless link of a
                                           universal joint, <inertial> without <inertia> and without <mass>,
                                           left-over xacro elements, <ros2_control>, unknown link children
  quirk_cad_inertia_pinocchio.json         a link whose CAD inertia has a principal moment of -3.5e-8 kg m^2,
                                           as Pinocchio reads the file (it uses the inertia as written)
  quirk_cad_inertia_projected_pinocchio.json
                                           the same robot with that inertia replaced by what hafo-robots makes of
                                           it (nearest physical inertia: PSD and triangle inequality, principal
                                           axes kept; then the zero moment of the resulting rod raised to 1e-9 of
                                           the largest), computed here with numpy: hafo-robots must match this
                                           one to 1e-9

Every file holds the URDF text the tests load (`urdf`) and, when it differs, the text given to Pinocchio
(`pinocchio_urdf`). Same layout as the G1 files (see ../../../../shared/reference/README.md).

Run with Pinocchio 4.1 (pip `pin`):  python make_quirk_references.py
"""

import json
import pathlib
import platform

import numpy as np
import pinocchio as pin

HERE = pathlib.Path(__file__).resolve().parent

ARM_ON_WORLD = """<?xml version="1.0"?>
<robot name="arm_on_world">
  <material name="blue"><color rgba="0 0 1 1"/><texture/></material>
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/><origin xyz="0.1 -0.2 0.5" rpy="0 0 0.4"/>
  </joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="4"/>
      <inertia ixx="0.0061" ixy="0" ixz="0" iyy="0.0061" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="package://arm/base.dae"/></geometry>
      <material name="blue"><texture/></material></visual>
    <collision><geometry><mesh filename="package://arm/base.stl" scale="-1 1 1"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/><origin xyz="0 0 0.089" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="150" velocity="3.15"/>
    <dynamics damping="0.1" friction="0.2"/>
    <safety_controller soft_lower_limit="-6" soft_upper_limit="6" k_position="15" k_velocity="10"/>
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0 -0.02 0.01" rpy="0.1 0 0"/><mass value="3.7"/>
      <inertia ixx="0.0102" ixy="0.0001" ixz="0" iyy="0.0102" iyz="-0.0002" izz="0.0067"/></inertial>
    <collision><geometry><mesh filename="package://arm/shoulder.stl" scale="0.001 -0.001 0.001"/></geometry></collision>
    <collision><geometry><mesh filename="package://arm/flat.stl" scale="1 0 1"/></geometry></collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/><origin xyz="0 0.136 0" rpy="0 1.5708 0"/>
    <axis xyz="0 1 0"/><limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.21" rpy="0 0 0"/><mass value="8.4"/>
      <inertia ixx="0.13" ixy="0.0001" ixz="0" iyy="0.13" iyz="0" izz="0.015"/></inertial>
  </link>
  <joint name="elbow_joint" type="continuous">
    <parent link="upper_arm_link"/><child link="forearm_link"/><origin xyz="0 -0.12 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="2.3"/>
      <inertia ixx="0.031" ixy="0" ixz="0" iyy="0.031" iyz="0" izz="0.004"/></inertial>
    <collision><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
    <collision><geometry><mesh/></geometry></collision>
  </link>
  <joint name="wrist_slide" type="prismatic">
    <parent link="forearm_link"/><child link="wrist_link"/><origin xyz="0 0 0.39" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.05" upper="0.05" effort="50" velocity="0.5"/>
  </joint>
  <link name="wrist_link">
    <inertial><origin xyz="0.01 0 0.02" rpy="0 0.2 0"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0001" iyy="0.0025" iyz="0" izz="0.0021"/></inertial>
  </link>
  <joint name="tool_spin" type="continuous">
    <parent link="wrist_link"/><child link="tool_link"/><origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/><limit effort="28" velocity="6"/>
  </joint>
  <link name="tool_link">
    <inertial><origin xyz="0 0.01 0.02" rpy="0 0 0"/><mass value="0.35"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="tool0_joint" type="fixed">
    <parent link="tool_link"/><child link="tool0"/><origin xyz="0 0.08 0" rpy="-1.5708 0 0"/>
  </joint>
  <link name="tool0"/>
  <joint name="finger_joint" type="revolute">
    <parent link="tool_link"/><child link="finger_link"/><origin xyz="0.02 0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.8" effort="5" velocity="2"/>
    <mimic joint="tool_spin" multiplier="2" offset="0.01"/>
  </joint>
  <link name="finger_link">
    <inertial><origin xyz="0 0.02 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <transmission name="pan_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pan_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
  </transmission>
  <gazebo><plugin name="ros_control" filename="libgazebo_ros_control.so"/></gazebo>
  <gazebo reference="tool_link"><material>Gazebo/Grey</material></gazebo>
</robot>
"""


def leg(side, y, mirror):
    """One wheeled leg: hip_x -> (near-massless universal-joint link) -> hip_y -> knee -> foot (fixed) -> wheel."""
    s = -1.0 if mirror else 1.0
    return f"""
  <joint name="{side}_hip_x" type="revolute">
    <parent link="trunk"/><child link="{side}_hip_cross"/><origin xyz="0.2 {y} 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.8" upper="0.8" effort="30" velocity="20"/>
  </joint>
  <link name="{side}_hip_cross">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1e-6"/>
      <inertia ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"/></inertial>
  </link>
  <joint name="{side}_hip_y" type="revolute">
    <parent link="{side}_hip_cross"/><child link="{side}_thigh"/><origin xyz="0 {0.05 * s} 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="3.4" effort="30" velocity="20"/>
  </joint>
  <link name="{side}_thigh">
    <inertial><origin xyz="-0.003 {-0.02 * s} -0.03" rpy="0 0 0"/><mass value="1.1"/>
      <inertia ixx="0.0055" ixy="{1e-5 * s}" ixz="-3e-4" iyy="0.0056" iyz="{-6e-5 * s}" izz="0.0011"/></inertial>
    <collision><origin xyz="0 0 -0.1" rpy="0 1.5708 0"/><geometry><box size="0.2 0.03 0.04"/></geometry></collision>
    <collision><geometry><mesh filename="package://dog/thigh.stl" scale="0.001 {0.001 * s} 0.001"/></geometry></collision>
    <sensor name="{side}_contact" type="contact"/>
  </link>
  <joint name="{side}_knee" type="revolute">
    <parent link="{side}_thigh"/><child link="{side}_calf"/><origin xyz="0 0 -0.21" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.7" upper="-0.9" effort="45" velocity="16"/>
  </joint>
  <link name="{side}_calf">
    <inertial><origin xyz="0.006 0 -0.11" rpy="0 0 0"/><mass value="0.15"/>
      <inertia ixx="0.0011" ixy="0" ixz="-1e-5" iyy="0.0011" iyz="0" izz="3e-5"/></inertial>
  </link>
  <joint name="{side}_foot_fixed" type="fixed">
    <parent link="{side}_calf"/><child link="{side}_foot"/><origin xyz="0 0 -0.21" rpy="0 0 0"/>
  </joint>
  <link name="{side}_foot">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.06"/>
      <inertia ixx="9.6e-6" ixy="0" ixz="0" iyy="9.6e-6" iyz="0" izz="9.6e-6"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="{side}_wheel" type="continuous">
    <parent link="{side}_foot"/><child link="{side}_wheel_link"/><origin xyz="0 {0.03 * s} 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit effort="10" velocity="30"/>
  </joint>
  <link name="{side}_wheel_link">
    <inertial><origin xyz="0 0 0" rpy="1.5708 0 0"/><mass value="0.3"/>
      <inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="3.5e-4"/></inertial>
    <collision><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>"""


QUADRUPED = f"""<?xml version="1.0"?>
<robot name="wheeled_dog" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="leg_length" value="0.21"/>
  <link name="base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1e-6"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="floating_base" type="fixed">
    <parent link="base"/><child link="trunk"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="trunk">
    <inertial><origin xyz="0.012 0.002 -0.0005" rpy="0 0 0"/><mass value="6"/>
      <inertia ixx="0.0158" ixy="-3.7e-5" ixz="-6.1e-4" iyy="0.0377" iyz="-2.8e-5" izz="0.0457"/></inertial>
    <visual><geometry><box size="0.27 0.19 0.11"/></geometry><material name="grey"><texture/></material></visual>
    <collision><geometry><box size="0.27 0.19 0.11"/></geometry></collision>
  </link>
  <joint name="imu_joint" type="fixed"><parent link="trunk"/><child link="imu_link"/><origin xyz="-0.02 0 0.03"/></joint>
  <link name="imu_link"/>
  <joint name="battery_joint" type="fixed"><parent link="trunk"/><child link="battery"/><origin xyz="-0.05 0 -0.03"/></joint>
  <link name="battery">
    <inertial><origin xyz="0 0 -0.01" rpy="0 0 0"/><mass value="0.5"/></inertial>
  </link>
  <joint name="lidar_joint" type="fixed"><parent link="trunk"/><child link="lidar"/><origin xyz="0.15 0 0.07"/></joint>
  <link name="lidar">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
{leg("FL", 0.05, False)}
{leg("FR", -0.05, True)}
  <ros2_control name="dog" type="system"><hardware><plugin>mock_components/GenericSystem</plugin></hardware></ros2_control>
  <gazebo reference="FL_foot"><mu1>0.6</mu1></gazebo>
</robot>
"""

# A thin CAD part whose smallest principal moment came out as -3.5e-8 kg m^2, in rotated axes, written with
# 12 digits.
_R = pin.rpy.rpyToMatrix(0.3, -0.2, 0.7)
_CAD = _R @ np.diag([-3.5e-8, 2.0e-3, 2.00002e-3]) @ _R.T


def _inertia_attrs(m):
    return (
        f'ixx="{m[0, 0]:.12e}" ixy="{m[0, 1]:.12e}" ixz="{m[0, 2]:.12e}" '
        f'iyy="{m[1, 1]:.12e}" iyz="{m[1, 2]:.12e}" izz="{m[2, 2]:.12e}"'
    )


def _cad_robot(inertia_attrs):
    return f"""<?xml version="1.0"?>
<robot name="cad_inertia">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="20" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0.12 0.01 0" rpy="0 0 0"/><mass value="0.8"/><inertia {inertia_attrs}/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="5"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.1 0 0.02" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
</robot>
"""


def _written(m):
    """The matrix as the URDF text rounds it."""
    return np.array([[float(f"{m[i, j]:.12e}") for j in range(3)] for i in range(3)])


def _project_moments(x):
    """Euclidean projection of principal moments onto the cone {lambda >= 0, lambda_i <= lambda_j + lambda_k},
    by enumerating the sets of at most three active constraints (as src/inertia.rs does)."""
    import itertools

    rows = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 1], [1, -1, 1], [1, 1, -1]], dtype=float)
    scale = np.abs(x).max()
    best, best_d = np.zeros(3), np.linalg.norm(x)
    for k in range(4):
        for active in itertools.combinations(range(6), k):
            a = rows[list(active)]
            if k and abs(np.linalg.det(a @ a.T)) < 1e-12:
                continue
            y = x - a.T @ np.linalg.solve(a @ a.T, a @ x) if k else x.copy()
            if (rows @ y >= -1e-12 * scale).all() and np.linalg.norm(x - y) < best_d:
                best, best_d = y, np.linalg.norm(x - y)
    return np.maximum(best, 0.0)


def _hafo_projection(m):
    """hafo-robots' treatment of a link inertia with a small negative principal moment (src/inertia.rs,
    docs/reliability.md): its principal moments projected onto the physical cone on the same principal axes
    (here the edge lambda1 = 0, lambda2 = lambda3); the body is then a singular rod, whose zero moment is raised
    to 1e-9 of the largest."""
    lam, vec = np.linalg.eigh((m + m.T) / 2)
    lam = _project_moments(lam)
    lam = np.maximum(lam, 1e-9 * lam.max())
    return vec @ np.diag(lam) @ vec.T


CAD_RAW = _cad_robot(_inertia_attrs(_CAD))
CAD_PROJECTED = _cad_robot(_inertia_attrs(_hafo_projection(_written(_CAD))))


def random_configuration(model, rng):
    """Pinocchio-layout q: free flyer (position, unit quaternion xyzw), revolute/prismatic within limits,
    continuous (cos, sin) of a random angle."""
    q = np.zeros(model.nq)
    for j in model.joints[1:]:
        iq = j.idx_q
        kind = j.shortname()
        if kind == "JointModelFreeFlyer":
            q[iq : iq + 3] = rng.normal(0.0, 0.5, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        elif j.nq == 2 and j.nv == 1:  # JointModelRUB{X,Y,Z}, JointModelRevoluteUnboundedUnaligned
            theta = rng.uniform(-np.pi, np.pi)
            q[iq : iq + 2] = [np.cos(theta), np.sin(theta)]
        else:
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            q[iq] = rng.uniform(lo, hi)
    return q


def sample(model, data, rng, frames, jacobian_frames):
    q = random_configuration(model, rng)
    v = rng.normal(size=model.nv)
    a = rng.normal(size=model.nv)
    tau = rng.normal(size=model.nv) * 5.0
    rnea = pin.rnea(model, data, q, v, a).copy()
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T
    aba = pin.aba(model, data, q, v, tau).copy()
    com = pin.centerOfMass(model, data, q).copy()
    kinetic = pin.computeKineticEnergy(model, data, q, v)
    potential = pin.computePotentialEnergy(model, data, q)
    q_next = pin.integrate(model, q, 0.01 * v)
    pin.framesForwardKinematics(model, data, q)
    placements = {}
    for name in frames:
        o = data.oMf[model.getFrameId(name)]
        placements[name] = {"translation": o.translation.tolist(), "rotation": o.rotation.tolist()}
    jacobians = {}
    for name in jacobian_frames:
        j = pin.computeFrameJacobian(model, data, q, model.getFrameId(name), pin.LOCAL_WORLD_ALIGNED)
        jacobians[name] = j.tolist()
    return {
        "q": q.tolist(),
        "v": v.tolist(),
        "a": a.tolist(),
        "tau": tau.tolist(),
        "rnea": rnea.tolist(),
        "nle": nle.tolist(),
        "M": m.tolist(),
        "aba": aba.tolist(),
        "com": com.tolist(),
        "total_mass": pin.computeTotalMass(model),
        "kinetic_energy": kinetic,
        "potential_energy": potential,
        "q_next": q_next.tolist(),
        "frame_placements": placements,
        "jacobians": jacobians,
    }


def write(file, description, urdf, free_flyer, frames, jacobian_frames, seed, pinocchio_urdf=None):
    text = pinocchio_urdf or urdf
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer()) if free_flyer else pin.buildModelFromXML(text)
    data = model.createData()
    rng = np.random.default_rng(seed)
    missing = [f for f in frames + jacobian_frames if not model.existFrame(f)]
    assert not missing, missing
    out = {
        "description": description,
        "generator": "hafo-robots/tests/data/make_quirk_references.py (Pinocchio 4.1, random samples)",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "seed": seed,
        "free_flyer": free_flyer,
        "nq": model.nq,
        "nv": model.nv,
        "joint_names": list(model.names)[1:],
        "joint_idx_q": [j.idx_q for j in model.joints[1:]],
        "joint_idx_v": [j.idx_v for j in model.joints[1:]],
        "lower_position_limit": model.lowerPositionLimit.tolist(),
        "upper_position_limit": model.upperPositionLimit.tolist(),
        "total_mass": pin.computeTotalMass(model),
        "gravity": model.gravity.linear.tolist(),
        "frames": frames,
        "missing_frames": [],
        "jacobian_frames": jacobian_frames,
        "conventions": "as in ../../../../shared/reference/*_pinocchio.json; continuous joints are "
        "JointModelRevoluteUnbounded: q = (cos theta, sin theta), v = theta dot",
        "urdf": urdf,
        "samples": [sample(model, data, rng, frames, jacobian_frames) for _ in range(6)],
    }
    if pinocchio_urdf is not None:
        out["pinocchio_urdf"] = pinocchio_urdf
    (HERE / file).write_text(json.dumps(out, indent=1) + "\n")
    print(file, "nq", model.nq, "nv", model.nv)


if __name__ == "__main__":
    write(
        "quirk_arm_on_world_pinocchio.json",
        "synthetic UR-style arm, fixed base, URDF root link `world`",
        ARM_ON_WORLD,
        False,
        ["world", "world_joint", "base_link", "shoulder_link", "forearm_link", "tool_link", "tool0", "finger_link"],
        ["tool0", "base_link", "finger_link"],
        seed=11,
    )
    write(
        "quirk_quadruped_pinocchio.json",
        "synthetic wheeled quadruped (two legs), free flyer on a 1e-6 kg zero-inertia base welded to the trunk",
        QUADRUPED,
        True,
        ["base", "trunk", "imu_link", "battery", "lidar", "FL_foot", "FR_foot", "FL_wheel_link", "FR_hip_cross"],
        ["FL_foot", "FR_wheel_link", "imu_link"],
        seed=12,
    )
    write(
        "quirk_cad_inertia_pinocchio.json",
        "synthetic two-link arm whose link1 inertia has a -3.5e-8 kg m^2 principal moment, as Pinocchio reads it",
        CAD_RAW,
        False,
        ["link1", "link2"],
        ["link2"],
        seed=13,
    )
    write(
        "quirk_cad_inertia_projected_pinocchio.json",
        "the same arm with link1's inertia replaced by hafo-robots' projection (PSD + triangle, axes kept, rod floor 1e-9)",
        CAD_RAW,
        False,
        ["link1", "link2"],
        ["link2"],
        seed=13,
        pinocchio_urdf=CAD_PROJECTED,
    )
