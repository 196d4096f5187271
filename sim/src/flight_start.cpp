// Where a flight starts (sim::fly's first stage).
#include <algorithm>
#include <limits>

#include "coni/common/error.hpp"
#include "coni/common/rotation.hpp"
#include "flight_stages.hpp"

namespace coni::sim::detail {

double lowestSkid_m(const ContactConfig& contact, const Eigen::Vector3d& p_N_m, const Eigen::Quaterniond& q_NB) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < contact.skidCount(); ++k) lowest = std::min(lowest, (p_N_m + q_NB * contact.skid_B_m(k)).z());
  return lowest;
}

Eigen::Vector3d resolveStart(SimulatorConfig& config, const mpc::ReferenceWindow& window) {
  if (config.start_from_reference) {
    // A start the user gave would be replaced without a word: refused instead.
    const SimulatorConfig defaults;
    const auto given = [&](const Eigen::Vector3d& value, const Eigen::Vector3d& fallback, const char* field) {
      if (value == fallback) return;
      std::string message = field;  // appended, not '+': GCC 12 warns falsely (-Wrestrict) on the latter
      message += ": given, but start_from_reference is true (the flight starts on the reference's first state): set "
                 "start_from_reference=false to start there, or start_offset_N_m for a start away from the reference";
      throw InputError(message);
    };
    given(config.initial_position_N_m, defaults.initial_position_N_m, "initial_position_N_m");
    given(config.initial_velocity_N_mps, defaults.initial_velocity_N_mps, "initial_velocity_N_mps");
    given(config.initial_rotation_N_rad, defaults.initial_rotation_N_rad, "initial_rotation_N_rad");
    // A lap is flown from speed, not from rest: the reference's first state.
    const mpc::StageReference start = window.at(0.0, false);
    config.initial_position_N_m = start.p_N_m;
    config.initial_velocity_N_mps = start.v_N_mps;
    config.initial_rotation_N_rad = rotationVectorFromQuaternion(start.q_NB);
  }
  config.initial_position_N_m += config.start_offset_N_m;
  const Eigen::Vector3d start_N_m = config.initial_position_N_m;
  // A start with a skid below the deck plane is inside the vehicle: refused, not flown into a
  // ground strike at t = 0.
  if (const double z = lowestSkid_m(config.contact, start_N_m, quaternionFromRotationVector(config.initial_rotation_N_rad));
      z < -1e-9) {
    std::string message = "start_N_m: [" + formatNumber(start_N_m.x()) + ", " + formatNumber(start_N_m.y()) + ", ";
    message += formatNumber(start_N_m.z()) + "] puts a skid " + formatNumber(-z) +
               " m below the deck plane (z = 0 in N): start at or above it";
    throw InputError(message);
  }
  return start_N_m;
}

}  // namespace coni::sim::detail
