// Speed of one clearance check (docs/performance.md): the figure-8 reference (2152 poses)
// against the paper's ring scene (four rings, six boxes), over the continuous motion, CPU
// time per check against the goal (10 ms); one pose against one ring, and against one box
// (the double-precision box distance far from contact, CGAL's exact one near it).
#include <benchmark/benchmark.h>

#include "coni/geometry/clearance.hpp"
#include "coni/trajectories/spec.hpp"
#include "step_timer.hpp"

namespace {

void BM_ClearanceFigure8(benchmark::State& state) {
  const std::string dir = std::string(CONI_SOURCE_DIR) + "/trajectories/";
  const auto reference = coni::trajectories::author(coni::trajectories::loadSpec(dir + "figure8.yaml", {}), "figure8").reference;
  const coni::geometry::Scene scene = coni::geometry::loadScene(dir + "rings.yaml");
  std::vector<coni::geometry::Pose> poses;
  for (const auto& s : reference.samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
  coni::bench::StepTimer timer(256);
  for (auto _ : state) {
    timer.start();
    benchmark::DoNotOptimize(coni::geometry::checkClearance(scene, poses).min_clearance_m);
    timer.stop(state);
  }
  state.counters["poses"] = static_cast<double>(poses.size());
  timer.report(state, 10e3, 0.0);
}
BENCHMARK(BM_ClearanceFigure8)->Name("Clearance/figure8_rings")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(40);

void BM_RingClearancePose(benchmark::State& state) {
  coni::geometry::RingConfig ring;
  ring.name = "ring";
  const coni::geometry::Pose pose{0.0, {0.0, 0.03, -0.02}, Eigen::Quaterniond::Identity()};
  for (auto _ : state) benchmark::DoNotOptimize(coni::geometry::ringClearance(coni::geometry::BodyConfig{}, pose, ring));
}
BENCHMARK(BM_RingClearancePose)->Name("Clearance/ring_pose")->Unit(benchmark::kMicrosecond);

// A box 0.6 m away and one 0.1 mm away (the double-precision distance), and one 0.1 um away
// (below 1 um: CGAL's exact distance).
void BM_BoxClearancePose(benchmark::State& state, double gap_m) {
  coni::geometry::BoxConfig box;
  box.name = "box";
  box.size_m = {0.5, 0.5, 0.5};
  box.centre_N_m = {0.25 + 0.2039 / 2 + gap_m, 0.03, -0.02};
  const coni::geometry::Pose pose{0.0, {0.0, 0.03, -0.02}, Eigen::Quaterniond::Identity()};
  box.rotation_N_rad = {0.0, 0.0, 0.0};
  for (auto _ : state) benchmark::DoNotOptimize(coni::geometry::boxClearance(coni::geometry::BodyConfig{}, pose, box));
}
BENCHMARK_CAPTURE(BM_BoxClearancePose, far, 0.6)->Name("Clearance/box_pose/far")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BoxClearancePose, near, 1e-4)->Name("Clearance/box_pose/near")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BoxClearancePose, contact, 1e-7)->Name("Clearance/box_pose/contact_exact")->Unit(benchmark::kMicrosecond);

}  // namespace
