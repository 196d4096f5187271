#pragma once
// Clearance of the quadrotor's body, posed along a path, against a scene fixed in N: the
// minimum over the continuous motion between poses (positions interpolated linearly,
// attitudes by slerp), each ring's passes through its opening, and contacts. CGAL does the
// exact work in the implementation (Polytope_distance_d for box against box, exact
// orientation predicates for the ring crossings); this header includes none of it.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coni/geometry/scene.hpp"

namespace coni::geometry {

struct Pose {
  double t_s = 0.0;
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();
};

struct RingPass {
  double time_s = 0.0;        // when the body's centre crosses the ring's plane inside the opening
  double clearance_m = 0.0;   // least clearance to the rim while the body is in the ring's slab
  double offset_m = 0.0;      // distance of the crossing point from the ring's centre
};

struct RingReport {
  std::string name;
  bool required = true;
  std::vector<RingPass> passes;
  double min_clearance_m = 0.0;  // over the whole path
  double time_s = 0.0;
};

struct BoxReport {
  std::string name;
  double min_clearance_m = 0.0;  // over the path judged (a landing's up to its touchdown)
  double time_s = 0.0;
  // What the margin is asked of: min_clearance_m, or on a landing the least clearance before
  // its final approach (infinite when the path starts on it).
  double margin_clearance_m = 0.0;
  double margin_time_s = 0.0;
};

struct Contact {
  std::string object;
  double time_s = 0.0;
  double clearance_m = 0.0;  // <= 0
};

// A path that may land (ClearanceOptions::landing) and whose last pose touches the scene's
// landing target touched down on it: the path is judged up to the touchdown, contact with the
// target there is no failure, and over the final approach (the poses before it within the
// margin of the target) the margin is asked of no object (docs/scene.md).
struct TouchdownReport {
  bool allowed = false;         // the path may land and the scene has a landing target
  bool reached = false;
  std::string object;           // the landing target
  double time_s = 0.0;          // the first pose of the contact that ends the path
  double approach_time_s = 0.0; // the first pose of the final approach
};

struct ClearanceReport {
  std::vector<RingReport> rings;
  std::vector<BoxReport> boxes;
  // Each object whose clearance reaches zero, at its deepest: for the landing target of a
  // landing, before the touchdown.
  std::vector<Contact> contacts;
  TouchdownReport touchdown;
  double min_clearance_m = 0.0;
  std::string closest_object;
  double closest_time_s = 0.0;
};

struct ClearanceOptions {
  double tolerance_m = 1e-3;  // the continuous minimum is found to within this (1 mm)
  // The path may end with a touchdown on the scene's landing target (a reference that is not
  // periodic, a flight that lands); false: any contact with the target is a contact.
  bool landing = false;
};

// Throws InputError for a pose that is not finite, not a unit quaternion, or farther than
// 1e5 m from the target.
ClearanceReport checkClearance(const Scene& scene, const std::vector<Pose>& poses, const ClearanceOptions& options = {});

// The check's failures, one line each: a ring pass or a box below the scene's margin, a
// contact, a required ring never crossed. The touchdown of a landing is none of them.
std::vector<std::string> clearanceFailures(const Scene& scene, const ClearanceReport& report);

// One pose: the body's clearance to a ring's tube (negative inside it), and to a box (0 when
// touching or inside): in double precision where the boxes are proven at least 1 um apart,
// else CGAL's exact distance. exactBoxClearance is always CGAL's (the reference the fast path
// is tested against). Both throw InputError for a box reaching beyond 1e6 m.
double ringClearance(const BodyConfig& body, const Pose& pose, const RingConfig& ring);
double boxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box);
double exactBoxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box);

}  // namespace coni::geometry
