// Pinocchio on the same machine as `cargo bench --bench dynamics` (not part of the Rust build).
//
// Builds the very tree hafo-robots describes (from `cargo run --release --example model_table`), header
// templates compiled with -O3 -march=native, and times each algorithm on 64 random states: 15 repeats of
// 20 000 calls, median (min, max) per call. Build and run with benches/reference/pinocchio_bench.sh.
// The model is built in this file rather than parsed by libpinocchio_parsers: the wheel's library is
// compiled without -march=native, and Eigen's alignment then differs between the two (a crash).
#include <pinocchio/multibody.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <chrono>
#include <cstdio>
#include <vector>
#include <algorithm>
#include <functional>
using namespace pinocchio;
int main(int argc, char** argv) {
  Model model;
  {
    std::ifstream in(argv[1]);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      std::string name, t; int parent; double ax, ay, az, v[23];
      ss >> name >> parent >> t >> ax >> ay >> az;
      for (double& x : v) ss >> x;
      SE3 placement; placement.rotation() << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      placement.translation() << v[9], v[10], v[11];
      JointIndex jid;
      if (t == "F") jid = model.addJoint(parent, JointModelFreeFlyer(), placement, name);
      else if (t == "X") jid = model.addJoint(parent, JointModelRX(), placement, name);
      else if (t == "Y") jid = model.addJoint(parent, JointModelRY(), placement, name);
      else if (t == "Z") jid = model.addJoint(parent, JointModelRZ(), placement, name);
      else if (t == "G") jid = model.addJoint(parent, JointModelRevoluteUnaligned(ax, ay, az), placement, name);
      else jid = model.addJoint(parent, JointModelPrismaticUnaligned(ax, ay, az), placement, name);
      Eigen::Matrix3d I; I << v[16], v[17], v[18], v[17], v[19], v[20], v[18], v[20], v[21];
      model.appendBodyToJoint(jid, Inertia(v[12], Eigen::Vector3d(v[13], v[14], v[15]), I), SE3::Identity());
      for (int k = 0; k < model.joints[jid].nv(); ++k) model.armature[model.joints[jid].idx_v() + k] = v[22];
    }
  }
  Data data(model);
  const int n = 64;
  std::vector<Eigen::VectorXd> qs, vs, as, ts;
  srand(7);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q = randomConfiguration(model, -Eigen::VectorXd::Ones(model.nq), Eigen::VectorXd::Ones(model.nq));
    qs.push_back(q);
    vs.push_back(Eigen::VectorXd::Random(model.nv));
    as.push_back(Eigen::VectorXd::Random(model.nv));
    ts.push_back(5.0 * Eigen::VectorXd::Random(model.nv));
  }
  JointIndex fid = model.getJointId("left_wrist_yaw_joint");
  Data::Matrix6x J(6, model.nv); J.setZero();
  auto run = [&](const char* name, std::function<void(int)> f) {
    std::vector<double> med;
    for (int rep = 0; rep < 15; ++rep) {
      const int iters = 20000;
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < iters; ++k) f(k % n);
      auto t1 = std::chrono::steady_clock::now();
      med.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / iters);
    }
    std::sort(med.begin(), med.end());
    printf("%-28s %.3f us (min %.3f, max %.3f)\n", name, med[med.size() / 2], med.front(), med.back());
  };
  for (int round = 0; round < 2; ++round) {
  run("forward_kinematics", [&](int i) { forwardKinematics(model, data, qs[i]); });
  run("forward_kinematics_q_v_a", [&](int i) { forwardKinematics(model, data, qs[i], vs[i], as[i]); });
  run("frames_forward_kinematics", [&](int i) { framesForwardKinematics(model, data, qs[i]); });
  run("rnea", [&](int i) { rnea(model, data, qs[i], vs[i], as[i]); });
  run("nonlinear_effects", [&](int i) { nonLinearEffects(model, data, qs[i], vs[i]); });
  run("crba", [&](int i) { crba(model, data, qs[i]); });
  run("aba", [&](int i) { aba(model, data, qs[i], vs[i], ts[i]); });
  // Our bench case `frame_jacobian` is the frame at the origin of left_wrist_yaw_link: this joint's Jacobian.
  run("frame_jacobian", [&](int i) { computeJointJacobian(model, data, qs[i], fid, J); });
  run("center_of_mass", [&](int i) { centerOfMass(model, data, qs[i]); });
  run("minverse", [&](int i) { computeMinverse(model, data, qs[i]); });
  }
  return 0;
}
