#pragma once
// The reference file: a discretised relative trajectory in the target frame N, as written
// by `coni author` and read by `coni check` and the controller. CSV with '#' header lines
// (see docs/reference-format.md), one header row, one row per sample.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coni {

struct ReferenceSample {
  double t_s = 0.0;
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_N_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d a_N_mps2 = Eigen::Vector3d::Zero();
  double thrust_mps2 = 0.0;                                // flatness feed-forward T
  Eigen::Vector3d rate_B_radps = Eigen::Vector3d::Zero();  // flatness feed-forward w
};

struct Reference {
  std::string name;
  double sample_step_s = 0.01;
  bool periodic = false;
  double duration_s = 0.0;     // the period, when periodic (the last sample is then before it)
  std::string spec;            // what it came from, for the record
  double max_speed_mps = 0.0;  // the limits it was authored under (0: none), for `coni check`
  double max_accel_mps2 = 0.0;
  std::vector<ReferenceSample> samples;
};

inline constexpr const char* kReferenceFormat = "coni-reference 1";
inline constexpr const char* kReferenceColumns = "t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,ax,ay,az,T,wx,wy,wz";

std::string formatReference(const Reference& reference);
// Atomically (temporary file, then rename). Throws InputError naming the path.
void writeReference(const std::string& path, const Reference& reference);
// Validates the header, the columns, increasing time, finite values and unit quaternions;
// throws InputError "path:line: what" for the first fault.
Reference readReference(const std::string& path);
Reference parseReference(const std::string& text, const std::string& source);

}  // namespace coni
