// Pinocchio's own code generation as a peer: the step of pinocchio_step.cpp (Gbar, Q*, C*, D*,
// B*, Y_k, with C from computeCoriolisMatrix on the PX-PY-RZ chain and Y_k from three
// regressor calls) taped once with CppAD on CppADCodeGen scalars, generated as C source,
// compiled by gcc into a shared library, loaded, and timed. Build and run it with
// build_and_run.sh --codegen (see README.md beside this file).
//
//   pinocchio_codegen ROBOT.txt [--dir DIR]
//
// X = (q, z, zd, zd_dot) in the project's coordinate order (q of N, the others of NZ); the
// output Y holds Gbar (N x NZ), Q*, C*, D*, B* and Y_k (NZ x P), column-major, in Pinocchio's
// velocity order for Gbar's rows and its body order for Y_k's columns. The generated function
// is checked against the interpreted Pinocchio step at the benchmark state before it is timed.
#include <pinocchio/codegen/cppadcg-algo.hpp>

#include <unistd.h>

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
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;

template <class T> inline void escape(T const &x) { asm volatile("" : : "r"(&x) : "memory"); }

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
  return info;
}

static pin::Model reduce(const pin::Model &full, const Info &info) {
  std::vector<pin::JointIndex> ids;
  VectorXd q_ref = pin::neutral(full);
  for (const auto &l : info.locks) {
    if (!full.existJointName(l.first)) continue;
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

// The robot with the root as a chain PX -> PY -> RZ of simple joints (massless bodies): the
// model on which computeCoriolisMatrix is exact.
static pin::Model build_chain(const Info &info) {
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
  pin::Model m = pin::appendModel(base, arm_red, fy, pin::SE3::Identity());
  m.gravity.linear(Eigen::Vector3d(0.0, 0.0, -9.81));
  m.gravity.angular().setZero();
  m.name = "mm_step";
  return m;
}

// The step for any scalar: outputs into y (column-major blocks).
template <class S> struct Step {
  typedef pin::ModelTpl<S> Model;
  typedef pin::DataTpl<S> Data;
  typedef Eigen::Matrix<S, Eigen::Dynamic, 1> Vec;
  typedef Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> Mat;
  const Model &model;
  Data data;
  const Info &info;
  std::vector<int> vidx, qidx;
  std::vector<bool> angle;
  int n, nz, np;

  Step(const Model &m, const Info &inf) : model(m), data(m), info(inf) {
    n = int(info.q_names.size());
    nz = n - 3;
    np = 10 * (model.njoints - 1);
    vidx.assign(n, 0);
    qidx.assign(n, 0);
    angle.assign(n, false);
    const char *names[3] = {"root_x", "root_y", "root_theta"};
    for (int k = 0; k < 3; ++k) {
      const auto &j = model.joints[model.getJointId(names[k])];
      vidx[k] = j.idx_v();
      qidx[k] = j.idx_q();
    }
    for (int i = 3; i < n; ++i) {
      const auto &j = model.joints[model.getJointId(info.q_names[i])];
      vidx[i] = j.idx_v();
      qidx[i] = j.idx_q();
      angle[i] = (j.nq() == 2 && j.nv() == 1);
    }
  }

  int outputs() const { return n * nz + 3 * nz * nz + nz + nz * np; }

  // x = (q, z, zd, zd_dot); returns y.
  Vec operator()(const Vec &x) {
    using std::cos;
    using std::sin;
    const auto &K = info.vm;
    Vec q = x.segment(0, n), z = x.segment(n, nz), zd = x.segment(n + nz, nz),
        zdd = x.segment(n + 2 * nz, nz);
    const int nv = model.nv;
    Vec qp = Vec::Zero(model.nq);
    for (int i = 0; i < n; ++i) {
      if (angle[i]) {
        qp[qidx[i]] = cos(q[i]);
        qp[qidx[i] + 1] = sin(q[i]);
      } else {
        qp[qidx[i]] = q[i];
      }
    }
    Mat G = Mat::Zero(nv, nz), dG = Mat::Zero(nv, nz), B = Mat::Zero(nv, nz);
    const S th = q[2], c = cos(th), s = sin(th);
    const S thdot = S(K[2][0]) * z[0] + S(K[2][1]) * z[1];
    for (int k = 0; k < 2; ++k) {
      G(vidx[0], k) = c * S(K[0][k]) - s * S(K[1][k]);
      G(vidx[1], k) = s * S(K[0][k]) + c * S(K[1][k]);
      G(vidx[2], k) = S(K[2][k]);
      dG(vidx[0], k) = thdot * (-s * S(K[0][k]) - c * S(K[1][k]));
      dG(vidx[1], k) = thdot * (c * S(K[0][k]) - s * S(K[1][k]));
    }
    for (int i = 0; i < nz; ++i) {
      G(vidx[3 + i], i) = S(1);
      B(vidx[3 + i], i) = S(1);
    }
    const Vec v = G * z, w = G * zd, acc = G * zdd + dG * zd, zero = Vec::Zero(nv);
    pin::crba(model, data, qp);
    Mat M = data.M;
    M.template triangularView<Eigen::StrictlyLower>() =
        M.transpose().template triangularView<Eigen::StrictlyLower>();
    pin::computeCoriolisMatrix(model, data, qp, v);
    const Mat CG = data.C * G;
    const Vec g = pin::computeGeneralizedGravity(model, data, qp);
    Mat Y = pin::computeJointTorqueRegressor(model, data, qp, zero, acc);
    const Vec vp = v + w, vm = v - w;
    Y += S(0.25) * pin::computeJointTorqueRegressor(model, data, qp, vp, zero);
    Y -= S(0.25) * pin::computeJointTorqueRegressor(model, data, qp, vm, zero);
    const Mat Gt = G.transpose();
    const Mat Qs = Gt * M * G, Cs = Gt * (CG + M * dG), Bs = Gt * B, Yk = Gt * Y;
    const Vec Ds = Gt * g;
    Vec y(outputs());
    int o = 0;
    auto put = [&](const Mat &m) {
      for (int j = 0; j < m.cols(); ++j)
        for (int i = 0; i < m.rows(); ++i) y[o++] = m(i, j);
    };
    put(G);
    put(Qs);
    put(Cs);
    put(Ds);
    put(Bs);
    put(Yk);
    return y;
  }
};

// CodeGenBase specialization: the step as a taped function.
struct StepCodeGen : public pin::CodeGenBase<double> {
  typedef pin::CodeGenBase<double> Base;
  const Info &info;
  int n, nz;
  StepCodeGen(const pin::Model &model, const Info &inf, int inputs, int outputs, const std::string &lib)
      : Base(model, inputs, outputs, "mm_step", lib), info(inf) {
    n = int(info.q_names.size());
    nz = n - 3;
    build_jacobian = false;
  }
  void buildMap() override {
    CppAD::Independent(ad_X);
    Step<ADScalar> step(ad_model, info);
    ad_Y = step(ad_X);
    ad_fun.Dependent(ad_X, ad_Y);
    ad_fun.optimize("no_compare_op");
  }
  // gcc -O3 -march=native on the generated C (CodeGenBase::compileLib takes one option only).
  void compile_native() {
    CppAD::cg::GccCompiler<double> compiler("/usr/bin/gcc");
    std::vector<std::string> flags = compiler.getCompileFlags();
    flags[0] = "-O3";
    flags.push_back("-march=native");
    compiler.setCompileFlags(flags);
    dynamicLibManager_ptr->createDynamicLibrary(compiler, false);
  }
  VectorXs eval(const VectorXs &x) {
    evalFunction(x);
    return y;
  }
};

int main(int argc, char **argv) {
  std::string info_path, dir = ".";
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--dir" && i + 1 < argc)
      dir = argv[++i];
    else
      info_path = a;
  }
  if (info_path.empty()) {
    std::cerr << "usage: pinocchio_codegen ROBOT.txt [--dir DIR]\n";
    return 2;
  }
  const Info info = read_info(info_path);
  const pin::Model model = build_chain(info);
  const int n = int(info.q_names.size()), nz = n - 3;
  Step<double> interpreted(model, info);
  const int ny = interpreted.outputs();
  VectorXd x(n + 3 * nz);
  for (int i = 0; i < n; ++i) x[i] = 0.1 + 0.07 * i;
  for (int i = 0; i < nz; ++i) {
    x[n + i] = 0.3 - 0.05 * i;
    x[n + nz + i] = 0.2 + 0.03 * i;
    x[n + 2 * nz + i] = -0.1 + 0.02 * i;
  }
  using clk = std::chrono::steady_clock;
  auto t0 = clk::now();
  if (chdir(dir.c_str()) != 0) {
    std::cerr << dir << ": cannot enter\n";
    return 2;
  }
  StepCodeGen cg(model, info, int(x.size()), ny, "mm_step_lib");
  cg.initLib();
  auto t1 = clk::now();
  cg.compile_native();
  auto t2 = clk::now();
  cg.loadLib(false);
  std::printf("pinocchio %d.%d.%d codegen (CppADCodeGen), model %s: N %d NZ %d P %d, %d outputs\n",
              PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION,
              info.urdf.c_str(), n, nz, interpreted.np, ny);
  std::printf("tape and C source: %.1f s; gcc -O3 -march=native: %.1f s\n",
              std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count());
  const VectorXd y_ref = interpreted(x);
  const VectorXd y = cg.eval(x);
  const double err = (y - y_ref).cwiseAbs().maxCoeff() / std::max(1.0, y_ref.cwiseAbs().maxCoeff());
  std::printf("check: generated vs interpreted step, max relative difference %.3e\n", err);
  if (!(err < 1e-9)) {
    std::cerr << "the generated step does not match\n";
    return 1;
  }
  // Time the generated step: 21 batches of about 20 ms.
  auto f = [&] {
    cg.evalFunction(x);
    escape(cg);
  };
  long iters = 1;
  for (;;) {
    auto a = clk::now();
    for (long i = 0; i < iters; ++i) f();
    if (std::chrono::duration<double>(clk::now() - a).count() > 0.02) break;
    iters *= 2;
  }
  std::vector<double> r;
  for (int b = 0; b < 21; ++b) {
    auto a = clk::now();
    for (long i = 0; i < iters; ++i) f();
    r.push_back(std::chrono::duration<double, std::nano>(clk::now() - a).count() / double(iters));
  }
  std::sort(r.begin(), r.end());
  std::printf("\nwhole step, ns per step:\n  %-58s %10.1f %10.1f\n",
              "step_codegen: the generated step_exact_chain", r[r.size() / 2], r.front());
  return 0;
}
