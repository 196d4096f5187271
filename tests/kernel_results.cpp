// coni_kernel_results: the controller's kernels on fixed seeded inputs, written exactly, so
// that two builds (x86-64's baseline variant and an aarch64 cross build under qemu) can be
// compared (scripts/cross-test, docs/testing.md).
//
//   coni_kernel_results [--isa baseline|avx2+fma] OUT     writes the results to OUT
//   coni_kernel_results --compare A B [--tolerance T]     exit 1 if A and B differ beyond T
//
// Each line of OUT is a name and the values of one quantity as C99 hex floats (exact): RK4
// steps with their sensitivities, QP builds and Riccati active-set solves, controller steps
// (rti, sqp) and onboard controller steps with the estimator on, in a loop closed over the
// relative model. The comparison is per line: max |a - b| over the line's largest magnitude,
// so entries near zero are held to the round-off of the quantity they belong to.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/rotation.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/mpc/kernel_isa.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace coni {
namespace {

class Results {
 public:
  template <class Matrix>
  void add(const std::string& name, const Matrix& m) {
    text_ += name;
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) number(m(i, j));
    text_ += '\n';
  }
  void add(const std::string& name, std::initializer_list<double> values) {
    text_ += name;
    for (double v : values) number(v);
    text_ += '\n';
  }
  const std::string& text() const { return text_; }

 private:
  void number(double v) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, " %a", v);
    text_ += buffer;
  }
  std::string text_;
};

std::string indexed(const char* what, int a, int b = -1) {
  return std::string(what) + "[" + std::to_string(a) + (b >= 0 ? "," + std::to_string(b) : "") + "]";
}

// Three seeded normal draws in a fixed order (a constructor's arguments have none).
Eigen::Vector3d draw3(std::mt19937_64& engine, double sigma) {
  std::normal_distribution<double> noise(0.0, sigma);
  const double x = noise(engine), y = noise(engine), z = noise(engine);
  return {x, y, z};
}

// Three seeded uniform draws in (-scale, scale), in a fixed order.
Eigen::Vector3d uniform3(std::mt19937_64& engine, double scale) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  const double x = uniform(engine), y = uniform(engine), z = uniform(engine);
  return {x, y, z};
}

// RK4 with its exact sensitivities, one and three substeps, on random flight-like points (as
// tests/support/random_problem.hpp draws them, whose draws sit in a constructor's arguments:
// GCC evaluates those in another order on aarch64 than on x86-64, so its points differ there).
void rk4Steps(Results& out) {
  std::mt19937_64 engine(101);
  for (int trial = 0; trial < 20; ++trial) {
    mpc::RelativeState state;
    state.p_N_m = uniform3(engine, 3.0);
    state.v_N_mps = uniform3(engine, 2.0);
    state.q_NB = quaternionFromRotationVector(uniform3(engine, 2.0));
    const Eigen::Vector3d rate = uniform3(engine, 2.0);
    const mpc::InputVector u(9.81 + 5.0 * uniform3(engine, 1.0).x(), rate.x(), rate.y(), rate.z());
    mpc::FrameMotion frame;
    frame.specific_force_N_mps2 = Eigen::Vector3d(0, 0, 9.81) + uniform3(engine, 2.0);
    frame.rate_N_radps = uniform3(engine, 1.5);
    frame.angular_accel_N_radps2 = uniform3(engine, 1.0);
    if (trial % 2 == 1) {  // half with the rotor drag the onboard controller adds
      const Eigen::Quaterniond drag_attitude = quaternionFromRotationVector(uniform3(engine, 1.0));
      const Eigen::Vector3d k_B = uniform3(engine, 0.5) + Eigen::Vector3d::Constant(0.5);
      frame.drag_N_per_s = mpc::rotorDragInN(drag_attitude, k_B);
    }
    for (int substeps : {1, 3}) {
      mpc::StateJacobian A;
      mpc::InputJacobian B;
      const mpc::StateVector next = mpc::discreteStep(state.toVector(), u, frame, 0.1, substeps, &A, &B);
      out.add(indexed("rk4.x", trial, substeps), next);
      out.add(indexed("rk4.A", trial, substeps), A);
      out.add(indexed("rk4.B", trial, substeps), B);
    }
  }
}

// The QP of one SQP iteration at a perturbed trajectory, with tight bounds so that many are
// active, and its Riccati active-set solution.
void riccatiSolves(Results& out) {
  mpc::ControllerConfig config;
  config.rate_max_xy_radps = 0.6;
  config.thrust_max_mps2 = 11.0;
  config.substeps = 2;
  config.weights.terminal_scale = 3.0;
  config.vz_bound = {true, 0.05, 3000.0};
  mpc::OptimalControlProblem ocp(config);
  mpc::FrameMotion frame;
  frame.rate_N_radps = {0.05, -0.1, 0.7};
  frame.angular_accel_N_radps2 = {0.0, 0.02, 0.1};
  frame.specific_force_N_mps2 = {0.2, 0.5, 9.81};
  ocp.setFrame(frame);
  const int N = ocp.horizon();
  std::mt19937_64 engine(102);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int trial = 0; trial < 8; ++trial) {
    mpc::Plan plan;
    plan.resize(N);
    mpc::RelativeState start;
    start.p_N_m = {-1.0, 0.5, 2.0};
    start.q_NB = quaternionFromRotationVector({0.1, -0.2, 0.3});
    plan.x[0] = start.toVector();
    for (int k = 0; k < N; ++k) {
      const double thrust = 9.81 + 2.0 * noise(engine);
      const Eigen::Vector3d rate = draw3(engine, 0.5);
      plan.u[k] = mpc::InputVector(thrust, rate.x(), rate.y(), rate.z()).cwiseMax(config.lowerBound()).cwiseMin(config.upperBound());
      plan.x[k + 1] = mpc::discreteStep(plan.x[k], plan.u[k], ocp.frame(k), config.step_s, 1);
      for (int i = 0; i < mpc::kStateSize; ++i) plan.x[k + 1](i) += 0.01 * noise(engine);
    }
    std::vector<mpc::StageReference> references(N + 1);
    for (mpc::StageReference& r : references) {
      r.p_N_m = Eigen::Vector3d(1.5, -1.0, 1.0) + draw3(engine, 0.3);
      r.q_NB = quaternionFromRotationVector(draw3(engine, 1.0).cwiseProduct(Eigen::Vector3d(0.3, 0.3, 2.0)));
    }
    mpc::StateVector x0 = plan.x[0];
    for (int i = 0; i < mpc::kStateSize; ++i) x0(i) += 0.05 * noise(engine);

    mpc::QpProblem qp;
    ocp.linearise(plan, references, x0, qp);
    mpc::RiccatiQpSolver solver;
    mpc::QpSolution solution;
    solution.resize(N);
    const mpc::QpInfo info = solver.solve(qp, solution, mpc::QpSettings{.max_iterations = 500});
    out.add(indexed("qp.info", trial), {static_cast<double>(info.status), static_cast<double>(info.iterations)});
    for (int k = 0; k <= N; ++k) {
      const mpc::QpStage& s = qp.stages[k];
      out.add(indexed("qp.Q", trial, k), s.Q);
      out.add(indexed("qp.q", trial, k), s.q);
      out.add(indexed("riccati.dx", trial, k), solution.dx[k]);
      out.add(indexed("riccati.costate", trial, k), solution.costate[k]);
      if (k == N) break;
      out.add(indexed("qp.A", trial, k), s.A);
      out.add(indexed("qp.B", trial, k), s.B);
      out.add(indexed("qp.d", trial, k), s.d);
      out.add(indexed("riccati.du", trial, k), solution.du[k]);
      const mpc::BoundSet& active = solution.active[k];
      out.add(indexed("riccati.active", trial, k), {double(active[0]), double(active[1]), double(active[2]), double(active[3])});
    }
  }
}

// The relative model as the plant: the state after `dt_s` under the command, the frame as the
// horizon assumes it.
mpc::RelativeState plant(const mpc::RelativeState& state, const mpc::Command& command, const mpc::FrameMotion& frame,
                         double dt_s) {
  return mpc::RelativeState::fromVector(mpc::discreteStep(state.toVector(), command.toVector(), frame, dt_s, 1));
}

mpc::FrameMotion deckMotion(double t_s) {
  mpc::FrameMotion frame;
  frame.rate_N_radps = {0.2 * std::sin(1.3 * t_s), 0.1 * std::cos(0.9 * t_s), 0.6};
  frame.angular_accel_N_radps2 = {0.26 * std::cos(1.3 * t_s), -0.09 * std::sin(0.9 * t_s), 0.0};
  frame.specific_force_N_mps2 = {0.3 * std::sin(t_s), 0.6, 9.81};
  return frame;
}

// The controller flown from far off the fixed point, so that bounds are active: every step's
// command, plan and cost.
void controllerSteps(Results& out) {
  for (const char* solver : {"rti", "sqp"}) {
    mpc::ControllerConfig config;
    config.solver = solver;
    mpc::Controller controller(config);
    const mpc::FixedPointWindow window({-1.0, 0.0, 2.0});
    std::vector<mpc::StageReference> references(controller.horizon() + 1);
    mpc::RelativeState state;
    state.p_N_m = {0.5, -1.2, 2.8};
    state.v_N_mps = {0.4, 0.3, -0.2};
    state.q_NB = quaternionFromRotationVector({0.2, -0.1, 0.5});
    for (int step = 0; step < 40; ++step) {
      const double t_s = 0.01 * step;
      window.fill(t_s, config.step_s, false, references);
      mpc::SolveInfo info;
      const mpc::Command command = controller.step(t_s, state, deckMotion(t_s), references, info);
      const std::string name = std::string("controller.") + solver;
      out.add(indexed((name + ".command").c_str(), step), command.toVector());
      out.add(indexed((name + ".info").c_str(), step),
              {static_cast<double>(info.status), static_cast<double>(info.sqp_iterations),
               static_cast<double>(info.qp_iterations), info.cost, info.step_norm, info.gap_norm});
      out.add(indexed((name + ".plan_x_end").c_str(), step), controller.plan().x.back());
      state = plant(state, command, deckMotion(t_s), 0.01);
    }
  }
}

// The relative-state estimator with the default preset's filter, fed open loop: IMU samples
// at 200 Hz of a turning, accelerating frame, measurements at 100 Hz 20 ms late with noise and
// outliers, commands at 100 Hz; the output each period.
void estimatorSteps(Results& out) {
  const onboard::OnboardConfig config = onboard::controllerPreset("default");
  estimation::RelativeStateEstimator estimator(config.estimator.filter, 0.02);
  std::mt19937_64 engine(104);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.01 * k;
    for (int i = 1; i >= 0; --i) {
      const double ts = t - 0.005 * i;
      mpc::FrameMotion imu;
      imu.specific_force_N_mps2 = {0.4 * std::sin(ts), 0.7 * std::cos(0.7 * ts), 9.81 + 0.2 * std::sin(3 * ts)};
      imu.rate_N_radps = {0.05 * std::sin(2 * ts), 0.03, 0.71 + 0.2 * std::sin(ts)};
      estimator.addImu(ts, imu);
    }
    const double stamp = t - 0.02;
    mpc::RelativeState measured;
    measured.p_N_m = Eigen::Vector3d(-1.0 + 0.3 * std::sin(stamp), 0.2 * std::cos(stamp), 2.0) + draw3(engine, 0.02);
    measured.v_N_mps = Eigen::Vector3d(0.3 * std::cos(stamp), -0.2 * std::sin(stamp), 0.0) + draw3(engine, 0.02);
    measured.q_NB = quaternionFromRotationVector(Eigen::Vector3d(0.1 * std::sin(stamp), 0.0, 0.0) + draw3(engine, 0.01));
    if (k % 37 == 0) measured.p_N_m.x() += 3.0;  // an outlier: the gate's rejection
    estimator.addMeasurement(stamp, measured, true);
    const estimation::EstimatorOutput output = estimator.estimate(t);
    out.add(indexed("estimator.state", k), output.state.toVector());
    out.add(indexed("estimator.bias", k), output.specific_force_bias_N_mps2);
    out.add(indexed("estimator.world_bias", k), output.world_bias_N_mps2);
    out.add(indexed("estimator.covariance", k), output.covariance_diagonal);
    out.add(indexed("estimator.frame", k), output.frame.specific_force_N_mps2);
    out.add(indexed("estimator.counts", k),
            {static_cast<double>(output.status), static_cast<double>(output.counts.measurements_accepted),
             static_cast<double>(output.counts.measurements_rejected), static_cast<double>(output.counts.resets)});
    mpc::Command command;
    command.thrust_mps2 = 9.81 + 0.5 * std::sin(t);
    command.rate_B_radps = {0.1 * std::sin(2 * t), -0.1 * std::cos(t), 0.4};
    estimator.addCommand(t + 0.02, command);
  }
}

// The onboard controller on the paper's loop (baseline preset: the newest measurement, the
// filtered IMU, beta from its frame filter) and the paper vehicle, closed over the relative
// model: IMU samples at 200 Hz with seeded noise, measurements at 50 Hz with noise. Near the
// fixed point on a gentle deck, so that the loop stays off its bounds: a loop that saturates
// turns round-off into different flights, which would compare the flights' chaos, not the code.
void onboardSteps(Results& out) {
  const onboard::OnboardConfig config = onboard::controllerPreset("baseline");
  const vehicles::VehicleDescription vehicle = onboard::modelledVehicle(config, vehicles::loadVehicle("paper"));
  onboard::OnboardController controller(config, vehicle, 0.0);
  const mpc::FixedPointWindow window({-1.0, 0.0, 1.5});
  std::mt19937_64 engine(103);
  auto deck = [](double t_s) {
    mpc::FrameMotion frame;
    frame.rate_N_radps = {0.02 * std::sin(1.3 * t_s), 0.02 * std::cos(0.9 * t_s), 0.3};
    frame.angular_accel_N_radps2 = {0.026 * std::cos(1.3 * t_s), -0.018 * std::sin(0.9 * t_s), 0.0};
    frame.specific_force_N_mps2 = {0.1 * std::sin(t_s), 0.09, kGravity_mps2};
    return frame;
  };
  mpc::RelativeState truth;
  truth.p_N_m = {-0.9, 0.08, 1.42};
  truth.v_N_mps = {0.05, -0.03, 0.02};
  truth.q_NB = quaternionFromRotationVector({0.02, -0.01, 0.05});
  mpc::RelativeState newest = truth;
  for (int step = 0; step < 100; ++step) {
    const double t_s = 0.01 * step;
    for (int i = 1; i >= 0; --i) {  // the IMU at twice the control rate
      const double t_imu = t_s - 0.005 * i;
      mpc::FrameMotion raw = deck(t_imu);
      raw.specific_force_N_mps2 += draw3(engine, 0.05);
      raw.rate_N_radps += draw3(engine, 0.01);
      controller.addImu(t_imu, t_s, raw);
    }
    if (step % 2 == 0) {
      newest = truth;
      newest.p_N_m += draw3(engine, 0.02);
      newest.v_N_mps += draw3(engine, 0.02);
      newest.q_NB = (newest.q_NB * quaternionFromRotationVector(draw3(engine, 0.01))).normalized();
    }
    mpc::FrameMotion filtered = deck(t_s);
    filtered.angular_accel_N_radps2.setZero();  // the paper's filtered IMU carries no beta; the frame filter's does
    onboard::OnboardStepInfo info;
    const mpc::Command command = controller.step(t_s, newest, filtered, window, info);
    out.add(indexed("onboard.command", step), command.toVector());
    out.add(indexed("onboard.frame", step),
            {info.frame.specific_force_N_mps2.x(), info.frame.specific_force_N_mps2.y(), info.frame.specific_force_N_mps2.z(),
             info.frame.rate_N_radps.x(), info.frame.rate_N_radps.y(), info.frame.rate_N_radps.z(),
             info.frame.angular_accel_N_radps2.x(), info.frame.angular_accel_N_radps2.y(),
             info.frame.angular_accel_N_radps2.z(), static_cast<double>(info.solve.status), info.solve.cost});
    truth = plant(truth, command, deck(t_s), 0.01);
  }
}

std::map<std::string, std::vector<double>> readResults(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot be read");
  std::map<std::string, std::vector<double>> results;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string name, word;
    words >> name;
    std::vector<double>& values = results[name];
    while (words >> word) values.push_back(std::strtod(word.c_str(), nullptr));
  }
  return results;
}

// Exit 0 when every line of `b` is in `a` and equal to `tolerance`, else 1, naming the worst.
int compare(const std::string& a_path, const std::string& b_path, double tolerance) {
  const auto a = readResults(a_path), b = readResults(b_path);
  int failures = 0, exact = 0;
  double worst = 0.0;
  std::string worst_name = "-";
  if (a.size() != b.size()) {
    std::printf("coni_kernel_results: %zu quantities in %s, %zu in %s\n", a.size(), a_path.c_str(), b.size(), b_path.c_str());
    ++failures;
  }
  for (const auto& [name, va] : a) {
    const auto found = b.find(name);
    if (found == b.end() || found->second.size() != va.size()) {
      std::printf("coni_kernel_results: %s: missing or of another size in %s\n", name.c_str(), b_path.c_str());
      ++failures;
      continue;
    }
    const std::vector<double>& vb = found->second;
    double scale = 0.0, difference = 0.0;
    for (std::size_t i = 0; i < va.size(); ++i) {
      scale = std::max({scale, std::abs(va[i]), std::abs(vb[i])});
      difference = std::max(difference, std::abs(va[i] - vb[i]));
      if (!std::isfinite(va[i]) || !std::isfinite(vb[i])) difference = INFINITY;  // no NaN is "equal"
    }
    exact += va == vb;
    const double relative = difference == 0.0 ? 0.0 : difference / std::max(scale, 1e-300);
    if (relative > worst) worst = relative, worst_name = name;
    if (relative > tolerance) {
      if (failures < 10) std::printf("coni_kernel_results: %s differs by %.3g relative (tolerance %.3g)\n", name.c_str(), relative, tolerance);
      ++failures;
    }
  }
  std::printf("coni_kernel_results: %zu quantities, %d bit for bit, worst %.3g relative (%s), tolerance %.3g: %s\n",
              a.size(), exact, worst, worst_name.c_str(), tolerance, failures ? "DIFFERENT" : "equal");
  return failures ? 1 : 0;
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const std::string usage =
      "usage: coni_kernel_results [--isa baseline|avx2+fma] OUT | coni_kernel_results --compare A B [--tolerance T]";
  if (args.size() >= 3 && args[0] == "--compare") {
    double tolerance = 1e-12;
    if (args.size() == 5 && args[3] == "--tolerance") {
      char* end = nullptr;
      tolerance = std::strtod(args[4].c_str(), &end);
      if (*end != '\0' || !(tolerance >= 0.0)) throw InputError("--tolerance: expected a number >= 0, got '" + args[4] + "'");
    } else if (args.size() != 3) {
      throw InputError(usage);
    }
    return compare(args[1], args[2], tolerance);
  }
  if (args.size() == 3 && args[0] == "--isa") {
    const mpc::KernelIsa isa = args[1] == "baseline" ? mpc::KernelIsa::kBaseline : mpc::KernelIsa::kAvx2Fma;
    if (args[1] != mpc::kernelIsaName(isa)) throw InputError("--isa: expected baseline or avx2+fma, got '" + args[1] + "'");
    if (!mpc::setKernelIsa(isa)) throw InputError("--isa: " + args[1] + " is not available in this build or on this CPU");
    args.erase(args.begin(), args.begin() + 2);
  }
  if (args.size() != 1 || args[0].starts_with("-")) throw InputError(usage);
  Results results;
  rk4Steps(results);
  riccatiSolves(results);
  controllerSteps(results);
  estimatorSteps(results);
  onboardSteps(results);
  writeFileAtomically(args[0], results.text());
  std::printf("coni_kernel_results: %s kernels, written to %s\n", mpc::kernelIsaName(mpc::kernelIsa()), args[0].c_str());
  return 0;
}

}  // namespace
}  // namespace coni

int main(int argc, char** argv) {
  try {
    return coni::run(argc, argv);
  } catch (const coni::InputError& error) {
    std::fprintf(stderr, "coni_kernel_results: %s\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "coni_kernel_results: internal error: %s\n", error.what());
    return 3;
  }
}
