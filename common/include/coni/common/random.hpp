#pragma once
// Seeded random streams. Each noise source owns a stream derived from the user's seed and
// a fixed stream id, so that switching one source on or off does not shift another's draws.
#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace coni {

// Stream id -> seed, by SplitMix64 of (master seed, id): well-mixed, reproducible.
std::uint64_t deriveSeed(std::uint64_t master_seed, std::uint64_t stream_id);

class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed) : engine_(seed) {}
  double gaussian(double sigma) { return sigma * normal_(engine_); }
  Eigen::Vector3d gaussian3(double sigma) {
    const double x = gaussian(sigma), y = gaussian(sigma), z = gaussian(sigma);
    return {x, y, z};  // named so that the draw order is fixed: x, y, z
  }
  double uniform(double low, double high) {
    return low + (high - low) * std::uniform_real_distribution<double>(0.0, 1.0)(engine_);
  }

 private:
  std::mt19937_64 engine_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace coni
