#include "toolframe/dataset/hand.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toolframe::dataset {

double RayToHandShapes(const Rigid3& camera_from_hand, const Eigen::Vector3d& ray_in_camera,
                       const std::vector<HandShape>& shapes, double margin_m) {
  const Rigid3 hand_from_camera = camera_from_hand.Inverse();
  const Eigen::Vector3d origin = hand_from_camera.translation;
  const Eigen::Vector3d dir = (hand_from_camera.rotation * ray_in_camera).normalized();
  double nearest = std::numeric_limits<double>::infinity();
  for (const HandShape& shape : shapes) {
    if (shape.kind == HandShape::Kind::kBox) {
      // Slab test against the box grown by the margin, in front of the camera (t >= 0).
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      bool meets = true;
      for (int k = 0; k < 3 && meets; ++k) {
        const double lo = shape.a_m[k] - margin_m, hi = shape.b_m[k] + margin_m;
        if (std::abs(dir[k]) < 1e-12) {
          meets = origin[k] >= lo && origin[k] <= hi;
        } else {
          const double ta = (lo - origin[k]) / dir[k], tb = (hi - origin[k]) / dir[k];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
          meets = t0 <= t1;
        }
      }
      if (meets) nearest = std::min(nearest, t0);
    } else {
      // The distance from the segment's point at s to the ray (t >= 0) is convex in s (the
      // distance to a convex set along a line), so a ternary search finds its minimum.
      auto closest = [&](double sp, double* along) {
        const Eigen::Vector3d q = shape.a_m + (shape.b_m - shape.a_m) * sp - origin;
        *along = std::max(0.0, q.dot(dir));
        return (q - *along * dir).norm();
      };
      double lo = 0.0, hi = 1.0, along = 0.0;
      for (int it = 0; it < 60; ++it) {
        const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
        if (closest(m1, &along) < closest(m2, &along)) {
          hi = m2;
        } else {
          lo = m1;
        }
      }
      const double r = shape.radius_m + margin_m;
      const double d = closest(0.5 * (lo + hi), &along);
      if (d < r) nearest = std::min(nearest, std::max(0.0, along - std::sqrt(r * r - d * d)));
    }
  }
  return nearest;
}

}  // namespace toolframe::dataset
