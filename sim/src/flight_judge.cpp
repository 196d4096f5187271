// How a flight ends (sim::fly's judge): diverged, a collision, a touchdown on or off the pad,
// or its duration flown; and a flight whose steps mostly fell back.
#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"
#include "flight_stages.hpp"

namespace coni::sim::detail {
namespace {

// Far beyond any start (initial_position_N_m is within +-100 m on each axis): a state this far
// out has diverged, and the flight stops before the integration overflows to inf or NaN.
constexpr double kSimulationRange_m = 1000.0;

}  // namespace

FlightJudge::FlightJudge(const FlightOptions& options, const ContactConfig& contact, FlightMetrics& metrics)
    : options_(options), contact_(contact), scene_(options.scene), metrics_(metrics) {
  metrics_.ends_on_pad = options.stop_at_touchdown;
}

void FlightJudge::decide(FlightOutcome outcome, double t_s, std::string object, std::string reason) {
  metrics_.outcome = {outcome, t_s, std::move(object), std::move(reason)};
  decided_ = true;
}

bool FlightJudge::keepFlying(double t, const mpc::RelativeState& truth, double true_error) {
  if (initial_true_error_m_ < 0.0) initial_true_error_m_ = true_error;
  char text[200];
  if (!truth.toVector().allFinite() || truth.p_N_m.norm() > kSimulationRange_m) {
    decide(FlightOutcome::kDiverged, t, "",
           "the relative state left the simulation's range (|p| > " + formatNumber(kSimulationRange_m) + " m or not finite)");
    return false;
  }
  if (true_error > initial_true_error_m_ + options_.divergence_error_m) {
    std::snprintf(text, sizeof text, "true error %.3f m beyond the start's %.3f m + %.3g m", true_error, initial_true_error_m_,
                  options_.divergence_error_m);
    decide(FlightOutcome::kDiverged, t, "", text);
    return false;
  }
  const geometry::SceneContact::Touch touch = scene_.touched(truth.p_N_m, truth.q_NB);
  if (touch.object) {
    std::snprintf(text, sizeof text, "the body touched '%s' at t = %.2f s", touch.object->c_str(), t);
    decide(FlightOutcome::kCollision, t, *touch.object, text);
    return false;
  }
  if (!touch.on_landing_target && lowestSkid_m(contact_, truth.p_N_m, truth.q_NB) > 0.0) return true;
  // Touchdown is contact: a skid on the deck plane, or the body on the landing target.
  const geometry::SceneContact::Box* landing = scene_.landingTarget();
  Eigen::Vector2d offset = truth.p_N_m.head<2>();
  bool on_pad = offset.norm() <= options_.pad_radius_m;
  if (landing) {
    const Eigen::Vector3d local = landing->R_N.transpose() * (truth.p_N_m - landing->centre_N_m);
    on_pad = std::abs(local.x()) <= landing->half_m.x() && std::abs(local.y()) <= landing->half_m.y();
    offset = (truth.p_N_m - landing->centre_N_m).head<2>();
  }
  metrics_.touchdown = {true, t, offset.norm(), truth.v_N_mps.norm(), on_pad};
  const std::string pad = landing ? landing->name : "pad";
  if (!options_.stop_at_touchdown || !on_pad) {
    std::snprintf(text, sizeof text, "touched the deck %.3f m from the pad centre at %.2f m/s%s", offset.norm(),
                  truth.v_N_mps.norm(), options_.stop_at_touchdown ? ", off the pad" : " during a flight that does not land");
    decide(FlightOutcome::kGroundStrike, t, "deck", text);
  } else if (truth.v_N_mps.norm() > options_.touchdown_max_speed_mps) {
    std::snprintf(text, sizeof text, "touched down at %.2f m/s, beyond %.2f m/s", truth.v_N_mps.norm(),
                  options_.touchdown_max_speed_mps);
    decide(FlightOutcome::kHardLanding, t, pad, text);
  } else {
    std::snprintf(text, sizeof text, "touched down %.3f m from the pad centre at %.2f m/s", offset.norm(), truth.v_N_mps.norm());
    decide(FlightOutcome::kLanded, t, pad, text);
  }
  return false;
}

void FlightJudge::finish(double end_t, const mpc::RelativeState& truth) {
  FlightMetrics& m = metrics_;
  if (options_.stop_at_touchdown && !m.touchdown.reached)  // where it was when the flight ended
    m.touchdown = {false, decided_ ? m.outcome.time_s : end_t, truth.p_N_m.head<2>().norm(), truth.v_N_mps.norm(), false};
  if (!decided_) {
    if (options_.stop_at_touchdown) decide(FlightOutcome::kNoTouchdown, end_t, "", "no touchdown in the flight's duration");
    else decide(FlightOutcome::kCompleted, end_t, "", "flew its duration");
  }
  if (m.steps > 0 && m.fallbacks > options_.fallback_failure_fraction * m.steps && m.outcome.outcome != FlightOutcome::kDiverged) {
    char text[200];
    std::snprintf(text, sizeof text, "%d of %d steps fell back (more than %.0f %%)", m.fallbacks, m.steps,
                  100.0 * options_.fallback_failure_fraction);
    decide(FlightOutcome::kDiverged, end_t, "", text);
  }
}

}  // namespace coni::sim::detail
