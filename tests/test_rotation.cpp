#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coni/common/rotation.hpp"

namespace coni {
namespace {

TEST(Rotation, ExpAndLogAreInverseFromTinyAnglesToNearlyPi) {
  for (double angle : {1e-12, 1e-7, 1e-3, 0.5, 2.0, std::numbers::pi - 1e-6}) {
    const Eigen::Vector3d rotation_vector = angle * Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
    const Eigen::Quaterniond q = quaternionFromRotationVector(rotation_vector);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((rotationVectorFromQuaternion(q) - rotation_vector).norm(), 1e-12 * std::max(1.0, angle)) << angle;
    // Against Eigen's AngleAxis, an independent construction.
    const Eigen::Quaterniond reference(Eigen::AngleAxisd(angle, rotation_vector.normalized()));
    EXPECT_LT(rotationAngleBetween(q, reference), 1e-12);
  }
}

TEST(Rotation, AngleBetweenIgnoresTheSignOfTheQuaternion) {
  const Eigen::Quaterniond q = quaternionFromRotationVector({0.3, -0.2, 0.1});
  Eigen::Quaterniond negated = q;
  negated.coeffs() = -q.coeffs();
  EXPECT_LT(rotationAngleBetween(q, negated), 1e-7);  // sqrt of round-off in w near 1
  EXPECT_NEAR(rotationAngleBetween(Eigen::Quaterniond::Identity(), quaternionFromRotationVector({0.0, 0.0, 0.7})), 0.7, 1e-14);
}

TEST(Rotation, HamiltonMatricesReproduceTheProduct) {
  const Eigen::Quaterniond q = quaternionFromRotationVector({0.3, -0.2, 0.9});
  const Eigen::Quaterniond r = quaternionFromRotationVector({-1.1, 0.4, 0.2});
  const Eigen::Vector4d product = toWxyz(q * r);
  EXPECT_LT((quaternionLeftMatrix(toWxyz(q)) * toWxyz(r) - product).norm(), 1e-15);
  EXPECT_LT((quaternionRightMatrix(toWxyz(r)) * toWxyz(q) - product).norm(), 1e-15);
}

TEST(Rotation, YawPitchRollIsZyx) {
  const double yaw = 0.4, pitch = -0.3, roll = 0.2;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  EXPECT_LT((quaternionFromYawPitchRoll(yaw, pitch, roll).toRotationMatrix() - expected).norm(), 1e-15);
  // A vector along x of N, yawed by 90 degrees, points along y of W.
  EXPECT_LT((quaternionFromYawPitchRoll(std::numbers::pi / 2, 0, 0) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(Rotation, SkewIsTheCrossProduct) {
  const Eigen::Vector3d a(1.0, -2.0, 3.0), b(0.5, 0.25, -4.0);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
}

}  // namespace
}  // namespace coni
