// The Pinocchio peer of benches/model_step.rs: one adaptive control step's model work for
// rtr_2_0 (Gbar, Q*, C*, D*, B*, Y_k), done with Pinocchio's rigid-body algorithms plus the
// reduction products, timed with std::chrono. Build and run it with build_and_run.sh (see
// README.md beside this file).
//
//   pinocchio_step [URDF] [--json FILE]
//
// The model: robots/rtr_2_0.urdf with a composite root joint (PX, PY, RZ) = the planar pose
// (x, y, theta) of the chassis frame, the caster joints locked at 0 by buildReducedModel.
// q = (x, y, theta, wheel_right, wheel_left, theta1, theta2, theta3), z = (2 wheel rates, 3 joint
// rates), qdot = Gbar(q) z. Gbar for this robot (wheel radius 2, half track 1, the chassis origin
// 0.3 behind the axle midpoint): root-frame (v_x, v_y, omega) per unit wheel rate is K = [[1, 1],
// [-0.3, 0.3], [1, -1]] (columns: right, left wheel); world (xdot, ydot) = Rz(theta) (v_x, v_y).
//
// The work of one step (the same outputs as the Rust step):
//   Q* = Gbar^T M Gbar                  M by crba
//   C* = Gbar^T (C Gbar + M dGbar/dt)   C the Christoffel Coriolis matrix
//   D* = Gbar^T g                       g by computeGeneralizedGravity
//   B* = Gbar^T B                       B selects the 5 actuated coordinates
//   Y_k = Gbar^T [Y(q, 0, Gbar zd_dot + dGbar zd) + (Y(q, v + Gbar zd, 0) - Y(q, v - Gbar zd, 0))/4]
//                                       Y by computeJointTorqueRegressor, v = Gbar z (C_k = 0)
//
// Three ways to get C Gbar are timed (each is reported):
//   ccm_composite: computeCoriolisMatrix on the composite-root model. Its result is WRONG for
//                  this model (the program prints the error); timed only as a cost reference.
//   polarization:  C(q, v) w = [rnea(q, v + w, 0) - rnea(q, v - w, 0)] / 4 for the 5 columns w of
//                  Gbar (10 RNEA calls). Exact (the project's reference uses it).
//   ccm_chain:     computeCoriolisMatrix on an equivalent model whose root is a chain of simple
//                  joints PX -> PY -> RZ with massless intermediate bodies (built with
//                  appendModel). Correct (checked against polarization below).
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace pin = pinocchio;

using Mat85 = Eigen::Matrix<double, 8, 5>;
using Mat55 = Eigen::Matrix<double, 5, 5>;
using Mat88 = Eigen::Matrix<double, 8, 8>;
using Mat860 = Eigen::Matrix<double, 8, 60>;
using Mat560 = Eigen::Matrix<double, 5, 60>;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Vec5 = Eigen::Matrix<double, 5, 1>;

static const char *const Q_NAMES[8] = {"x", "y", "theta", "wheel_right_joint", "wheel_left_joint",
                                       "theta1", "theta2", "theta3"};
// Root-frame (v_x, v_y, omega) per unit wheel rate, columns right, left.
static const double K[3][2] = {{1.0, 1.0}, {-0.3, 0.3}, {1.0, -1.0}};

// Keep the compiler from optimizing a value away (as google-benchmark's DoNotOptimize).
template <class T> inline void escape(T const &x) { asm volatile("" : : "r"(&x) : "memory"); }

struct Robot {
  pin::Model model;
  int vidx[8];  // our coordinate i -> Pinocchio velocity index
  int qidx[8];  // our coordinate i -> Pinocchio configuration index
  bool angle[8];  // continuous joint: (cos, sin) in Pinocchio's q
};

static void index_coordinates(Robot &r, const std::string &root_name, bool composite) {
  const pin::Model &m = r.model;
  for (int i = 0; i < 8; ++i) r.angle[i] = false;
  if (composite) {
    const auto &rj = m.joints[m.getJointId(root_name)];
    for (int k = 0; k < 3; ++k) {
      r.vidx[k] = rj.idx_v() + k;
      r.qidx[k] = rj.idx_q() + k;
    }
  } else {
    const char *names[3] = {"root_x", "root_y", "root_theta"};
    for (int k = 0; k < 3; ++k) {
      const auto &j = m.joints[m.getJointId(names[k])];
      r.vidx[k] = j.idx_v();
      r.qidx[k] = j.idx_q();
    }
  }
  for (int i = 3; i < 8; ++i) {
    if (!m.existJointName(Q_NAMES[i])) {
      std::cerr << "no joint " << Q_NAMES[i] << "\n";
      std::exit(2);
    }
    const auto &j = m.joints[m.getJointId(Q_NAMES[i])];
    r.vidx[i] = j.idx_v();
    r.qidx[i] = j.idx_q();
    r.angle[i] = (j.nq() == 2 && j.nv() == 1);
  }
}

static Eigen::VectorXd to_pin_q(const Robot &r, const Vec8 &q) {
  Eigen::VectorXd qp = pin::neutral(r.model);
  for (int i = 0; i < 8; ++i) {
    if (r.angle[i]) {
      qp[r.qidx[i]] = std::cos(q[i]);
      qp[r.qidx[i] + 1] = std::sin(q[i]);
    } else {
      qp[r.qidx[i]] = q[i];
    }
  }
  return qp;
}

static std::vector<pin::JointIndex> caster_ids(const pin::Model &m) {
  return {m.getJointId("caster_swivel_joint"), m.getJointId("caster_wheel_joint")};
}

// The model with the composite root joint, casters locked at 0.
static Robot build_composite(const std::string &urdf) {
  pin::JointModelComposite root;
  root.addJoint(pin::JointModelPX());
  root.addJoint(pin::JointModelPY());
  root.addJoint(pin::JointModelRZ());
  pin::Model full;
  pin::urdf::buildModel(urdf, root, "root_joint", full);
  Robot r;
  r.model = pin::buildReducedModel(full, caster_ids(full), pin::neutral(full));
  r.model.gravity.linear(Eigen::Vector3d(0.0, 0.0, -9.81));
  r.model.gravity.angular().setZero();
  index_coordinates(r, "root_joint", true);
  return r;
}

// The same robot with the root as a chain PX -> PY -> RZ of simple joints (massless bodies).
static Robot build_chain(const std::string &urdf) {
  pin::Model arm;
  pin::urdf::buildModel(urdf, pin::JointModelRZ(), "root_theta", arm);
  pin::Model arm_red = pin::buildReducedModel(arm, caster_ids(arm), pin::neutral(arm));
  pin::Model base;
  pin::JointIndex jx = base.addJoint(0, pin::JointModelPX(), pin::SE3::Identity(), "root_x");
  base.addJointFrame(jx);
  base.appendBodyToJoint(jx, pin::Inertia::Zero(), pin::SE3::Identity());
  base.addBodyFrame("root_x_body", jx);
  pin::JointIndex jy = base.addJoint(jx, pin::JointModelPY(), pin::SE3::Identity(), "root_y");
  base.addJointFrame(jy);
  base.appendBodyToJoint(jy, pin::Inertia::Zero(), pin::SE3::Identity());
  pin::FrameIndex fy = base.addBodyFrame("root_y_body", jy);
  Robot r;
  r.model = pin::appendModel(base, arm_red, fy, pin::SE3::Identity());
  r.model.gravity.linear(Eigen::Vector3d(0.0, 0.0, -9.81));
  r.model.gravity.angular().setZero();
  index_coordinates(r, "", false);
  return r;
}

// Everything one step reads and writes, for one model.
struct Work {
  const Robot &r;
  pin::Data data;
  // inputs
  Vec8 q;
  Vec5 z, zd, zd_dot;
  Eigen::VectorXd qp;  // Pinocchio configuration (from q; conversion not timed)
  // intermediates
  Mat85 G, dG, B;
  Eigen::VectorXd v, w, acc, vp, vm, zero, tau_p, tau_m;
  Mat88 M;
  Mat85 CG;
  Vec8 g;
  Mat860 Y;
  // outputs
  Mat85 Gbar;
  Mat55 Qs, Cs, Bs;
  Vec5 Ds;
  Mat560 Yk;

  Work(const Robot &robot, const Vec8 &q0, const Vec5 &z0, const Vec5 &zd0, const Vec5 &zdd0)
      : r(robot), data(robot.model), q(q0), z(z0), zd(zd0), zd_dot(zdd0) {
    qp = to_pin_q(r, q);
    const int nv = r.model.nv;
    v.setZero(nv);
    w.setZero(nv);
    acc.setZero(nv);
    vp.setZero(nv);
    vm.setZero(nv);
    zero.setZero(nv);
    tau_p.setZero(nv);
    tau_m.setZero(nv);
    B.setZero();
    for (int i = 0; i < 5; ++i) B(r.vidx[3 + i], i) = 1.0;  // actuated: wheels, arm joints
  }

  // Gbar(q), dGbar/dt (rows in Pinocchio's velocity order), v = Gbar z, w = Gbar zd,
  // acc = Gbar zd_dot + dGbar zd.
  void gbar() {
    const double th = q[2], c = std::cos(th), s = std::sin(th);
    const double thdot = K[2][0] * z[0] + K[2][1] * z[1];
    G.setZero();
    dG.setZero();
    for (int k = 0; k < 2; ++k) {
      G(r.vidx[0], k) = c * K[0][k] - s * K[1][k];
      G(r.vidx[1], k) = s * K[0][k] + c * K[1][k];
      G(r.vidx[2], k) = K[2][k];
      dG(r.vidx[0], k) = thdot * (-s * K[0][k] - c * K[1][k]);
      dG(r.vidx[1], k) = thdot * (c * K[0][k] - s * K[1][k]);
    }
    for (int i = 0; i < 5; ++i) G(r.vidx[3 + i], i) = 1.0;
    Gbar = G;
    v.noalias() = G * z;
    w.noalias() = G * zd;
    acc.noalias() = G * zd_dot;
    acc.noalias() += dG * zd;
  }
  void crba() {
    pin::crba(r.model, data, qp);
    M = data.M.selfadjointView<Eigen::Upper>();
  }
  // C Gbar, three ways.
  void coriolis_ccm() {
    pin::computeCoriolisMatrix(r.model, data, qp, v);
    CG.noalias() = data.C * G;
  }
  void coriolis_polarization() {
    for (int k = 0; k < 5; ++k) {
      vp = v + G.col(k);
      vm = v - G.col(k);
      tau_p = pin::rnea(r.model, data, qp, vp, zero);
      tau_m = pin::rnea(r.model, data, qp, vm, zero);
      CG.col(k) = 0.25 * (tau_p - tau_m);
    }
  }
  void gravity() { g = pin::computeGeneralizedGravity(r.model, data, qp); }
  // The regressor combination whose reduction is Y_k (3 regressor calls).
  void regressor_yk() {
    Y = pin::computeJointTorqueRegressor(r.model, data, qp, zero, acc);
    vp = v + w;
    vm = v - w;
    Y += 0.25 * pin::computeJointTorqueRegressor(r.model, data, qp, vp, zero);
    Y -= 0.25 * pin::computeJointTorqueRegressor(r.model, data, qp, vm, zero);
  }
  // One regressor call at (q, v, acc) (not Y_k: a lower bound on the regressor's cost).
  void regressor_one() { Y = pin::computeJointTorqueRegressor(r.model, data, qp, v, acc); }
  void products() {
    Qs.noalias() = G.transpose() * M * G;
    Cs.noalias() = G.transpose() * (CG + M * dG);
    Ds.noalias() = G.transpose() * g;
    Bs.noalias() = G.transpose() * B;
    Yk.noalias() = G.transpose() * Y;
  }
  void sink() {
    escape(Gbar);
    escape(Qs);
    escape(Cs);
    escape(Ds);
    escape(Bs);
    escape(Yk);
    escape(data);
  }
};

// ns per call over `batches` batches of about 20 ms each (after a warm-up): the median and the
// minimum over the batches (the minimum is the least disturbed by other load on the machine).
struct Timing {
  double median, min;
};
template <class F> Timing time_ns(F &&f, int batches = 21) {
  using clk = std::chrono::steady_clock;
  auto t0 = clk::now();
  long n = 0;
  while (std::chrono::duration<double>(clk::now() - t0).count() < 0.05) {  // warm-up, 50 ms
    f();
    ++n;
  }
  const double per = 0.05 / double(n);
  const long iters = std::max(100L, long(0.02 / per));
  std::vector<double> r;
  for (int b = 0; b < batches; ++b) {
    auto a = clk::now();
    for (long i = 0; i < iters; ++i) f();
    auto e = clk::now();
    r.push_back(std::chrono::duration<double, std::nano>(e - a).count() / double(iters));
  }
  std::sort(r.begin(), r.end());
  return {r[r.size() / 2], r.front()};
}

static double max_abs(const Eigen::MatrixXd &a) { return a.cwiseAbs().maxCoeff(); }

template <class Mat> static void json_matrix(std::ostream &o, const char *name, const Mat &m) {
  o << "  \"" << name << "\": [";
  for (int i = 0; i < m.rows(); ++i) {
    o << (i ? ", [" : "[");
    for (int j = 0; j < m.cols(); ++j) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", m(i, j));
      o << (j ? ", " : "") << buf;
    }
    o << "]";
  }
  o << "]";
}

int main(int argc, char **argv) {
  std::string urdf = "robots/rtr_2_0.urdf";
  std::string json_out;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--json" && i + 1 < argc)
      json_out = argv[++i];
    else
      urdf = a;
  }
  Robot comp = build_composite(urdf);
  Robot chain = build_chain(urdf);
  if (comp.model.nv != 8 || chain.model.nv != 8) {
    std::cerr << "expected nv = 8, got " << comp.model.nv << ", " << chain.model.nv << "\n";
    return 2;
  }
  // The state of benches/model_step.rs.
  Vec8 q;
  q << 0.7, -1.3, 0.9, 0.4, -2.1, 0.6, 0.8, -1.1;
  Vec5 z, zd, zd_dot;
  z << 0.8, 0.3, -0.5, 0.2, 0.7;
  zd << 0.75, 0.35, -0.45, 0.25, 0.6;
  zd_dot << 0.1, -0.2, 0.3, -0.4, 0.5;

  Work W(comp, q, z, zd, zd_dot);
  Work Wc(chain, q, z, zd, zd_dot);
  const long nparams = 10 * (comp.model.njoints - 1);
  if (nparams != 60) {
    std::cerr << "expected 60 parameters, got " << nparams << "\n";
    return 2;
  }
  // Standard parameters (Pinocchio's order) for the self-check Y_k pi = Q* zd_dot + C* zd + D*.
  Eigen::VectorXd pi(nparams);
  for (int j = 1; j < comp.model.njoints; ++j)
    pi.segment<10>(10 * (j - 1)) = comp.model.inertias[j].toDynamicParameters();

  // ---- correctness at the state -------------------------------------------------------------
  W.gbar();
  W.crba();
  W.gravity();
  W.coriolis_polarization();
  const Mat85 CG_exact = W.CG;
  W.regressor_yk();
  W.products();
  const Mat55 Cs_exact = W.Cs;
  const Vec5 tau = W.Qs * zd_dot + W.Cs * zd + W.Ds;
  const double yk_res = (W.Yk * pi - tau).cwiseAbs().maxCoeff();
  W.coriolis_ccm();
  const double ccm_err = max_abs(W.G.transpose() * (W.CG - CG_exact));
  Wc.gbar();
  Wc.coriolis_ccm();
  const double chain_err = max_abs(Wc.G.transpose() * Wc.CG - W.G.transpose() * CG_exact);
  bool same_order = true;
  for (int i = 0; i < 8; ++i) same_order &= comp.vidx[i] == chain.vidx[i];
  std::printf("pinocchio %d.%d.%d, model %s: nq %d nv %d njoints %d, P %ld\n",
              PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION,
              urdf.c_str(), comp.model.nq, comp.model.nv, comp.model.njoints, nparams);
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  std::printf("build: algorithms from the wheel's precompiled libpinocchio_default "
              "(PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)\n");
#else
  std::printf("build: algorithms instantiated from the headers in this program\n");
#endif
  std::printf("check: |Y_k pi - (Q* zd_dot + C* zd + D*)|_max = %.3e\n", yk_res);
  std::printf("check: computeCoriolisMatrix (composite root): |Gbar^T (C - C_exact) Gbar|_max "
              "= %.3e  (%s)\n",
              ccm_err, ccm_err > 1e-9 ? "WRONG" : "ok");
  std::printf("check: computeCoriolisMatrix (PX-PY-RZ chain):  |Gbar^T (C - C_exact) Gbar|_max "
              "= %.3e  (%s), same velocity order: %s\n",
              chain_err, chain_err > 1e-9 ? "WRONG" : "ok", same_order ? "yes" : "no");
  if (!json_out.empty()) {
    std::ofstream o(json_out);
    o << "{\n";
    json_matrix(o, "q", q.transpose());
    o << ",\n";
    json_matrix(o, "z", z.transpose());
    o << ",\n";
    json_matrix(o, "zd", zd.transpose());
    o << ",\n";
    json_matrix(o, "zd_dot", zd_dot.transpose());
    o << ",\n";
    Eigen::Matrix<double, 8, 5> Gours;
    for (int i = 0; i < 8; ++i) Gours.row(i) = W.G.row(comp.vidx[i]);
    json_matrix(o, "G", Gours);
    o << ",\n";
    json_matrix(o, "Q_star", W.Qs);
    o << ",\n";
    json_matrix(o, "C_star", Cs_exact);
    o << ",\n";
    json_matrix(o, "D_star", W.Ds.transpose());
    o << ",\n";
    json_matrix(o, "B_star", W.Bs);
    o << ",\n";
    json_matrix(o, "Yk_pi", tau.transpose());
    o << "\n}\n";
    std::printf("wrote %s\n", json_out.c_str());
  }

  // ---- timings ------------------------------------------------------------------------------
  auto part = [&](const char *name, auto &&f) {
    const Timing t = time_ns(f);
    std::printf("  %-58s %10.1f %10.1f\n", name, t.median, t.min);
    std::fflush(stdout);
  };
  std::printf("\nparts, ns per call over 21 batches of ~20 ms: %58s\n", "median        min");
  part("gbar (Gbar, dGbar, Gbar z, Gbar zd, acc)", [&] { W.gbar(); escape(W.acc); });
  part("crba (M, symmetrized)", [&] { W.crba(); escape(W.M); });
  part("coriolis: computeCoriolisMatrix composite", [&] { W.coriolis_ccm(); escape(W.CG); });
  part("coriolis: polarization, 10 x rnea", [&] { W.coriolis_polarization(); escape(W.CG); });
  part("coriolis: computeCoriolisMatrix PX-PY-RZ", [&] { Wc.coriolis_ccm(); escape(Wc.CG); });
  part("gravity (computeGeneralizedGravity)", [&] { W.gravity(); escape(W.g); });
  part("regressor: 1 x computeJointTorqueRegressor", [&] { W.regressor_one(); escape(W.Y); });
  part("regressor: Y_k combination, 3 x regressor", [&] { W.regressor_yk(); escape(W.Y); });
  part("products (Q*, C*, D*, B*, Y_k = Gbar^T Y)", [&] { W.products(); W.sink(); });

  std::printf("\nwhole step, ns per step:\n");
  auto step = [&](const char *name, auto &&f) {
    const Timing t = time_ns(f);
    std::printf("  %-58s %10.1f %10.1f\n", name, t.median, t.min);
    std::fflush(stdout);
  };
  step("step_exact_chain: crba, ccm on PX-PY-RZ, g, 3 x regressor", [&] {
    W.gbar();
    W.crba();
    Wc.G = W.G;  // same velocity order (checked above): share Gbar and v
    Wc.v = W.v;
    Wc.coriolis_ccm();
    W.CG = Wc.CG;
    W.gravity();
    W.regressor_yk();
    W.products();
    W.sink();
  });
  step("step_exact_polarization: crba, 10 x rnea, g, 3 x regressor", [&] {
    W.gbar();
    W.crba();
    W.coriolis_polarization();
    W.gravity();
    W.regressor_yk();
    W.products();
    W.sink();
  });
  step("step_lower_bound: crba, ccm composite (wrong), g, 1 x regressor", [&] {
    W.gbar();
    W.crba();
    W.coriolis_ccm();
    W.gravity();
    W.regressor_one();
    W.products();
    W.sink();
  });
  if (!same_order) {
    std::printf("note: the chain model's velocity order differs; step_exact_chain is invalid\n");
  }
  return 0;
}
