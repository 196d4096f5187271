#include "coni/vehicles/vehicle.hpp"

#include <map>

#include "coni/common/physics.hpp"
#include "vehicle_texts.hpp"  // generated from vehicles/*.yaml by CMake

namespace coni::vehicles {

void RateLoopGains::visit(ConfigVisitor& v) {
  v.field("kp_per_s", kp_per_s, "proportional gain: angular accel per rate error (1/s)", Range::closed(0.0, 200.0));
  v.field("ki_per_s2", ki_per_s2, "integral gain (1/s^2)", Range::closed(0.0, 1000.0));
  v.field("kd", kd, "derivative gain on the measured rate", Range::closed(0.0, 1.0));
  v.field("integral_limit_rad", integral_limit_rad, "anti-windup clamp of the integral, per axis (rad)",
          Range::closed(0.0, 10.0));
}

void VehicleDrag::visit(ConfigVisitor& v) {
  v.field("rotor_drag_B_per_s", rotor_drag_B_per_s,
          "kx, ky, kz: rotor drag a = -R diag(k) R^T v_air (mass-normalised, 1/s); 0: none", Range::closed(0.0, 2.0));
  v.field("body_drag_per_m", body_drag_per_m, "c: body drag a = -c |v_air| v_air (1/m); 0: none", Range::closed(0.0, 1.0));
}

void VehicleLimits::visit(ConfigVisitor& v) {
  v.field("thrust_min_mps2", thrust_min_mps2, "the least mass-normalised thrust the controller commands (m/s^2), below hover",
          Range::openHigh(0.0, kGravity_mps2));
  // Its upper bound is the rotors' (thrust_to_weight g): a rule with another field, in validate().
  v.field("thrust_max_mps2", thrust_max_mps2,
          "the most mass-normalised thrust the controller commands (m/s^2), at most thrust_to_weight g", Range::above(kGravity_mps2));
  v.field("rate_max_xy_radps", rate_max_xy_radps, "|wx|, |wy| the controller commands (rad/s)", Range::openLow(0.0, 50.0));
  v.field("rate_max_z_radps", rate_max_z_radps, "|wz| the controller commands (rad/s)", Range::openLow(0.0, 50.0));
}

void VehicleSources::visit(ConfigVisitor& v) {
  v.field("mass_kg", mass_kg, "");
  v.field("thrust_to_weight", thrust_to_weight, "");
  v.field("hover_throttle", hover_throttle, "");
  v.field("inertia_kgm2", inertia_kgm2, "");
  v.field("arm_length_m", arm_length_m, "");
  v.field("yaw_torque_per_thrust_m", yaw_torque_per_thrust_m, "");
  v.field("motor_time_constant_s", motor_time_constant_s, "");
  v.field("rate_loop", rate_loop, "");
  v.field("drag", drag, "");
  v.field("limits", limits, "");
}

std::vector<std::string> VehicleSources::missing() const {
  // The writer names every key in order; a source is missing when its text is empty.
  struct Collect final : ConfigVisitor {
    std::vector<std::string> missing;
    void field(std::string_view name, std::string& value, std::string_view) override {
      if (value.empty()) missing.emplace_back(name);
    }
    void field(std::string_view, double&, std::string_view) override {}
    void field(std::string_view, int&, std::string_view) override {}
    void field(std::string_view, std::uint64_t&, std::string_view) override {}
    void field(std::string_view, bool&, std::string_view) override {}
    void field(std::string_view, Eigen::Vector3d&, std::string_view) override {}
    void field(std::string_view, std::vector<double>&, std::string_view) override {}
    void field(std::string_view, std::vector<Eigen::Vector3d>&, std::string_view) override {}
    bool enterSection(std::string_view, std::string_view) override { return true; }
    void leaveSection() override {}
    int enterList(std::string_view, std::string_view, int) override { return -1; }
    void enterItem(int) override {}
    void leaveItem() override {}
    void leaveList() override {}
  } collect;
  VehicleSources copy = *this;
  copy.visit(collect);
  return collect.missing;
}

void VehicleDescription::visit(ConfigVisitor& v) {
  v.field("name", name, "what reports call this vehicle");
  v.field("mass_kg", mass_kg, "the vehicle's mass (kg)", Range::closed(0.05, 50.0));
  v.field("thrust_to_weight", thrust_to_weight, "all rotors at full thrust over the weight (above 1 to hover)",
          Range::openLow(1.0, 10.0));
  v.field("hover_throttle", hover_throttle, "the autopilot's normalised thrust (0..1) that holds a hover",
          Range::open(0.0, 1.0));
  v.field("inertia_kgm2", inertia_kgm2, "diagonal of the inertia in B (kg m^2)", Range::closed(1e-6, 10.0));
  v.field("arm_length_m", arm_length_m, "rotor offset from the centre along x and along y (m)", Range::closed(0.01, 2.0));
  v.field("yaw_torque_per_thrust_m", yaw_torque_per_thrust_m, "rotor drag torque per unit rotor thrust (m)",
          Range::openLow(0.0, 0.5));
  v.field("motor_time_constant_s", motor_time_constant_s, "first-order lag of each rotor's thrust (s), at least two 1 ms steps",
          Range::closed(0.002, 1.0));
  v.section("rate_loop", rate_loop, "the autopilot's body-rate PID");
  v.section("drag", drag, "drag of the body moving through the air");
  v.section("limits", limits, "the controller's input bounds on this vehicle");
  v.section("sources", sources, "where each fact comes from");
}

void VehicleDescription::validate() const {
  requireField(!name.empty() && name.find_first_of("\n\r\t") == std::string::npos, "name", "a non-empty one-line name", 0.0);
  // A bound the rotors cannot give would be flown as if it could: refused (its own range, above
  // g, is declared with the field).
  requireField(limits.thrust_max_mps2 <= maxThrust_mps2() + 1e-12, "limits.thrust_max_mps2",
               "at most thrust_to_weight g = " + formatNumber(maxThrust_mps2()) + " (what the rotors give)", limits.thrust_max_mps2);
}

double VehicleDescription::maxThrust_mps2() const { return thrust_to_weight * kGravity_mps2; }
double VehicleDescription::maxRotorThrust_N() const { return thrust_to_weight * mass_kg * kGravity_mps2 / 4.0; }

const std::vector<std::string>& shippedVehicleNames() {
  static const std::vector<std::string> names = {"paper", "realistic"};
  return names;
}

const std::string& shippedVehicleYaml(const std::string& name) {
  static const std::map<std::string, std::string> texts = {{"paper", kVehiclePaper}, {"realistic", kVehicleRealistic}};
  const auto it = texts.find(name);
  if (it == texts.end())
    throw InputError("vehicle: unknown vehicle '" + name + "' (shipped: paper, realistic; or the path of a vehicle YAML)");
  return it->second;
}

bool namesVehicleFile(const std::string& text) {
  const auto ends = [&](const char* suffix) {
    const std::string s = suffix;
    return text.size() >= s.size() && text.compare(text.size() - s.size(), s.size(), s) == 0;
  };
  return text.find('/') != std::string::npos || ends(".yaml") || ends(".yml");
}

VehicleDescription loadVehicle(const std::string& name_or_path) {
  VehicleDescription vehicle;
  if (namesVehicleFile(name_or_path)) {
    loadConfig(name_or_path, {}, vehicle);
  } else {
    loadConfigText(shippedVehicleYaml(name_or_path), "vehicle '" + name_or_path + "'", {}, vehicle);
  }
  return vehicle;
}

}  // namespace coni::vehicles
