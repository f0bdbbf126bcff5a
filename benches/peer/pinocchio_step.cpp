// The Pinocchio peer of the project's benchmarks: one adaptive control step's model work for a
// mobile manipulator (Gbar, Q*, C*, D*, B*, Y_k), done with Pinocchio's rigid-body algorithms
// plus the reduction products, timed with std::chrono. Build and run it with build_and_run.sh
// (see README.md beside this file).
//
//   pinocchio_step ROBOT.txt [--json FILE]
//
// ROBOT.txt is written by robot_info.py from `mm inspect --json`: the URDF, the coordinate names
// q = (x, y, theta, drive wheels, manipulator joints), the platform's velocity map (root-frame
// (v_x, v_y, omega) per unit wheel rate) and the joints the generator locks, with their values.
// The model: the URDF with a composite root joint (PX, PY, RZ) = the planar pose (x, y, theta) of
// the root link's frame, the locked joints removed by buildReducedModel at their values;
// z = (2 wheel rates, manipulator joint rates), qdot = Gbar(q) z.
//
// The work of one step (the same outputs as the Rust step):
//   Q* = Gbar^T M Gbar                  M by crba
//   C* = Gbar^T (C Gbar + M dGbar/dt)   C the Christoffel Coriolis matrix
//   D* = Gbar^T g                       g by computeGeneralizedGravity
//   B* = Gbar^T B                       B selects the actuated coordinates
//   Y_k = Gbar^T [Y(q, 0, Gbar zd_dot + dGbar zd) + (Y(q, v + Gbar zd, 0) - Y(q, v - Gbar zd, 0))/4]
//                                       Y by computeJointTorqueRegressor, v = Gbar z (C_k = 0)
//
// Three ways to get C Gbar are timed (each is reported):
//   ccm_composite: computeCoriolisMatrix on the composite-root model. Its result is WRONG for
//                  this model (the program prints the error); timed only as a cost reference.
//   polarization:  C(q, v) w = [rnea(q, v + w, 0) - rnea(q, v - w, 0)] / 4 for the NZ columns w
//                  of Gbar (2 NZ RNEA calls). Exact (the project's reference uses it).
//   ccm_chain:     computeCoriolisMatrix on an equivalent model whose root is a chain of simple
//                  joints PX -> PY -> RZ with massless intermediate bodies (built with
//                  appendModel). Correct (checked against polarization below).
//
// The state is the benchmarks' (benches/model_step.rs, benches/scaling.rs): q_i = 0.1 + 0.07 i,
// z_i = 0.3 - 0.05 i, zd_i = 0.2 + 0.03 i, zd_dot_i = -0.1 + 0.02 i, in the project's order.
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
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Keep the compiler from optimizing a value away (as google-benchmark's DoNotOptimize).
template <class T> inline void escape(T const &x) { asm volatile("" : : "r"(&x) : "memory"); }

// What robot_info.py wrote.
struct Info {
  std::string urdf;
  std::vector<std::string> q_names;
  double vm[3][2];
  std::vector<std::pair<std::string, double>> locks;
};

static Info read_info(const std::string &path) {
  std::ifstream f(path);
  if (!f) {
    std::cerr << path << ": cannot read file\n";
    std::exit(2);
  }
  Info info;
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "urdf") {
      s >> info.urdf;
    } else if (key == "q") {
      std::string n;
      while (s >> n) info.q_names.push_back(n);
    } else if (key == "vm") {
      s >> info.vm[0][0] >> info.vm[0][1] >> info.vm[1][0] >> info.vm[1][1] >> info.vm[2][0] >>
          info.vm[2][1];
    } else if (key == "lock") {
      std::string n;
      double v;
      s >> n >> v;
      info.locks.push_back({n, v});
    }
  }
  if (info.urdf.empty() || info.q_names.size() < 6) {
    std::cerr << path << ": needs `urdf`, `q` (at least 6 names) and `vm` lines\n";
    std::exit(2);
  }
  return info;
}

struct Robot {
  pin::Model model;
  std::vector<int> vidx;  // our coordinate i -> Pinocchio velocity index
  std::vector<int> qidx;  // our coordinate i -> Pinocchio configuration index
  std::vector<bool> angle;  // continuous joint: (cos, sin) in Pinocchio's q
};

static void index_coordinates(Robot &r, const Info &info, const std::string &root_name,
                              bool composite) {
  const pin::Model &m = r.model;
  const size_t n = info.q_names.size();
  r.vidx.assign(n, 0);
  r.qidx.assign(n, 0);
  r.angle.assign(n, false);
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
  for (size_t i = 3; i < n; ++i) {
    if (!m.existJointName(info.q_names[i])) {
      std::cerr << "no joint " << info.q_names[i] << "\n";
      std::exit(2);
    }
    const auto &j = m.joints[m.getJointId(info.q_names[i])];
    r.vidx[i] = j.idx_v();
    r.qidx[i] = j.idx_q();
    r.angle[i] = (j.nq() == 2 && j.nv() == 1);
  }
}

static VectorXd to_pin_q(const Robot &r, const VectorXd &q) {
  VectorXd qp = pin::neutral(r.model);
  for (int i = 0; i < q.size(); ++i) {
    if (r.angle[i]) {
      qp[r.qidx[i]] = std::cos(q[i]);
      qp[r.qidx[i] + 1] = std::sin(q[i]);
    } else {
      qp[r.qidx[i]] = q[i];
    }
  }
  return qp;
}

// The model without the locked joints, at their values.
static pin::Model reduce(const pin::Model &full, const Info &info) {
  std::vector<pin::JointIndex> ids;
  VectorXd q_ref = pin::neutral(full);
  for (const auto &l : info.locks) {
    if (!full.existJointName(l.first)) continue;  // merged by the URDF parser already
    const pin::JointIndex id = full.getJointId(l.first);
    const auto &j = full.joints[id];
    if (j.nq() == 2 && j.nv() == 1) {
      q_ref[j.idx_q()] = std::cos(l.second);
      q_ref[j.idx_q() + 1] = std::sin(l.second);
    } else if (j.nq() == 1) {
      q_ref[j.idx_q()] = l.second;
    }
    ids.push_back(id);
  }
  return pin::buildReducedModel(full, ids, q_ref);
}

static Robot build_composite(const Info &info) {
  pin::JointModelComposite root;
  root.addJoint(pin::JointModelPX());
  root.addJoint(pin::JointModelPY());
  root.addJoint(pin::JointModelRZ());
  pin::Model full;
  pin::urdf::buildModel(info.urdf, root, "root_joint", full);
  Robot r;
  r.model = reduce(full, info);
  r.model.gravity.linear(Eigen::Vector3d(0.0, 0.0, -9.81));
  r.model.gravity.angular().setZero();
  index_coordinates(r, info, "root_joint", true);
  return r;
}

// The same robot with the root as a chain PX -> PY -> RZ of simple joints (massless bodies).
static Robot build_chain(const Info &info) {
  pin::Model arm;
  pin::urdf::buildModel(info.urdf, pin::JointModelRZ(), "root_theta", arm);
  pin::Model arm_red = reduce(arm, info);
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
  index_coordinates(r, info, "", false);
  return r;
}

// Everything one step reads and writes, for one model.
struct Work {
  const Robot &r;
  const Info &info;
  pin::Data data;
  int n, nz, np;
  // inputs
  VectorXd q, z, zd, zd_dot;
  VectorXd qp;  // Pinocchio configuration (from q; conversion not timed)
  // intermediates
  MatrixXd G, dG, B;
  VectorXd v, w, acc, vp, vm, zero, tau_p, tau_m;
  MatrixXd M, CG, Y;
  VectorXd g;
  // outputs
  MatrixXd Gbar, Qs, Cs, Bs, Yk;
  VectorXd Ds;

  Work(const Robot &robot, const Info &inf, const VectorXd &q0, const VectorXd &z0,
       const VectorXd &zd0, const VectorXd &zdd0)
      : r(robot), info(inf), data(robot.model), q(q0), z(z0), zd(zd0), zd_dot(zdd0) {
    n = int(q.size());
    nz = n - 3;
    const int nv = r.model.nv;
    np = 10 * (r.model.njoints - 1);
    qp = to_pin_q(r, q);
    v.setZero(nv);
    w.setZero(nv);
    acc.setZero(nv);
    vp.setZero(nv);
    vm.setZero(nv);
    zero.setZero(nv);
    tau_p.setZero(nv);
    tau_m.setZero(nv);
    G.setZero(nv, nz);
    dG.setZero(nv, nz);
    B.setZero(nv, nz);
    M.setZero(nv, nv);
    CG.setZero(nv, nz);
    Y.setZero(nv, np);
    g.setZero(nv);
    for (int i = 0; i < nz; ++i) B(r.vidx[3 + i], i) = 1.0;  // actuated: wheels, arm joints
  }

  // Gbar(q), dGbar/dt (rows in Pinocchio's velocity order), v = Gbar z, w = Gbar zd,
  // acc = Gbar zd_dot + dGbar zd.
  void gbar() {
    const auto &K = info.vm;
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
    for (int i = 0; i < nz; ++i) G(r.vidx[3 + i], i) = 1.0;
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
    for (int k = 0; k < nz; ++k) {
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
  const long iters = std::max(20L, long(0.02 / per));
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

static double max_abs(const MatrixXd &a) { return a.size() ? a.cwiseAbs().maxCoeff() : 0.0; }

static void json_matrix(std::ostream &o, const char *name, const MatrixXd &m) {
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
  std::string info_path, json_out;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--json" && i + 1 < argc)
      json_out = argv[++i];
    else
      info_path = a;
  }
  if (info_path.empty()) {
    std::cerr << "usage: pinocchio_step ROBOT.txt [--json FILE] (ROBOT.txt from robot_info.py)\n";
    return 2;
  }
  const Info info = read_info(info_path);
  Robot comp = build_composite(info);
  Robot chain = build_chain(info);
  const int n = int(info.q_names.size()), nz = n - 3;
  if (comp.model.nv != n || chain.model.nv != n) {
    std::cerr << "expected nv = " << n << ", got " << comp.model.nv << ", " << chain.model.nv
              << "\n";
    return 2;
  }
  // The benchmarks' state.
  VectorXd q(n), z(nz), zd(nz), zd_dot(nz);
  for (int i = 0; i < n; ++i) q[i] = 0.1 + 0.07 * i;
  for (int i = 0; i < nz; ++i) {
    z[i] = 0.3 - 0.05 * i;
    zd[i] = 0.2 + 0.03 * i;
    zd_dot[i] = -0.1 + 0.02 * i;
  }

  Work W(comp, info, q, z, zd, zd_dot);
  Work Wc(chain, info, q, z, zd, zd_dot);
  const long nparams = W.np;
  // Standard parameters (Pinocchio's order) for the self-check Y_k pi = Q* zd_dot + C* zd + D*.
  VectorXd pi(nparams);
  for (int j = 1; j < comp.model.njoints; ++j)
    pi.segment<10>(10 * (j - 1)) = comp.model.inertias[j].toDynamicParameters();

  // ---- correctness at the state -------------------------------------------------------------
  W.gbar();
  W.crba();
  W.gravity();
  W.coriolis_polarization();
  const MatrixXd CG_exact = W.CG;
  W.regressor_yk();
  W.products();
  const MatrixXd Cs_exact = W.Cs;
  const VectorXd tau = W.Qs * zd_dot + W.Cs * zd + W.Ds;
  const double yk_res = (W.Yk * pi - tau).cwiseAbs().maxCoeff();
  W.coriolis_ccm();
  const double ccm_err = max_abs(W.G.transpose() * (W.CG - CG_exact));
  Wc.gbar();
  Wc.coriolis_ccm();
  const double chain_err = max_abs(Wc.G.transpose() * Wc.CG - W.G.transpose() * CG_exact);
  bool same_order = true;
  for (int i = 0; i < n; ++i) same_order &= comp.vidx[i] == chain.vidx[i];
  std::printf("pinocchio %d.%d.%d, model %s: nq %d nv %d njoints %d, P %ld\n",
              PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION,
              info.urdf.c_str(), comp.model.nq, comp.model.nv, comp.model.njoints, nparams);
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
    MatrixXd Gours(n, nz);
    for (int i = 0; i < n; ++i) Gours.row(i) = W.G.row(comp.vidx[i]);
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
  part("coriolis: polarization, 2 NZ x rnea", [&] { W.coriolis_polarization(); escape(W.CG); });
  part("coriolis: computeCoriolisMatrix PX-PY-RZ", [&] { Wc.coriolis_ccm(); escape(Wc.CG); });
  part("gravity (computeGeneralizedGravity)", [&] { W.gravity(); escape(W.g); });
  part("rnea (one call, for scale)", [&] {
    W.tau_p = pin::rnea(W.r.model, W.data, W.qp, W.v, W.acc);
    escape(W.tau_p);
  });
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
  step("step_exact_polarization: crba, 2 NZ x rnea, g, 3 x regressor", [&] {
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
