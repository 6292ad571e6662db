// The 12-taxel curved fingertip of paper 3 (sec. III-A, Fig. 4): taxel positions and normals, the
// readings a contact makes on them, and the 3D contact force (sum of f_i n_i) and contact position
// those readings give. Eigen only (docs/tactile.md).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace toolframe::tactile {

struct Taxel {
  Eigen::Vector3d position_m;  // fingertip frame
  Eigen::Vector3d normal;      // unit, outward
};

// Fingertip frame (paper 3's O_s): y is the pad's outward normal at its centre, x and z span the
// tangential plane, z along the finger toward its tip. The pad: a cylinder of radius 8 mm about
// the z axis, 4 taxels around it at -45, -15, 15, 45 degrees from +y (toward +x) in 3 rings at
// z = -6, 0, 6 mm (paper 3 gives no CAD; these are the Shadow-hand fingertip's proportions).
struct FingertipGeometry {
  double radius_m = 0.008;
  std::vector<Taxel> taxels;
};
FingertipGeometry DefaultFingertip();

// A contact at `point_m` on the surface pressing with `force_n` (the force the object exerts on
// the finger, pointing into it): taxel i reads max(0, -force . n_i) exp(-d_i^2 / (2 spread^2)),
// d_i the distance to the contact (the skin spreads the load over neighbouring taxels).
std::vector<double> FingertipReadings(const FingertipGeometry& geometry,
                                      const Eigen::Vector3d& point_m,
                                      const Eigen::Vector3d& force_n, double spread_m);

struct FingertipFeatures {
  bool contact = false;
  int active = 0;                                    // taxels above the threshold
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // sum of f_i n_i (paper 3, eq. above (1))
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // force / |force|, outward at the contact
  // The readings-weighted mean of the active taxels' positions, moved onto the surface along the
  // cylinder's radius: the contact blob's centroid.
  Eigen::Vector3d contact_m = Eigen::Vector3d::Zero();
};
FingertipFeatures ExtractFingertipFeatures(const FingertipGeometry& geometry,
                                           const std::vector<double>& readings, double threshold);

}  // namespace toolframe::tactile
