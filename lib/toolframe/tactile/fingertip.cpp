#include "toolframe/tactile/fingertip.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace toolframe::tactile {

FingertipGeometry DefaultFingertip() {
  FingertipGeometry g;
  for (double z : {-0.006, 0.0, 0.006})
    for (double deg : {-45.0, -15.0, 15.0, 45.0}) {
      const double a = deg * M_PI / 180.0;
      const Eigen::Vector3d n(std::sin(a), std::cos(a), 0.0);
      g.taxels.push_back({Eigen::Vector3d(g.radius_m * n.x(), g.radius_m * n.y(), z), n});
    }
  return g;
}

std::vector<double> FingertipReadings(const FingertipGeometry& g, const Eigen::Vector3d& point_m,
                                      const Eigen::Vector3d& force_n, double spread_m) {
  if (!(spread_m > 0)) throw std::invalid_argument("FingertipReadings: spread_m must be > 0");
  std::vector<double> out;
  out.reserve(g.taxels.size());
  for (const Taxel& t : g.taxels) {
    const double d2 = (t.position_m - point_m).squaredNorm();
    out.push_back(std::max(0.0, -force_n.dot(t.normal)) *
                  std::exp(-d2 / (2 * spread_m * spread_m)));
  }
  return out;
}

FingertipFeatures ExtractFingertipFeatures(const FingertipGeometry& g,
                                           const std::vector<double>& readings, double threshold) {
  if (readings.size() != g.taxels.size())
    throw std::invalid_argument("ExtractFingertipFeatures: " + std::to_string(readings.size()) +
                                " readings for " + std::to_string(g.taxels.size()) + " taxels");
  FingertipFeatures f;
  double w = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < readings.size(); ++i) {
    if (!std::isfinite(readings[i]))
      throw std::invalid_argument("ExtractFingertipFeatures: reading " + std::to_string(i) +
                                  " is not finite");
    if (readings[i] <= threshold) continue;
    ++f.active;
    f.force += readings[i] * g.taxels[i].normal;
    centroid += readings[i] * g.taxels[i].position_m;
    w += readings[i];
  }
  if (f.active == 0) return f;
  f.contact = true;
  f.normal = f.force.normalized();
  centroid /= w;
  // Onto the cylinder: the centroid lies inside it (a mean of points on it).
  const Eigen::Vector2d radial(centroid.x(), centroid.y());
  const double r = radial.norm();
  f.contact_m = r > 0 ? Eigen::Vector3d(centroid.x() * g.radius_m / r,
                                        centroid.y() * g.radius_m / r, centroid.z())
                      : centroid;
  return f;
}

}  // namespace toolframe::tactile
