// Paper 3's flap tracker (sec. III-B), one testable function per stage: the tool's points (region
// of interest and robot self-filter in the hand frame), normals of the organized cloud, the 2D
// histogram of the normals' x and y components and its clusters, the parts, a robust plane per
// part, the hinge axis from the flap's planes, and the Kalman filter of the flap angle (eqs. 4-6).
// Eigen-only interface: PCL stays inside stages.cpp. docs/flap.md describes every stage.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/dataset/cloud.h"

namespace toolframe::articulation {

// An axis-aligned box in the hand frame, metres.
struct HandBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  bool Contains(const Eigen::Vector3d& p, double padding_m = 0.0) const;
};

struct CropOptions {
  // The region of interest, in the hand frame: where the tool can be.
  HandBox roi{Eigen::Vector3d(-0.10, -0.25, -0.25), Eigen::Vector3d(0.40, 0.25, 0.30)};
  // The robot's own points (self-filter), in the hand frame: boxes, and/or surface samples of a
  // mesh (SampleMeshSurface); a point within `self_padding_m` of either is the robot's.
  std::vector<HandBox> self_boxes;
  std::vector<Eigen::Vector3f> self_mesh_samples;
  double self_padding_m = 0.005;
  // The second arm's finger: a capsule from the contact point to the effector (when the frame gives
  // both; a sphere at the contact when only it), radius metres; 0 = off.
  double finger_radius_m = 0.013;
  // Connected components of the remaining points on the pixel grid (4-neighbours whose depths
  // differ by less than this): components smaller than `min_component_points` are dropped.
  double max_depth_jump_m = 0.01;
  int min_component_points = 150;
  // With a self-filter: the components touching the robot's points (within attach_m in depth),
  // and those within join_m (3D) of a kept one, are the tool; the rest is background
  // (docs/flap.md).
  double attach_m = 0.03;
  double join_m = 0.01;
  // A component with more than this fraction of its points next to (and depth-continuous with)
  // points outside the region continues beyond it: background, dropped.
  double max_leak_fraction = 0.01;
};

// 1 for the tool's points (finite, inside the region, not the robot's, in a large enough
// component), 0 otherwise; one entry per cloud point.
std::vector<std::uint8_t> ToolMask(const dataset::OrganizedCloud& cloud,
                                   const Rigid3& camera_from_hand,
                                   const std::optional<Eigen::Vector3d>& contact_in_camera,
                                   const std::optional<Eigen::Vector3d>& effector_in_camera,
                                   const CropOptions& options);

// Points on the surface of a mesh file (assimp), `spacing_m` apart on average, in the mesh's frame
// scaled by `scale` (0.001 for a mesh in millimetres). Throws InputError naming the file.
std::vector<Eigen::Vector3f> SampleMeshSurface(const std::string& mesh_file, double spacing_m,
                                               double scale = 1.0);

enum class NormalMethod {
  kIntegralAverage3dGradient,   // PCL integral image, AVERAGE_3D_GRADIENT
  kIntegralCovariance,          // PCL integral image, COVARIANCE_MATRIX
  kIntegralAverageDepthChange,  // PCL integral image, AVERAGE_DEPTH_CHANGE
  kKdTree,                      // PCL NormalEstimation on a k-d tree (radius search): the peer
};
// "integral-3d-gradient", "integral-covariance", "integral-depth-change", "kdtree".
std::string NormalMethodName(NormalMethod method);
std::optional<NormalMethod> ParseNormalMethod(const std::string& name);

struct NormalOptions {
  NormalMethod method = NormalMethod::kIntegralAverage3dGradient;  // docs/flap-normals.md
  double smoothing_px = 20.0;             // integral image: the window's size
  double max_depth_change_factor = 0.02;  // integral image: no smoothing across larger jumps
  double kdtree_radius_m = 0.015;         // k-d tree: the neighbourhood's radius
  // Integral image: computed on the bounding rectangle of the mask (plus the window) only.
  bool crop_to_mask = true;
};

// Unit normals (camera frame), oriented toward the camera (n . p < 0); NaN where the method gives
// none or the mask is 0. The k-d tree method uses the masked points only.
std::vector<Eigen::Vector3f> EstimateNormals(const dataset::OrganizedCloud& cloud,
                                             const std::vector<std::uint8_t>& mask,
                                             const NormalOptions& options);

// The 2D histogram of the normals' x and y components over [-1, 1]^2 (paper 3, after [30]).
struct NormalHistogram {
  int bins = 11;
  std::vector<int> counts;  // bins * bins, row = y bin, column = x bin
  int total = 0;
  int BinOf(const Eigen::Vector3f& n) const;  // -1 for a NaN normal
  int at(int bx, int by) const { return counts[static_cast<std::size_t>(by * bins + bx)]; }
};
NormalHistogram BuildNormalHistogram(const std::vector<Eigen::Vector3f>& normals,
                                     const std::vector<std::uint8_t>& mask, int bins = 11);

struct ClusterOptions {
  int min_points = 150;  // a blob with fewer points is not a part
  // Bins with fewer than this fraction of the total are background between blobs.
  double min_bin_fraction = 0.01;
  // Two blobs whose refined mean normals are closer than this are one part.
  double merge_deg = 4.0;
  // A point whose normal is farther than this from its part's mean normal is dropped.
  double max_point_deg = 20.0;
  int refine_iterations = 3;
  int max_parts = 2;  // the largest blobs kept (2: handle and flap)
};

// One part: the back-projected cluster of the histogram.
struct Part {
  std::vector<int> points;                                // cloud indices
  Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();  // unit, camera frame
  std::vector<int> bins;                                  // the histogram bins of its blob
};

// The histogram's blobs (local maxima grown downhill over bins above the floor), the two largest
// back-projected onto the points, refined by reassigning every point to the nearer mean normal
// (dropped beyond max_point_deg), merged when closer than merge_deg. Largest part first; empty
// when no blob reaches min_points.
std::vector<Part> SegmentParts(const std::vector<Eigen::Vector3f>& normals,
                               const std::vector<std::uint8_t>& mask,
                               const NormalHistogram& histogram, const ClusterOptions& options);

// A plane n . x = offset (n unit, camera frame unless said otherwise).
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double rms_m = 0.0;  // of the inliers' distances
  int inliers = 0;
  double normal_sigma_rad = 0.0;  // the normal's standard deviation, from the fit (rms, extent)
};
// Least squares by PCA, reweighted (Tukey, c = 3 x 1.4826 MAD, at least 1 mm) `iterations` times.
// nullopt for fewer than 3 points or a degenerate (collinear) set.
std::optional<Plane> FitPlane(const std::vector<Eigen::Vector3f>& points, int iterations = 4);
std::optional<Plane> FitPlane(const dataset::OrganizedCloud& cloud, const std::vector<int>& points,
                              int iterations = 4);
Plane TransformPlane(const Rigid3& b_from_a, const Plane& plane_in_a);

// The hinge: a line {point + s direction}.
struct HingeAxis {
  bool valid = false;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitY();  // unit
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       // the point nearest `near`
  double spread_deg = 0.0;     // largest angle between the planes used (mod 180)
  double residual_m = 0.0;     // RMS of the flap planes' offsets from the line
  double face_offset_m = 0.0;  // the visible faces' offset from the axis (a plate's half thickness)
  int planes_used = 0;
};
struct AxisOptions {
  double min_spread_deg = 6.0;  // the normals must span at least this to define a line
  int iterations = 5;           // Tukey reweighting of the planes
  // The flap's visible face lies this far (prior sigma) from the axis toward the camera: a plate's
  // half thickness, estimated with the point (the faces are tangent to a cylinder about the
  // hinge). 0: the planes pass through the axis, as in paper 3.
  double face_offset_sigma_m = 0.001;
  // ... estimated only once the planes span this much (below it the offset and the point along
  // the planes' bisector are not separable).
  double offset_min_spread_deg = 60.0;
};
// The line common to the flap's planes at different times (least squares: the direction is the
// normals' least-constrained direction, the point minimises the planes' offsets), the planes
// weighted by their normals' precision and reweighted robustly. `direction_planes` (e.g. the
// handle's, or a plane of handle and flap together) constrain the direction only. `near` picks
// the point on the line.
HingeAxis HingeFromPlanes(const std::vector<Plane>& flap_planes,
                          const std::vector<Plane>& direction_planes, const Eigen::Vector3d& near,
                          const AxisOptions& options);

// The angle between two lines (plane normals, axes: their sign carries no meaning), radians in
// [0, pi/2] (core's AngleBetween of the directions, folded).
double LineAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Rodrigues' formula (paper 3): v rotated by `angle` about the unit axis k.
Eigen::Vector3d RotateAbout(const Eigen::Vector3d& v, const Eigen::Vector3d& k, double angle);
// The signed angle from a to b about k (right-handed), (-pi, pi].
double SignedAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& k);

// Eqs. (4)-(5): predict theta by the angular velocity (eq. 6), correct by the camera's angle.
// With `fixed_gain` > 0 the paper's manually tuned gain w; otherwise a scalar Kalman filter whose
// gain follows from the process and the measurement variances, and an innovation gate.
struct AngleFilterOptions {
  double fixed_gain = 0.0;                // w of eq. (5); 0 = from the variances
  double process_sigma_rad_per_s = 0.15;  // random-walk noise on the predicted angle
  double gate_sigma = 4.0;                // measurements beyond this many sigma are rejected
};
class FlapAngleFilter {
 public:
  explicit FlapAngleFilter(const AngleFilterOptions& options) : options_(options) {}
  bool initialised() const { return initialised_; }
  void Initialise(double theta_rad, double variance_rad2);
  // Eq. (4): theta_bar = theta_hat + theta_dot dt.
  void Predict(double theta_dot_rad_per_s, double dt_s);
  // Eq. (5). Returns false when the measurement was gated out.
  bool Update(double measured_rad, double variance_rad2);
  double theta() const { return theta_; }
  double variance() const { return variance_; }

 private:
  AngleFilterOptions options_;
  bool initialised_ = false;
  double theta_ = 0.0, variance_ = 0.0;
};

// Eq. (6) with a sign: the angular velocity about k of a point at `contact` moving at `velocity`,
// the axis through `axis_point`: (k x r) . v / |r|^2, r the contact's offset perpendicular to k.
double AngularVelocity(const Eigen::Vector3d& contact, const Eigen::Vector3d& velocity,
                       const Eigen::Vector3d& k, const Eigen::Vector3d& axis_point);

}  // namespace toolframe::articulation
