// Speed of one clearance check: the figure-8 reference (2152 poses) against the paper's ring
// scene (four rings, six boxes), over the continuous motion.
#include <benchmark/benchmark.h>

#include "coni/geometry/clearance.hpp"
#include "coni/trajectories/spec.hpp"

namespace {

void BM_ClearanceFigure8(benchmark::State& state) {
  const std::string dir = std::string(CONI_SOURCE_DIR) + "/trajectories/";
  const auto reference = coni::trajectories::author(coni::trajectories::loadSpec(dir + "figure8.yaml", {}), "figure8").reference;
  const coni::geometry::Scene scene = coni::geometry::loadScene(dir + "rings.yaml");
  std::vector<coni::geometry::Pose> poses;
  for (const auto& s : reference.samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
  for (auto _ : state) benchmark::DoNotOptimize(coni::geometry::checkClearance(scene, poses).min_clearance_m);
  state.counters["poses"] = static_cast<double>(poses.size());
}
BENCHMARK(BM_ClearanceFigure8)->Unit(benchmark::kMillisecond);

// One pose against one ring, and against one box (CGAL's exact polytope distance).
void BM_RingClearancePose(benchmark::State& state) {
  coni::geometry::RingConfig ring;
  ring.name = "ring";
  const coni::geometry::Pose pose{0.0, {0.0, 0.03, -0.02}, Eigen::Quaterniond::Identity()};
  for (auto _ : state) benchmark::DoNotOptimize(coni::geometry::ringClearance(coni::geometry::BodyConfig{}, pose, ring));
}
BENCHMARK(BM_RingClearancePose)->Unit(benchmark::kMicrosecond);

void BM_BoxClearancePose(benchmark::State& state) {
  coni::geometry::BoxConfig box;
  box.name = "box";
  box.centre_N_m = {1.0, 0.3, 0.1};
  box.rotation_N_rad = {0.1, 0.2, 0.3};
  const coni::geometry::Pose pose{0.0, {0.0, 0.03, -0.02}, Eigen::Quaterniond::Identity()};
  for (auto _ : state) benchmark::DoNotOptimize(coni::geometry::boxClearance(coni::geometry::BodyConfig{}, pose, box));
}
BENCHMARK(BM_BoxClearancePose)->Unit(benchmark::kMicrosecond);

}  // namespace
