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
  double min_clearance_m = 0.0;
  double time_s = 0.0;
};

struct Contact {
  std::string object;
  double time_s = 0.0;
  double clearance_m = 0.0;  // <= 0
};

struct ClearanceReport {
  std::vector<RingReport> rings;
  std::vector<BoxReport> boxes;
  std::vector<Contact> contacts;  // each object whose clearance reaches zero, at its deepest
  double min_clearance_m = 0.0;
  std::string closest_object;
  double closest_time_s = 0.0;
};

struct ClearanceOptions {
  double tolerance_m = 1e-3;  // the continuous minimum is found to within this (1 mm)
};

// Throws InputError for a pose that is not finite, not a unit quaternion, or farther than
// 1e5 m from the target.
ClearanceReport checkClearance(const Scene& scene, const std::vector<Pose>& poses, const ClearanceOptions& options = {});

// One pose: the body's clearance to a ring's tube (negative inside it), and to a box (0 when
// touching or inside): in double precision where the boxes are proven at least 1 um apart,
// else CGAL's exact distance. exactBoxClearance is always CGAL's (the reference the fast path
// is tested against). Both throw InputError for a box reaching beyond 1e6 m.
double ringClearance(const BodyConfig& body, const Pose& pose, const RingConfig& ring);
double boxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box);
double exactBoxClearance(const BodyConfig& body, const Pose& pose, const BoxConfig& box);

}  // namespace coni::geometry
