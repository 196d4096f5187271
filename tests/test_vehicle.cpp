// The vehicle description (vehicles/): the one source of a quadrotor's physical facts, flown
// by the simulator and modelled by the controller; and the figures measured on a flight, one
// definition each whatever the controller preset (sim::FlightMetrics).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>

#include "coni/common/physics.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/sim/quadrotor.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace coni {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(Vehicle, EveryShippedFactHasASourceAndIsValid) {
  for (const std::string& name : vehicles::shippedVehicleNames()) {
    const vehicles::VehicleDescription vehicle = vehicles::loadVehicle(name);
    EXPECT_EQ(vehicle.name, name);
    EXPECT_NO_THROW(validateConfig(vehicle));
    EXPECT_TRUE(vehicle.sources.missing().empty()) << name << ": no source for " << vehicle.sources.missing().front();
  }
  // The check can fail: a description without sources names every fact.
  EXPECT_EQ(vehicles::VehicleSources{}.missing().size(), 10u);
}

TEST(Vehicle, ThePaperVehicleIsTheBuiltInDefault) {
  vehicles::VehicleDescription defaults;
  defaults.sources = vehicles::loadVehicle("paper").sources;  // the defaults carry no source texts
  EXPECT_EQ(configAsYaml(vehicles::loadVehicle("paper")), configAsYaml(defaults));
  // The paper's numbers (its Real-World Experiment): 591.8 g, thrust-to-weight 2.03, and a
  // thrust bound no higher than the rotors give.
  EXPECT_EQ(defaults.mass_kg, 0.5918);
  EXPECT_EQ(defaults.thrust_to_weight, 2.03);
  EXPECT_LE(defaults.limits.thrust_max_mps2, defaults.thrust_to_weight * kGravity_mps2);
}

TEST(Vehicle, AThrustBoundTheRotorsCannotGiveIsRefused) {
  vehicles::VehicleDescription vehicle;
  vehicle.limits.thrust_max_mps2 = 20.0;  // 2.03 g is 19.91
  EXPECT_NE(errorOf([&] { validateConfig(vehicle); })
                .find("limits.thrust_max_mps2: must be at most thrust_to_weight g = 19.9143 (what the rotors give), got 20"),
            std::string::npos);
  vehicle.limits.thrust_max_mps2 = 19.9;
  vehicle.hover_throttle = 1.2;
  EXPECT_NE(errorOf([&] { validateConfig(vehicle); }).find("hover_throttle: must be in (0, 1), got 1.2"), std::string::npos);
}

TEST(Vehicle, AFileIsReadStrictlyAndNamedInItsErrors) {
  const std::string path = ::testing::TempDir() + "coni_vehicle_test.yaml";
  {
    std::ofstream out(path);
    out << "name: heavy\nmass_kg: 1.2\nrotor_count: 6\n";
  }
  const std::string error = errorOf([&] { vehicles::loadVehicle(path); });
  EXPECT_NE(error.find("coni_vehicle_test.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("rotor_count"), std::string::npos) << error;
  {
    std::ofstream out(path);
    out << "name: heavy\nmass_kg: 1.2\n";
  }
  EXPECT_EQ(vehicles::loadVehicle(path).mass_kg, 1.2);
  std::remove(path.c_str());
  EXPECT_NE(errorOf([] { vehicles::loadVehicle("zeppelin"); }).find("unknown vehicle 'zeppelin' (shipped: paper, realistic"),
            std::string::npos);
}

TEST(Vehicle, EachProfileNamesTheVehicleItFlies) {
  EXPECT_EQ(sim::loadSimulatorConfig("paper", "", {}).vehicle.name, "paper");
  EXPECT_EQ(sim::loadSimulatorConfig("ideal", "", {}).vehicle.name, "paper");
  const sim::SimulatorConfig realistic = sim::loadSimulatorConfig("realistic", "", {});
  EXPECT_EQ(realistic.vehicle.name, "realistic");
  EXPECT_EQ(realistic.vehicle.drag.rotor_drag_B_per_s, Eigen::Vector3d(0.544, 0.386, 0.0));
  EXPECT_TRUE(realistic.mismatch.enabled());  // the truth against the description, apart from it
  // The vehicle key over a profile, as --vehicle gives it.
  EXPECT_EQ(sim::loadSimulatorConfig("paper", "", {{"vehicle", "realistic"}}).vehicle.name, "realistic");
  EXPECT_FALSE(sim::loadSimulatorConfig("realistic", "", {{"vehicle", "paper"}}).vehicle.drag.any());
}

TEST(Vehicle, TheControllerModelsTheVehicleItFliesUnlessToldOtherwise) {
  const vehicles::VehicleDescription paper = vehicles::loadVehicle("paper"), realistic = vehicles::loadVehicle("realistic");
  const onboard::OnboardConfig defaults = onboard::controllerPreset("default");
  EXPECT_EQ(onboard::modelledVehicle(defaults, realistic).name, "realistic");
  EXPECT_EQ(onboard::modelledRotorDrag_B_per_s(defaults, realistic), realistic.drag.rotor_drag_B_per_s);
  EXPECT_EQ(onboard::modelledRotorDrag_B_per_s(defaults, paper), Eigen::Vector3d::Zero());  // a drag-free vehicle: none
  // The baseline is the paper's formulation: no drag term whatever the vehicle.
  EXPECT_EQ(onboard::modelledRotorDrag_B_per_s(onboard::controllerPreset("baseline"), realistic), Eigen::Vector3d::Zero());
  // The MPC's bounds are the vehicle's limits.
  vehicles::VehicleDescription tight = paper;
  tight.limits = {3.0, 15.0, 2.0, 1.0};
  const mpc::ControllerConfig mpc = onboard::mpcOnVehicle(defaults, tight);
  EXPECT_EQ(mpc.lowerBound(), mpc::InputVector(3.0, -2.0, -2.0, -1.0));
  EXPECT_EQ(mpc.upperBound(), mpc::InputVector(15.0, 2.0, 2.0, 1.0));
  // A deliberate model error is a setting: the paper's vehicle modelled while flying the realistic one.
  onboard::OnboardConfig wrong = defaults;
  wrong.model.vehicle = "paper";
  EXPECT_EQ(onboard::modelledVehicle(wrong, realistic).name, "paper");
  wrong.model.vehicle = "zeppelin";
  EXPECT_NE(errorOf([&] { validateConfig(wrong); }).find("model.vehicle: unknown vehicle 'zeppelin'"), std::string::npos);
}

TEST(Vehicle, TheLoggedThrustIsTheTrueForceOverTheTrueMass) {
  // A vehicle 3 % heavier with rotors 5 % weaker than its description, level, commanded to
  // hover: it sinks. The logged thrust must be what accelerates it, a_z = T - g.
  sim::MismatchConfig mismatch;
  mismatch.mass_error = 0.03;
  mismatch.thrust_coefficient_error = -0.05;
  sim::QuadrotorEffects effects;
  effects.mismatch = mismatch;
  for (const char* mode : {"ideal", "rate-loop"}) {
    sim::QuadrotorConfig config;
    config.mode = mode;
    sim::QuadrotorState start;
    start.position_W_m.z() = 100.0;
    start.thrust_mps2 = kGravity_mps2;
    sim::Quadrotor quadrotor(config, vehicles::VehicleDescription{}, start, effects);
    mpc::Command hover;
    const double h = 0.001;
    for (int k = 0; k < 1000; ++k) quadrotor.step(hover, h);  // the rotors settle (lag 30 ms)
    const double v0 = quadrotor.state().velocity_W_mps.z();
    quadrotor.step(hover, h);
    const double accel = (quadrotor.state().velocity_W_mps.z() - v0) / h;
    EXPECT_NEAR(quadrotor.state().thrust_mps2 - kGravity_mps2, accel, 1e-6) << mode;
    EXPECT_NEAR(quadrotor.state().thrust_mps2, kGravity_mps2 * 0.95 / 1.03, 1e-6) << mode;
  }
}

sim::FlightResult flightOf(const std::string& preset, const std::string& profile) {
  sim::SimulatorConfig config = sim::loadSimulatorConfig(profile, "", {{"motion.type", "circle"}});
  sim::FlightOptions options;
  options.duration_s = 3.0;
  return sim::fly(config, onboard::controllerPreset(preset), mpc::FixedPointWindow({-1.0, 0.0, 1.0}), options);
}

TEST(FlightMetrics, EIsTheNewestMeasurementsErrorForEveryPreset) {
  for (const char* profile : {"paper", "realistic"})
    for (const char* preset : {"default", "baseline"}) {
      const sim::FlightResult r = flightOf(preset, profile);
      double sum = 0.0, sum_x0 = 0.0;
      int counted = 0;
      for (const sim::FlightLogRow& row : r.log) {
        // e: the measurement delivered against the reference now; e_x0: the MPC's own x0.
        EXPECT_NEAR(row.error_m, (row.measured_p_N_m - row.reference.p_N_m).norm(), 1e-12);
        EXPECT_NEAR(row.true_error_m, (row.truth.p_N_m - row.reference.p_N_m).norm(), 1e-12);
        if (std::string(preset) == "baseline") {  // it flies on that measurement
          EXPECT_EQ(row.error_m, row.x0_error_m);
        }
        sum += row.error_m;
        sum_x0 += row.x0_error_m;
        ++counted;
      }
      ASSERT_EQ(counted, r.metrics.steps);
      ASSERT_EQ(r.metrics.estimate_steps, r.metrics.steps);  // a measurement from t = 0 in both profiles
      EXPECT_NEAR(r.metrics.mean_error_m, sum / counted, 1e-12) << profile << " " << preset;
      EXPECT_NEAR(r.metrics.mean_x0_error_m, sum_x0 / counted, 1e-12) << profile << " " << preset;
    }
}

TEST(FlightMetrics, TheOnboardCostIsTheInputsAndTheStepAndTheStepHoldsTheSolve) {
  const sim::FlightResult r = flightOf("default", "realistic");
  for (const sim::FlightLogRow& row : r.log) {
    EXPECT_GE(row.input_time_us, 0.0);
    // The MPC's solve is timed inside the step, which is timed around it; its two phases make it.
    EXPECT_GE(row.step_time_us + 1e-9, row.info.time_us);
    EXPECT_NEAR(row.info.preparation_time_us + row.info.feedback_time_us, row.info.time_us, 1e-9 * row.info.time_us);
  }
  // Each phase is at most the solve at every step, so its median, p99 and max are at most the solve's.
  for (const sim::Spread* phase : {&r.metrics.solver_preparation_us, &r.metrics.solver_feedback_us}) {
    EXPECT_GT(phase->median, 0.0);
    EXPECT_LE(phase->median, r.metrics.solver_time_median_us);
    EXPECT_LE(phase->p99, r.metrics.solver_time_p99_us);
    EXPECT_LE(phase->max, r.metrics.solver_time_max_us);
  }
  const sim::OnboardCost& c = r.metrics.cost;
  EXPECT_GT(c.input_us.median, 0.0);  // the estimator takes IMU samples every period
  EXPECT_GE(c.step_us.median, r.metrics.solver_time_median_us);
  EXPECT_GE(c.period_us.max, c.step_us.max);
  EXPECT_GE(c.period_us.median, c.step_us.median);
  // The baseline hands its inputs to no estimator: its input handling is next to nothing.
  EXPECT_LT(flightOf("baseline", "realistic").metrics.cost.input_us.median, c.input_us.median);
}

TEST(FlightMetrics, TheLibrarysDefaultControllerIsTheCommandLinesDefaultPreset) {
  EXPECT_EQ(configAsYaml(onboard::OnboardConfig{}), configAsYaml(onboard::controllerPreset(onboard::kDefaultControllerPreset)));
}

}  // namespace
}  // namespace coni
