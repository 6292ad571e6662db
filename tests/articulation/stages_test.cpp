// Paper 3's flap-tracker stages on synthetic organized clouds with known geometry.
#include "toolframe/articulation/stages.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>

#include "common/test_util.h"

namespace toolframe::articulation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kW = 160, kH = 120;
constexpr double kF = 150.0;  // px

double Deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) / kDeg;
}

// An organized cloud of the nearest of `planes` (n . x = d, camera frame) along each pixel's ray,
// within `max_depth`; Gaussian depth noise `sigma_m` from `rng`.
dataset::OrganizedCloud RayCast(const std::vector<std::pair<Eigen::Vector3d, double>>& planes,
                                double sigma_m, std::mt19937& rng, double max_depth = 2.0) {
  std::normal_distribution<double> noise(0.0, sigma_m);
  dataset::OrganizedCloud c;
  c.width = kW;
  c.height = kH;
  c.points_in_camera.assign(static_cast<std::size_t>(kW * kH),
                            Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const Eigen::Vector3d ray((x - kW / 2.0) / kF, (y - kH / 2.0) / kF, 1.0);
      double best = max_depth;
      for (const auto& [n, d] : planes) {
        const double t = d / n.dot(ray);
        if (t > 0 && t * ray.z() < best) best = t * ray.z();
      }
      if (best >= max_depth) continue;
      const double z = best + (sigma_m > 0 ? noise(rng) : 0.0);
      c.points_in_camera[static_cast<std::size_t>(y * kW + x)] = (ray * z).cast<float>();
    }
  }
  return c;
}

std::vector<std::uint8_t> AllOnes(const dataset::OrganizedCloud& c) {
  std::vector<std::uint8_t> m(c.points_in_camera.size(), 0);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = c.points_in_camera[i].allFinite() ? 1 : 0;
  return m;
}

TEST(ArticulationNormals, EveryMethodRecoversATiltedPlane) {
  std::mt19937 rng(11);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, -1.0).normalized();
  const dataset::OrganizedCloud c = RayCast({{n, n.dot(Eigen::Vector3d(0, 0, 0.6))}}, 0.0005, rng);
  for (NormalMethod m :
       {NormalMethod::kIntegralAverage3dGradient, NormalMethod::kIntegralCovariance,
        NormalMethod::kIntegralAverageDepthChange, NormalMethod::kKdTree}) {
    NormalOptions o;
    o.method = m;
    o.kdtree_radius_m = 0.02;
    const std::vector<Eigen::Vector3f> normals = EstimateNormals(c, AllOnes(c), o);
    std::vector<double> err;
    for (std::size_t i = 0; i < normals.size(); ++i) {
      if (!normals[i].allFinite()) continue;
      EXPECT_LT(normals[i].cast<double>().dot(c.points_in_camera[i].cast<double>()), 0.0)
          << "oriented toward the camera";
      err.push_back(Deg(normals[i].cast<double>(), n));
    }
    // The integral image leaves a border of the window's size: at least a third of the pixels.
    ASSERT_GT(err.size(), normals.size() / 3) << NormalMethodName(m);
    std::nth_element(err.begin(), err.begin() + static_cast<std::ptrdiff_t>(err.size() / 2),
                     err.end());
    // 0.5 mm noise over windows of >= 1 cm: a few degrees per pixel at most; the median well below.
    EXPECT_LT(err[err.size() / 2], 4.0) << NormalMethodName(m);
    EXPECT_EQ(ParseNormalMethod(NormalMethodName(m)), m);
  }
  EXPECT_FALSE(ParseNormalMethod("pca").has_value());
}

TEST(ArticulationHistogram, TwoPlanesTwoPartsOnePlaneOnePart) {
  std::mt19937 rng(12);
  // Two half-planes meeting at x = 0 (a fold): normals 40 degrees apart.
  const Eigen::Vector3d n1 = Eigen::Vector3d(std::sin(20 * kDeg), 0, -std::cos(20 * kDeg));
  const Eigen::Vector3d n2 = Eigen::Vector3d(-std::sin(20 * kDeg), 0, -std::cos(20 * kDeg));
  const Eigen::Vector3d apex(0, 0, 0.6);
  dataset::OrganizedCloud c = RayCast({{n1, n1.dot(apex)}}, 0.0, rng);
  const dataset::OrganizedCloud c2 = RayCast({{n2, n2.dot(apex)}}, 0.0, rng);
  for (int y = 0; y < kH; ++y) {
    for (int x = kW / 2; x < kW; ++x) {
      c.points_in_camera[static_cast<std::size_t>(y * kW + x)] =
          c2.points_in_camera[static_cast<std::size_t>(y * kW + x)];
    }
  }
  const std::vector<std::uint8_t> mask = AllOnes(c);
  const std::vector<Eigen::Vector3f> normals = EstimateNormals(c, mask, NormalOptions{});
  const NormalHistogram h = BuildNormalHistogram(normals, mask, 11);
  EXPECT_EQ(h.counts.size(), 121u);
  const std::vector<Part> parts = SegmentParts(normals, mask, h, ClusterOptions{});
  std::string counts;
  for (int y = 0; y < 11; ++y) {
    for (int x = 0; x < 11; ++x) counts += std::to_string(h.at(x, y)) + (x == 10 ? "\n" : " ");
  }
  ASSERT_EQ(parts.size(), 2u) << counts;
  // Mean normals within 3 degrees of the truth: the mean includes the fold's blended normals
  // (within max_point_deg); each part's robust plane within 0.3 degrees (exact depth).
  for (const Part& p : parts) {
    EXPECT_LT(std::min(Deg(p.mean_normal, n1), Deg(p.mean_normal, n2)), 3.0);
    const std::optional<Plane> plane = FitPlane(c, p.points);
    ASSERT_TRUE(plane);
    EXPECT_LT(std::min(Deg(plane->normal, n1), Deg(plane->normal, n2)), 0.3);
  }
  EXPECT_GT(Deg(parts[0].mean_normal, parts[1].mean_normal), 35.0);
  // One plane: one part.
  const dataset::OrganizedCloud flat = RayCast({{n1, n1.dot(apex)}}, 0.0005, rng);
  const std::vector<std::uint8_t> fm = AllOnes(flat);
  const std::vector<Eigen::Vector3f> fn = EstimateNormals(flat, fm, NormalOptions{});
  EXPECT_EQ(SegmentParts(fn, fm, BuildNormalHistogram(fn, fm), ClusterOptions{}).size(), 1u);
}

TEST(ArticulationPlane, RobustFitIgnoresOutliers) {
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0, 0.001);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, 0.4, -1).normalized();
  const Eigen::Vector3d p0(0.01, -0.02, 0.5);
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d p = p0 + u(rng) * a + u(rng) * b + noise(rng) * n;
    if (i % 10 == 0) p += 0.03 * n;  // 10 % outliers 3 cm off the plane
    pts.push_back(p.cast<float>());
  }
  const std::optional<Plane> plane = FitPlane(pts);
  ASSERT_TRUE(plane);
  // 1800 inliers with 1 mm noise over +-5 cm: the normal's sigma is about 0.05 deg; 0.2 deg (4
  // sigma) allows the reweighting's residual pull. The offset: 0.5 mm (the outliers are 30 mm off).
  EXPECT_LT(Deg(plane->normal, n), 0.2);
  EXPECT_NEAR(std::abs(plane->offset_m), std::abs(n.dot(p0)), 0.0005);
  EXPECT_NEAR(plane->rms_m, 0.001, 0.0003);
  EXPECT_LT(plane->normal.dot(plane->centroid), 0.0) << "oriented toward the camera";
  EXPECT_FALSE(FitPlane(std::vector<Eigen::Vector3f>{pts[0], pts[1]}).has_value());
}

// Flap planes through the line {point + s k}, their faces `offset` toward the camera.
std::vector<Plane> FlapPlanes(const Eigen::Vector3d& k, const Eigen::Vector3d& point,
                              const std::vector<double>& angles_deg, double offset,
                              double normal_noise_deg, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, normal_noise_deg * kDeg);
  const Eigen::Vector3d n0 = k.unitOrthogonal();
  std::vector<Plane> out;
  for (double a : angles_deg) {
    Eigen::Vector3d n = RotateAbout(n0, k, a * kDeg);
    n = (Eigen::AngleAxisd(noise(rng), k.cross(n).normalized()) * n).normalized();
    Plane p;
    p.normal = n;
    p.centroid = point + 0.05 * k.cross(n) + offset * n;
    p.offset_m = n.dot(p.centroid);
    p.inliers = 1000;
    p.rms_m = 0.001;
    p.normal_sigma_rad = std::max(normal_noise_deg, 0.05) * kDeg;
    out.push_back(p);
  }
  return out;
}

TEST(ArticulationHinge, PlanesIntersectInTheHinge) {
  std::mt19937 rng(14);
  const Eigen::Vector3d k = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  const Eigen::Vector3d point(0.08, 0.01, 0.045);
  std::vector<double> angles;
  for (int i = 0; i <= 20; ++i) angles.push_back(2.0 * i);  // 0..40 degrees
  const std::vector<Plane> planes = FlapPlanes(k, point, angles, 0.0, 0.1, rng);
  AxisOptions o;
  o.face_offset_sigma_m = 0.0;
  const HingeAxis axis = HingeFromPlanes(planes, {}, point + Eigen::Vector3d(0.01, 0.02, 0.0), o);
  ASSERT_TRUE(axis.valid);
  // 0.1 deg normal noise over a 40-degree spread: the direction to ~0.1 deg, the point to ~0.1 mm.
  EXPECT_LT(Deg(axis.direction, k), 0.3);
  Eigen::Vector3d d = axis.point - point;
  d -= k * k.dot(d);
  EXPECT_LT(d.norm(), 0.001);
  EXPECT_NEAR(axis.spread_deg, 40.0, 1.0);
  // The point returned is the foot of `near` on the line.
  EXPECT_NEAR((axis.point - (point + Eigen::Vector3d(0.01, 0.02, 0.0))).dot(axis.direction), 0.0,
              1e-9);
  // Too little spread: no line.
  EXPECT_FALSE(
      HingeFromPlanes(FlapPlanes(k, point, {0.0, 2.0, 4.0}, 0.0, 0.1, rng), {}, point, o).valid);
}

TEST(ArticulationHinge, FaceOffsetIsEstimatedOverAWideSweep) {
  std::mt19937 rng(15);
  const Eigen::Vector3d k = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d point(0.05, 0.0, 0.4);
  std::vector<double> angles;
  for (int i = 0; i <= 22; ++i) angles.push_back(5.0 * i);  // 0..110 degrees
  const std::vector<Plane> planes = FlapPlanes(k, point, angles, 0.002, 0.05, rng);
  AxisOptions with, without;
  without.face_offset_sigma_m = 0.0;
  const HingeAxis a = HingeFromPlanes(planes, {}, point, with);
  const HingeAxis b = HingeFromPlanes(planes, {}, point, without);
  ASSERT_TRUE(a.valid && b.valid);
  // A 2 mm face offset: the plain intersection is biased by about that much, the fit with the
  // offset recovers it (0.5 mm: its prior pulls the estimate slightly toward 0).
  EXPECT_NEAR(a.face_offset_m, 0.002, 0.0005);
  EXPECT_LT((a.point - point).norm(), 0.0005);
  EXPECT_GT((b.point - point).norm(), 0.001);
}

TEST(ArticulationAngles, RodriguesSignedAngleAndVelocity) {
  const Eigen::Vector3d k = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d v = k.unitOrthogonal();
  const Eigen::Vector3d r = RotateAbout(v, k, 0.7);
  EXPECT_NEAR((r - Eigen::AngleAxisd(0.7, k) * v).norm(), 0.0, 1e-12);
  EXPECT_NEAR(SignedAngle(v, r, k), 0.7, 1e-12);
  EXPECT_NEAR(SignedAngle(r, v, k), -0.7, 1e-12);
  // A point 5 cm from the axis moving at 0.1 m/s tangentially: 2 rad/s.
  const Eigen::Vector3d axis_point(0.1, 0.2, 0.3);
  const Eigen::Vector3d contact = axis_point + 0.05 * v + 0.02 * k;
  EXPECT_NEAR(AngularVelocity(contact, 0.1 * k.cross(v), k, axis_point), 2.0, 1e-9);
  EXPECT_NEAR(AngularVelocity(contact, -0.1 * k.cross(v), k, axis_point), -2.0, 1e-9);
}

TEST(ArticulationAngles, KalmanFilterTracksAndGates) {
  std::mt19937 rng(16);
  std::normal_distribution<double> noise(0, 1.0 * kDeg);
  AngleFilterOptions o;
  o.process_sigma_rad_per_s = 0.02;  // an exact velocity: little process noise
  FlapAngleFilter f(o);
  f.Initialise(0.0, std::pow(1.0 * kDeg, 2));
  const double rate = 0.5;  // rad/s, known (eq. 6)
  double truth = 0, sq = 0;
  int n = 0;
  for (int i = 1; i <= 100; ++i) {
    truth += rate * 0.05;
    f.Predict(rate, 0.05);
    ASSERT_TRUE(f.Update(truth + noise(rng), std::pow(1.0 * kDeg, 2)));
    if (i > 10) sq += std::pow(f.theta() - truth, 2), ++n;
  }
  // Measurements at 1 degree and an exact velocity: the filtered error about half of that (the
  // steady-state gain is near 0.2); 0.6 degrees leaves room for the seed.
  EXPECT_LT(std::sqrt(sq / n) / kDeg, 0.6);
  // A measurement 30 degrees off is gated out; the state is unchanged.
  const double before = f.theta();
  f.Predict(rate, 0.05);
  const double predicted = f.theta();
  EXPECT_FALSE(f.Update(predicted + 30 * kDeg, std::pow(1.0 * kDeg, 2)));
  EXPECT_EQ(f.theta(), predicted);
  EXPECT_GT(f.theta(), before);
  // The paper's fixed gain: theta_hat = theta_bar + w (theta_m - theta_bar).
  AngleFilterOptions fixed;
  fixed.fixed_gain = 0.25;
  fixed.gate_sigma = 1e9;
  FlapAngleFilter g(fixed);
  g.Initialise(0.0, 0.01);
  g.Predict(1.0, 0.1);
  ASSERT_TRUE(g.Update(0.5, 0.01));
  EXPECT_NEAR(g.theta(), 0.1 + 0.25 * (0.5 - 0.1), 1e-12);
}

TEST(ArticulationMask, RegionSelfFilterFingerAndBackground) {
  std::mt19937 rng(17);
  // A plate (the tool) at 0.5 m in front of a wall at 0.9 m; the hand at the camera's (0, 0, 0.5).
  const Eigen::Vector3d nz(0, 0, -1);
  dataset::OrganizedCloud c = RayCast({{nz, -0.9}}, 0.0, rng);  // the wall
  for (int y = 40; y < 80; ++y) {
    for (int x = 30; x < 130; ++x) {  // the plate: x from -0.1 to 0.2 m at z 0.5
      const Eigen::Vector3d ray((x - kW / 2.0) / kF, (y - kH / 2.0) / kF, 1.0);
      c.points_in_camera[static_cast<std::size_t>(y * kW + x)] = (ray * 0.5).cast<float>();
    }
  }
  const Rigid3 camera_from_hand(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5));
  CropOptions o;
  o.roi = {Eigen::Vector3d(-0.3, -0.3, -0.05), Eigen::Vector3d(0.3, 0.3, 0.6)};
  o.self_boxes = {{Eigen::Vector3d(-0.2, -0.2, -0.02), Eigen::Vector3d(-0.05, 0.2, 0.02)}};
  o.finger_radius_m = 0.02;
  const Eigen::Vector3d contact(0.15, 0.0, 0.5), effector(0.15, 0.0, 0.6);
  const std::vector<std::uint8_t> m = ToolMask(c, camera_from_hand, contact, effector, o);
  auto at = [&](double xm, double ym, double z) {
    const int x = static_cast<int>(std::lround(xm / z * kF + kW / 2.0));
    const int y = static_cast<int>(std::lround(ym / z * kF + kH / 2.0));
    return m[static_cast<std::size_t>(y * kW + x)];
  };
  EXPECT_EQ(at(0.05, 0.0, 0.5), 1) << "the plate is the tool";
  EXPECT_EQ(at(-0.08, 0.0, 0.5), 0) << "inside the self-filter box";
  EXPECT_EQ(at(0.15, 0.0, 0.5), 0) << "the finger's capsule";
  EXPECT_EQ(at(0.0, 0.3, 0.9), 0) << "the wall: outside the region in depth";
  // Without a self-filter every large component is kept, except a surface that runs out of the
  // region (a table): background.
  dataset::OrganizedCloud t = c;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < 20; ++x) {  // a strip at 0.55 m leaving the region sideways
      const Eigen::Vector3d ray((x - kW / 2.0) / kF, (y - kH / 2.0) / kF, 1.0);
      t.points_in_camera[static_cast<std::size_t>(y * kW + x)] = (ray * 0.55).cast<float>();
    }
  }
  CropOptions narrow = o;
  narrow.self_boxes.clear();
  narrow.finger_radius_m = 0;
  narrow.roi.min_m.x() = -0.25;  // the strip spans x from about -0.29 to -0.22 m: partly inside
  const std::vector<std::uint8_t> mt = ToolMask(t, camera_from_hand, contact, effector, narrow);
  int strip = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < 20; ++x) strip += mt[static_cast<std::size_t>(y * kW + x)];
  }
  EXPECT_EQ(strip, 0);
  int plate = 0;
  for (std::uint8_t v : mt) plate += v;
  EXPECT_GT(plate, 3000) << "the plate (40 x 100 px) stays";
}

TEST(ArticulationMask, MeshSelfFilterRemovesPointsOnTheRobotsSurface) {
  toolframe::testing::TempDir tmp;
  // A 4 cm cube (OBJ, millimetres) centred at the hand's origin.
  const std::string obj = (tmp.path() / "cube.obj").string();
  {
    std::ofstream f(obj);
    for (int i = 0; i < 8; ++i) {
      f << "v " << ((i & 1) ? 20 : -20) << " " << ((i & 2) ? 20 : -20) << " "
        << ((i & 4) ? 20 : -20) << "\n";
    }
    f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
  }
  const std::vector<Eigen::Vector3f> samples = SampleMeshSurface(obj, 0.003, 0.001);
  ASSERT_GT(samples.size(), 100u);
  for (const Eigen::Vector3f& p : samples) {
    EXPECT_LE(p.cwiseAbs().maxCoeff(), 0.0201f);  // on the cube, in metres
  }
  EXPECT_THROW(SampleMeshSurface((tmp.path() / "none.obj").string(), 0.003), InputError);
  // A wall at the cube's front face (z = -0.02 in the hand frame, the hand 0.5 m from the camera):
  // its points on the face are the robot's, the rest of the wall is not.
  std::mt19937 rng(18);
  const Eigen::Vector3d nz(0, 0, -1);
  const dataset::OrganizedCloud c = RayCast({{nz, -0.48}}, 0.0, rng);
  const Rigid3 camera_from_hand(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.5));
  CropOptions o;
  o.self_mesh_samples = samples;
  o.finger_radius_m = 0;
  o.min_component_points = 1;
  const std::vector<std::uint8_t> m = ToolMask(c, camera_from_hand, std::nullopt, std::nullopt, o);
  auto at = [&](double xm, double ym) {
    const int x = static_cast<int>(std::lround(xm / 0.48 * kF + kW / 2.0));
    const int y = static_cast<int>(std::lround(ym / 0.48 * kF + kH / 2.0));
    return m[static_cast<std::size_t>(y * kW + x)];
  };
  EXPECT_EQ(at(0.0, 0.0), 0) << "on the cube's face";
  EXPECT_EQ(at(0.1, 0.05), 1) << "the wall beside it";
}

}  // namespace
}  // namespace toolframe::articulation
