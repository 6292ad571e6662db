#include "toolframe/synth/scene_parts.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/synth/stereo_tip.h"

namespace toolframe::synth::internal {
namespace {
namespace fs = std::filesystem;
using render::TriangleMesh;
constexpr double kBodyAxisY = 0.03;  // the body, chuck and bit axis: y = 0.03, x = 0
constexpr double kChuckEnd = 0.165;  // where the bit leaves the chuck
const Eigen::Vector3d kHandleCentreInDrill(0.0, -0.055, 0.0);
}  // namespace

Rigid3 Translation(const Eigen::Vector3d& t) { return Rigid3(Eigen::Quaterniond::Identity(), t); }

Eigen::Matrix3d Aa(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

Eigen::Vector3d TipInDrill(double bit_length_m) {
  return {0.0, kBodyAxisY, kChuckEnd + bit_length_m};
}

TriangleMesh DrillBody() {
  TriangleMesh m =
      render::Transformed(render::MakeBox({0.035, 0.11, 0.045}), Translation(kHandleCentreInDrill));
  render::Paint(&m, {0.12f, 0.12f, 0.13f});  // black rubber grip
  TriangleMesh body = render::Transformed(render::MakeCylinder(0.03, 0.18, 40),
                                          Translation({0, kBodyAxisY, -0.06}));
  render::Paint(&body, {0.75f, 0.45f, 0.05f});  // the usual yellow-orange housing
  render::Append(&m, body);
  TriangleMesh chuck = render::Transformed(render::MakeCylinder(0.013, 0.045, 32),
                                           Translation({0, kBodyAxisY, 0.12}));
  render::Paint(&chuck, {0.3f, 0.3f, 0.32f});
  render::Append(&m, chuck);
  return m;
}

TriangleMesh DrillBit(double length_m, double diameter_m) {
  const double r = 0.5 * diameter_m;
  const double point = 0.6 * r;  // 118 degree point: cone length r / tan(59 deg)
  TriangleMesh bit = render::Transformed(render::MakeCylinder(r, length_m - point, 24, false),
                                         Translation({0, kBodyAxisY, kChuckEnd}));
  render::Append(&bit,
                 render::Transformed(render::MakeCone(r, point, 24),
                                     Translation({0, kBodyAxisY, kChuckEnd + length_m - point})));
  render::Paint(&bit, {0.7f, 0.7f, 0.72f});
  return bit;
}

TriangleMesh Hand() {
  TriangleMesh m = render::MakeBox({0.10, 0.09, 0.02});
  TriangleMesh wrist =
      render::Transformed(render::MakeCylinder(0.035, 0.12, 32), Translation({0, 0, -0.13}));
  render::Append(&m, wrist);
  for (int i = 0; i < 3; ++i) {  // fingers on one side of the handle, the thumb on the other
    const double x = -0.03 + 0.03 * i;
    render::Append(&m, render::Transformed(render::MakeBox({0.02, 0.016, 0.07}),
                                           Translation({x, 0.036, 0.045})));
    render::Append(&m, render::Transformed(render::MakeBox({0.02, 0.03, 0.016}),
                                           Translation({x, 0.018, 0.085})));
  }
  render::Append(&m, render::Transformed(render::MakeBox({0.022, 0.016, 0.06}),
                                         Translation({0.0, -0.036, 0.04})));
  render::Paint(&m, {0.35f, 0.37f, 0.4f});
  return m;
}

std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> HandBoxes() {
  // The same parts as Hand(), as (centre, size), then as corners.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> parts = {
      {{0, 0, 0}, {0.10, 0.09, 0.02}},               // palm
      {{0, 0, -0.13 + 0.06}, {0.07, 0.07, 0.12}},    // wrist (cylinder r 3.5 cm)
      {{0.0, -0.036, 0.04}, {0.022, 0.016, 0.06}}};  // thumb
  for (int i = 0; i < 3; ++i) {
    const double x = -0.03 + 0.03 * i;
    parts.push_back({{x, 0.036, 0.045}, {0.02, 0.016, 0.07}});
    parts.push_back({{x, 0.018, 0.085}, {0.02, 0.03, 0.016}});
  }
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;
  for (const auto& [centre, size] : parts)
    boxes.push_back({centre - 0.5 * size, centre + 0.5 * size});
  return boxes;
}

TriangleMesh HumanHand() {
  TriangleMesh m = render::MakeBox({0.09, 0.085, 0.03});
  render::Paint(&m, {0.80f, 0.60f, 0.48f});
  for (int i = 0; i < 3; ++i) {
    const double x = -0.028 + 0.028 * i;
    TriangleMesh finger =
        render::Transformed(render::MakeCylinder(0.009, 0.075, 16), Translation({x, 0.036, 0.045}));
    render::Append(&finger, render::Transformed(render::MakeBox({0.018, 0.03, 0.018}),
                                                Translation({x, 0.018, 0.085})));
    render::Paint(&finger, {0.78f, 0.57f, 0.45f});
    render::Append(&m, finger);
  }
  TriangleMesh thumb =
      render::Transformed(render::MakeCylinder(0.011, 0.06, 16), Translation({0.0, -0.036, 0.04}));
  render::Paint(&thumb, {0.80f, 0.60f, 0.48f});
  render::Append(&m, thumb);
  TriangleMesh forearm =
      render::Transformed(render::MakeCylinder(0.04, 0.28, 32), Translation({0, 0, -0.17}));
  render::Paint(&forearm, {0.2f, 0.3f, 0.55f});  // a sleeve
  render::Append(&m, forearm);
  return m;
}

Backdrops AddBackdrops(render::Renderer* renderer, const std::vector<cv::Mat>& photos) {
  Backdrops backdrops;
  for (const cv::Mat& photo : photos) {
    const double height = kBackdropWidthM * photo.rows / photo.cols;
    TriangleMesh wall = render::MakeQuad(kBackdropWidthM, height);
    render::ImageRgb8 texture{photo.cols, photo.rows, {}};
    const cv::Mat continuous = photo.isContinuous() ? photo : photo.clone();
    texture.rgb.assign(continuous.data, continuous.data + continuous.total() * 3);
    wall.texture = std::move(texture);
    backdrops.meshes.push_back(renderer->AddMesh(wall));
    backdrops.height_m.push_back(height);
  }
  return backdrops;
}

render::DrawItem BackdropItem(const Backdrops& backdrops, Random& random,
                              const render::Intrinsics& k, double min_depth_m) {
  const int which = random.Integer(0, static_cast<int>(backdrops.meshes.size()) - 1);
  const double cover = random.Uniform(0.55, 0.9);
  const double depth =
      std::max(min_depth_m, cover * kBackdropWidthM * k.fx_px / static_cast<double>(k.width_px));
  const double seen_w = depth * k.width_px / k.fx_px;
  const double seen_h = depth * k.height_px / k.fy_px;
  const double spare_w = std::max(0.0, kBackdropWidthM - seen_w) / 2;
  const double spare_h =
      std::max(0.0, backdrops.height_m[static_cast<std::size_t>(which)] - seen_h) / 2;
  // The quad's +y is the texture's up and the camera's y points down: turned by pi about x, so
  // that the photo is upright and faces the camera; then tilted and rolled a little.
  const Eigen::Matrix3d r = Aa(random.Uniform(-15, 15) * kDeg, Eigen::Vector3d::UnitY()) *
                            Aa(random.Uniform(-15, 15) * kDeg, Eigen::Vector3d::UnitX()) *
                            Aa(random.Uniform(-5, 5) * kDeg, Eigen::Vector3d::UnitZ()) *
                            Aa(kPi, Eigen::Vector3d::UnitX());
  const Eigen::Vector3d centre(random.Uniform(-0.6, 0.6) * spare_w,
                               random.Uniform(-0.6, 0.6) * spare_h, depth);
  render::Material matte;
  matte.specular = 0.03f;
  return {backdrops.meshes[static_cast<std::size_t>(which)], Rigid3(r, centre), matte, 0};
}

Rigid3 HandFromDrill(double angle_rad, const Eigen::Vector3d& jitter_m) {
  const Eigen::Matrix3d nominal = Aa(-kPi / 2, Eigen::Vector3d::UnitZ());  // y_D -> x_H
  const Eigen::Matrix3d r = Aa(angle_rad, Eigen::Vector3d::UnitX()) * nominal;
  const Eigen::Vector3d centre = Eigen::Vector3d(0, 0, 0.045) + jitter_m;
  return Rigid3(r, centre - r * kHandleCentreInDrill);
}

render::ImageRgb8 Crop(const cv::Mat& rgb, Random& random, int width, int height) {
  const double scale = random.Uniform(0.6, 1.0);
  const int w = std::max(16, static_cast<int>(rgb.cols * scale));
  const int h = std::max(16, std::min(rgb.rows, static_cast<int>(w * height / width)));
  const int x = random.Integer(0, rgb.cols - w);
  const int y = random.Integer(0, rgb.rows - h);
  cv::Mat resized;
  cv::resize(rgb(cv::Rect(x, y, w, h)), resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  render::ImageRgb8 image{width, height, {}};
  image.rgb.assign(resized.data, resized.data + resized.total() * 3);
  return image;
}

nlohmann::ordered_json Matrix(const Rigid3& t) {
  const Eigen::Matrix4d m = t.ToMatrix();
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.push_back(m(r, c));
  }
  return out;
}

nlohmann::ordered_json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::ordered_json HandShapesJson() {
  nlohmann::ordered_json shapes = nlohmann::ordered_json::array();
  for (const auto& [lo, hi] : HandBoxes())
    shapes.push_back({{"type", "box"}, {"min_m", Vector(lo)}, {"max_m", Vector(hi)}});
  return shapes;
}

void WriteImage(const fs::path& path, const std::vector<std::uint8_t>& rgb, int width, int height,
                int jpeg_quality) {
  cv::Mat image(height, width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> bytes;
  const bool jpeg = path.extension() == ".jpg";
  cv::imencode(
      jpeg ? ".jpg" : ".png", bgr, bytes,
      jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality} : std::vector<int>{});
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void WriteLabels(const fs::path& path, const std::vector<std::uint16_t>& labels, int width,
                 int height) {
  cv::Mat image(height, width, CV_16UC1, const_cast<std::uint16_t*>(labels.data()));
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

bool TipSeen(const render::RenderedView& view, const Eigen::Vector2d& px, double tip_z,
             std::uint16_t tip_label, double depth_tolerance_m) {
  for (int dy = -2; dy <= 2; ++dy) {
    for (int dx = -2; dx <= 2; ++dx) {
      const int x = static_cast<int>(std::lround(px.x())) + dx;
      const int y = static_cast<int>(std::lround(px.y())) + dy;
      if (x < 0 || y < 0 || x >= view.width || y >= view.height) continue;
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(view.width) +
                            static_cast<std::size_t>(x);
      if (view.labels[i] == tip_label && std::abs(view.depth_m[i] - tip_z) < depth_tolerance_m)
        return true;
    }
  }
  return false;
}

std::string Id(const std::string& prefix, int number, int digits) {
  std::string n = std::to_string(number);
  if (static_cast<int>(n.size()) < digits)
    n.insert(0, static_cast<std::size_t>(digits) - n.size(), '0');
  return prefix + n;
}

std::string CheckCamera(int width_px, int height_px, double focal_px) {
  if (width_px < 64 || height_px < 48 || width_px > 4096 || height_px > 4096) {
    return "--width/--height: must be within 64x48 .. 4096x4096";
  }
  if (!(focal_px > 10.0 && focal_px < 100000.0)) return "--focal-px: must be in (10, 100000)";
  return "";
}

std::string CheckImageFormatAndClutter(const std::string& image_format, int jpeg_quality,
                                       int clutter_min, int clutter_max) {
  if (image_format != "png" && image_format != "jpg") return "--image-format: png or jpg";
  if (jpeg_quality < 1 || jpeg_quality > 100) return "--jpeg-quality: must be in 1..100";
  if (clutter_min < 0 || clutter_max < clutter_min || clutter_max > 20) {
    return "--clutter: need 0 <= min <= max <= 20";
  }
  return "";
}

render::Intrinsics CentredIntrinsics(int width_px, int height_px, double focal_px) {
  render::Intrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = k.fy_px = focal_px;
  k.cx_px = 0.5 * (width_px - 1);
  k.cy_px = 0.5 * (height_px - 1);
  return k;
}

camera::PinholeCamera ToPinhole(const render::Intrinsics& k) {
  camera::PinholeCamera pinhole;
  pinhole.width_px = k.width_px;
  pinhole.height_px = k.height_px;
  pinhole.fx_px = k.fx_px;
  pinhole.fy_px = k.fy_px;
  pinhole.cx_px = k.cx_px;
  pinhole.cy_px = k.cy_px;
  return pinhole;
}

render::Material RandomMaterial(Random& random, double lo, double hi, double max_specular) {
  render::Material m;
  m.diffuse_rgb = Eigen::Vector3f(static_cast<float>(random.Uniform(lo, hi)),
                                  static_cast<float>(random.Uniform(lo, hi)),
                                  static_cast<float>(random.Uniform(lo, hi)));
  m.use_vertex_colors = false;
  m.specular = static_cast<float>(random.Uniform(0.0, max_specular));
  return m;
}

render::Lighting RandomLighting(Random& random, double ambient_lo, double ambient_hi,
                                int max_lights) {
  render::Lighting lighting;
  lighting.ambient_rgb =
      Eigen::Vector3f::Constant(static_cast<float>(random.Uniform(ambient_lo, ambient_hi)));
  lighting.lights.clear();
  const int count = random.Integer(1, max_lights);
  for (int l = 0; l < count; ++l) {
    Eigen::Vector3d direction = random.UnitVector();
    direction.z() = -std::abs(direction.z()) - 0.3;  // from the camera's side
    const auto intensity = static_cast<float>(random.Uniform(0.3, 0.9) / std::sqrt(count));
    const Eigen::Vector3f tint(static_cast<float>(random.Uniform(0.9, 1.1)), 1.0f,
                               static_cast<float>(random.Uniform(0.85, 1.1)));
    lighting.lights.push_back({direction, true, intensity * tint});
  }
  return lighting;
}

nlohmann::ordered_json ManifestHeader(const std::string& name, const std::string& description) {
  nlohmann::ordered_json manifest;
  manifest["format"] = "toolframe.dataset/1";
  manifest["name"] = name;
  manifest["description"] = description;
  manifest["robot"] = {{"base_frame", "base"}, {"hand_frame", "hand"}};
  return manifest;
}

void WriteManifestAndTruth(const fs::path& temp, const nlohmann::ordered_json& manifest,
                           const nlohmann::ordered_json& truth) {
  WriteFileAtomic(temp / "dataset.json", manifest.dump(2) + "\n");
  WriteFileAtomic(temp / "truth.json", truth.dump(2) + "\n");
}

namespace {

// The point of the triangle (a, b, c) closest to p (Ericson, Real-Time Collision Detection,
// 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double sum = va + vb + vc;
  if (!(std::abs(sum) > 0)) return a;  // degenerate
  return a + ab * (vb / sum) + ac * (vc / sum);
}

// The point of the mesh's surface closest to p.
Eigen::Vector3d ClosestOnMesh(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  Eigen::Vector3d best = p;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Eigen::Vector3d q = ClosestOnTriangle(p, mesh.positions[mesh.indices[t]].cast<double>(),
                                                mesh.positions[mesh.indices[t + 1]].cast<double>(),
                                                mesh.positions[mesh.indices[t + 2]].cast<double>());
    if ((q - p).norm() < best_d) {
      best_d = (q - p).norm();
      best = q;
    }
  }
  return best;
}

// The triangles within its radius of any of `tips` (their closest point, so a large face around
// a tip counts although its corners are farther) and the rest.
void SplitAtTips(const TriangleMesh& mesh,
                 const std::vector<std::pair<Eigen::Vector3d, double>>& tips,
                 TriangleMesh* tip_part, TriangleMesh* body) {
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    auto vertex = [&](int k) {
      return mesh.positions[mesh.indices[t + static_cast<std::size_t>(k)]].cast<double>();
    };
    bool near = false;
    for (const auto& [tip, radius] : tips)
      near =
          near || (ClosestOnTriangle(tip, vertex(0), vertex(1), vertex(2)) - tip).norm() < radius;
    TriangleMesh& part = near ? *tip_part : *body;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.indices[t + static_cast<std::size_t>(k)];
      part.positions.push_back(mesh.positions[v]);
      part.normals.push_back(mesh.normals[v]);
      if (!mesh.colors.empty()) part.colors.push_back(mesh.colors[v]);
      part.indices.push_back(static_cast<std::uint32_t>(part.positions.size() - 1));
    }
  }
}

// Held along `a` (unit, out of the tip): the grasp point at the hand's (0, 0, 0.045), a -> x_H.
// The tip part: the triangles within 1.5 cm of the tip; with `other_tips` (a hammer's ends, faces
// 1-2 cm across), within the end's radius + 5 mm (at least 1.5 cm) of each end, so that an end
// seen from its side shows as tip part too.
HeldTool HoldAlong(const TriangleMesh& mesh, const Eigen::Vector3d& tip, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& grasp,
                   const std::vector<HeldTool::OtherTip>& other_tips = {},
                   double tip_end_radius_m = 0.0) {
  HeldTool held;
  auto reach = [&](double end_radius) {
    return other_tips.empty() ? 0.015 : std::max(0.015, end_radius + 0.005);
  };
  std::vector<std::pair<Eigen::Vector3d, double>> tips = {{tip, reach(tip_end_radius_m)}};
  for (const HeldTool::OtherTip& o : other_tips)
    tips.emplace_back(o.in_tool, reach(o.end_radius_m));
  SplitAtTips(mesh, tips, &held.tip_part, &held.body);
  held.other_tips = other_tips;
  const Eigen::Vector3d other =
      std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b = other.cross(a).normalized();
  Eigen::Matrix3d tool_basis;
  tool_basis << a, b, a.cross(b);                    // columns: a, b, c in the tool frame
  const Eigen::Matrix3d r = tool_basis.transpose();  // a -> x, b -> y, c -> z
  held.hand_from_tool_nominal = Rigid3(r, Eigen::Vector3d(0, 0, 0.045) - r * grasp);
  Eigen::Matrix3d tip_r;
  tip_r << b, a.cross(b), a;
  held.tool_from_tip = Rigid3(tip_r, tip);
  return held;
}

// The centre of an end of `points` (a subset of the mesh's vertices) along the unit `dir`: the
// surface point closest to the centroid of the points within 1 mm of their farthest extent along
// it. A point is one vertex; a flat or rounded end (a hammer's face, a hex key's face, a blade's
// edge) has many tied vertices, of which the first in the file would be an arbitrary corner.
// `end_radius` gets the tied points' largest distance from the centre.
Eigen::Vector3d EndCentre(const TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& points,
                          const Eigen::Vector3f& dir, double* end_radius) {
  float extreme = -std::numeric_limits<float>::infinity();
  for (const Eigen::Vector3f& p : points) extreme = std::max(extreme, dir.dot(p));
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int tied = 0;
  for (const Eigen::Vector3f& p : points) {
    if (dir.dot(p) < extreme - 0.001f) continue;
    sum += p.cast<double>();
    ++tied;
  }
  const Eigen::Vector3d centre = ClosestOnMesh(mesh, sum / tied);
  *end_radius = 0.0;
  for (const Eigen::Vector3f& p : points)
    if (dir.dot(p) >= extreme - 0.001f)
      *end_radius = std::max(*end_radius, (p.cast<double>() - centre).norm());
  return centre;
}

}  // namespace

// A workshop mesh held along its longest side: the grasp 35 % of the length from the handle end,
// the tip the centre of the far end (the thinner end, or the head of a hammer); the triangles
// within 1.5 cm of the tip are its part.
HeldTool MeshTool(const TriangleMesh& mesh, bool tip_at_thick_end) {
  const Eigen::AlignedBox3f box = mesh.Bounds();
  int axis = 0;
  box.sizes().maxCoeff(&axis);
  // Which end is the tip: the thinner one (a blade, a file's point), or for a hammer the thicker
  // one (its head). Thickness: the largest distance from the long axis within 10 % of each end.
  const float lo = box.min()[axis], hi = box.max()[axis], span = hi - lo;
  float thick_lo = 0.0f, thick_hi = 0.0f;
  const Eigen::Vector3f mid = box.center();
  for (const Eigen::Vector3f& p : mesh.positions) {
    Eigen::Vector3f off = p - mid;
    off[axis] = 0.0f;
    if (p[axis] < lo + 0.1f * span) thick_lo = std::max(thick_lo, off.norm());
    if (p[axis] > hi - 0.1f * span) thick_hi = std::max(thick_hi, off.norm());
  }
  const double sign = ((thick_hi < thick_lo) != tip_at_thick_end) ? 1.0 : -1.0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[axis] = sign;
  // The far end's centre along the handle; for a hammer, the head's two ends across the handle.
  double end_radius = 0.0;
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  std::vector<HeldTool::OtherTip> other_tips;
  if (!tip_at_thick_end) {
    Eigen::Vector3f along = Eigen::Vector3f::Zero();
    along[axis] = static_cast<float>(sign);
    tip = EndCentre(mesh, mesh.positions, along, &end_radius);
  } else {
    // The head: the vertices within 20 % of the length of the far end; its long direction the
    // other box axis along which they spread farthest.
    std::vector<Eigen::Vector3f> head;
    const float far_end = sign > 0 ? hi : lo;
    for (const Eigen::Vector3f& p : mesh.positions)
      if (std::abs(p[axis] - far_end) <= 0.2f * span) head.push_back(p);
    Eigen::Vector3f head_lo = head.front(), head_hi = head.front();
    for (const Eigen::Vector3f& p : head) {
      head_lo = head_lo.cwiseMin(p);
      head_hi = head_hi.cwiseMax(p);
    }
    Eigen::Vector3f extent = head_hi - head_lo;
    extent[axis] = 0.0f;
    int across = 0;
    extent.maxCoeff(&across);
    Eigen::Vector3f d = Eigen::Vector3f::Zero();
    d[across] = 1.0f;
    double r_plus = 0.0, r_minus = 0.0;
    const Eigen::Vector3d plus = EndCentre(mesh, head, d, &r_plus);
    const Eigen::Vector3d minus = EndCentre(mesh, head, -d, &r_minus);
    // The blunter end is the face (ties: the + end, a mallet's two faces being alike).
    const bool plus_is_face = r_plus >= r_minus;
    tip = plus_is_face ? plus : minus;
    end_radius = plus_is_face ? r_plus : r_minus;
    other_tips.push_back({plus_is_face ? minus : plus, plus_is_face ? r_minus : r_plus});
  }
  const Eigen::Vector3d centre = box.center().cast<double>();
  const double length = box.sizes()[axis];
  const Eigen::Vector3d grasp = centre - a * (0.15 * length);
  HeldTool held = HoldAlong(mesh, tip, a, grasp, other_tips, end_radius);
  held.end_radius_m = end_radius;
  held.tip_is_metal = !tip_at_thick_end;
  return held;
}

HeldTool DrillTool(double bit_length_m, double bit_diameter_m) {
  HeldTool held;
  held.body = DrillBody();
  held.tip_part = DrillBit(bit_length_m, bit_diameter_m);
  held.tip_length_m = bit_length_m;
  held.tip_diameter_m = bit_diameter_m;
  held.hand_from_tool_nominal = HandFromDrill(0.0, Eigen::Vector3d::Zero());
  held.tool_from_tip = Translation(TipInDrill(bit_length_m));
  held.grasp_axis_in_hand = Eigen::Vector3d::UnitX();  // the handle runs along x_H
  return held;
}

Rigid3 HandFromTool(const HeldTool& tool, double angle_rad, const Eigen::Vector3d& jitter_m) {
  const Eigen::Matrix3d r = Aa(angle_rad, tool.grasp_axis_in_hand);
  const Eigen::Vector3d& g = tool.grasp_point_in_hand;
  return Rigid3(r, g - r * g + jitter_m) * tool.hand_from_tool_nominal;
}

HeldTool MeshToolWithTip(const TriangleMesh& mesh, const Eigen::Vector3d& tip_in_mesh,
                         const Eigen::Vector3d& axis_in_mesh) {
  if (!(axis_in_mesh.norm() > 1e-9))
    throw std::invalid_argument("--axis-in-mesh: must not be zero");
  Eigen::AlignedBox3d box = mesh.Bounds().cast<double>();
  const Eigen::AlignedBox3d grown(box.min() - Eigen::Vector3d::Constant(0.005),
                                  box.max() + Eigen::Vector3d::Constant(0.005));
  if (!grown.contains(tip_in_mesh)) {
    throw std::invalid_argument(
        "--tip-in-mesh: the tip lies outside the mesh's bounds (more than 5 mm)");
  }
  const Eigen::Vector3d a = axis_in_mesh.normalized();
  double extent = 0.0;  // how far the mesh reaches behind the tip along the axis
  for (const Eigen::Vector3f& p : mesh.positions)
    extent = std::max(extent, (tip_in_mesh - p.cast<double>()).dot(a));
  HeldTool held = HoldAlong(mesh, tip_in_mesh, a, tip_in_mesh - a * (0.65 * extent));
  return held;
}

HeldTool ScrewdriverTool(double shaft_length_m, double shaft_diameter_m) {
  // Along +x: handle x in [-0.1, 0], shaft to x = L, a flat blade at its end.
  const Rigid3 along_x(Aa(kPi / 2, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());  // z -> x
  TriangleMesh m =
      render::Transformed(render::MakeCylinder(0.015, 0.1, 8), along_x * Translation({0, 0, -0.1}));
  render::Paint(&m, {0.75f, 0.1f, 0.08f});
  TriangleMesh shaft = render::Transformed(
      render::MakeCylinder(0.5 * shaft_diameter_m, shaft_length_m - 0.008, 20, false), along_x);
  render::Append(&shaft,
                 render::Transformed(render::MakeBox({0.008, 1.6 * shaft_diameter_m, 0.0012}),
                                     Translation({shaft_length_m - 0.004, 0, 0})));
  render::Paint(&shaft, {0.72f, 0.72f, 0.75f});
  render::Append(&m, shaft);
  HeldTool held = MeshToolWithTip(m, {shaft_length_m, 0, 0}, Eigen::Vector3d::UnitX());
  held.tip_length_m = shaft_length_m;
  held.tip_diameter_m = shaft_diameter_m;
  return held;
}

HeldTool PencilTool(double length_m, double diameter_m) {
  const Rigid3 along_x(Aa(kPi / 2, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());
  const double cone = 0.018;
  TriangleMesh m = render::Transformed(render::MakeCylinder(0.5 * diameter_m, length_m - cone, 6),
                                       along_x * Translation({0, 0, -(length_m - cone)}));
  render::Paint(&m, {0.9f, 0.75f, 0.1f});
  TriangleMesh wood = render::Transformed(render::MakeCone(0.5 * diameter_m, cone, 24), along_x);
  render::Paint(&wood, {0.85f, 0.7f, 0.5f});
  render::Append(&m, wood);
  HeldTool held = MeshToolWithTip(m, {cone, 0, 0}, Eigen::Vector3d::UnitX());
  held.tip_length_m = cone;
  held.tip_diameter_m = diameter_m;
  return held;
}

namespace {

// A block from x = 0 to x = length whose cross-section, centred on (y0, 0), narrows linearly from
// w0 x t0 (y by z) to w1 x t1; flat-shaded, four vertices per face, painted `rgb`.
TriangleMesh TaperedBlock(double length, double y0, double w0, double t0, double w1, double t1,
                          const Eigen::Vector3f& rgb) {
  const auto corner = [&](int end, int sy, int sz) {
    const double w = end ? w1 : w0, t = end ? t1 : t0;
    return Eigen::Vector3f(static_cast<float>(end * length), static_cast<float>(y0 + sy * 0.5 * w),
                           static_cast<float>(sz * 0.5 * t));
  };
  const Eigen::Vector3f centre(static_cast<float>(0.5 * length), static_cast<float>(y0), 0.0f);
  const std::array<std::array<Eigen::Vector3f, 4>, 6> faces = {{
      {corner(0, -1, -1), corner(0, 1, -1), corner(0, 1, 1), corner(0, -1, 1)},
      {corner(1, -1, -1), corner(1, 1, -1), corner(1, 1, 1), corner(1, -1, 1)},
      {corner(0, -1, -1), corner(1, -1, -1), corner(1, -1, 1), corner(0, -1, 1)},
      {corner(0, 1, -1), corner(1, 1, -1), corner(1, 1, 1), corner(0, 1, 1)},
      {corner(0, -1, -1), corner(1, -1, -1), corner(1, 1, -1), corner(0, 1, -1)},
      {corner(0, -1, 1), corner(1, -1, 1), corner(1, 1, 1), corner(0, 1, 1)},
  }};
  TriangleMesh m;
  for (std::array<Eigen::Vector3f, 4> q : faces) {
    Eigen::Vector3f n = (q[1] - q[0]).cross(q[2] - q[0]).normalized();
    const Eigen::Vector3f mid = 0.25f * (q[0] + q[1] + q[2] + q[3]);
    if (n.dot(mid - centre) < 0) {  // counter-clockwise seen from outside
      std::swap(q[1], q[3]);
      n = -n;
    }
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    for (const Eigen::Vector3f& v : q) {
      m.positions.push_back(v);
      m.normals.push_back(n);
      m.colors.push_back(rgb);
    }
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(base + i);
  }
  return m;
}

}  // namespace

HeldTool FlatBrushTool(double bristle_width_m) {
  const Rigid3 along_x(Aa(kPi / 2, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());  // z -> x
  const double ferrule = 0.025, bristles = 0.045;
  TriangleMesh m = render::Transformed(render::MakeCylinder(0.0075, 0.12, 16),
                                       along_x * Translation({0, 0, -(ferrule + 0.12)}));
  render::Paint(&m, {0.62f, 0.38f, 0.2f});
  TriangleMesh band =
      render::Transformed(render::MakeBox({ferrule, bristle_width_m + 0.002, 0.011}),
                          Translation({-0.5 * ferrule, 0, 0}));
  render::Paint(&band, {0.74f, 0.73f, 0.7f});
  render::Append(&m, band);
  // Strips of bristles across the width: shades and lengths jittered by a fixed generator (the
  // same brush in every dataset), the middle strips full length so that the tip is the end's
  // centre.
  constexpr int kStrips = 10;
  Random jitter(20261225);
  const double strip = bristle_width_m / kStrips;
  for (int i = 0; i < kStrips; ++i) {
    const double y = -0.5 * bristle_width_m + (i + 0.5) * strip;
    const bool middle = i == kStrips / 2 - 1 || i == kStrips / 2;
    const double length = middle ? bristles : bristles - jitter.Uniform(0.0, 0.0015);
    const float shade = static_cast<float>(jitter.Uniform(0.8, 1.2));
    render::Append(&m, TaperedBlock(length, y, strip, 0.0095, strip, 0.003,
                                    shade * Eigen::Vector3f(0.32f, 0.24f, 0.16f)));
  }
  HeldTool held = MeshToolWithTip(m, {bristles, 0, 0}, Eigen::Vector3d::UnitX());
  held.tip_length_m = bristles;
  held.end_radius_m = 0.5 * bristle_width_m;
  held.tip_is_metal = false;
  return held;
}

TriangleMesh LoadWorkshopMesh(const fs::path& dir_or_empty, const std::string& name) {
  const fs::path dir = dir_or_empty.empty() ? DefaultAssetsDir() : dir_or_empty;
  render::MeshLoadOptions mm;
  mm.scale_to_m = 0.001;
  return render::LoadMesh(dir / "utias-workshop-tools" / name / "mesh.ply", mm);
}

Assets LoadAssets(const fs::path& dir_or_empty, bool with_photos) {
  const fs::path dir = dir_or_empty.empty() ? DefaultAssetsDir() : dir_or_empty;
  Assets assets;
  for (const char* name :
       {"screwdriver", "allen-key", "file", "machinist-hammer", "rubber-mallet"}) {
    assets.clutter_meshes.push_back(LoadWorkshopMesh(dir, name));
    assets.clutter_names.emplace_back(name);
  }
  if (!with_photos) return assets;
  for (const char* name : {"basketball1.png", "rubberwhale1.png", "box.png"}) {
    const fs::path path = dir / "opencv-images" / name;
    cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) throw InputError(path.string(), "", "cannot read the background photo");
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    assets.photos.push_back(rgb);
  }
  return assets;
}

fs::path BeginDataset(const fs::path& out_dir, const std::vector<std::string>& subdirs) {
  std::error_code ec;
  if (fs::exists(out_dir, ec) && !(fs::is_directory(out_dir) && fs::is_empty(out_dir))) {
    throw InputError(out_dir.string(), "", "exists and is not an empty folder: choose a new one");
  }
  fs::path temp = out_dir.parent_path() /
                  (out_dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(temp, ec);
  std::vector<fs::path> folders = {temp};
  for (const std::string& sub : subdirs) folders.push_back(temp / sub);
  for (const fs::path& folder : folders) {
    fs::create_directories(folder, ec);
    if (ec) throw InputError(folder.string(), "", "cannot create the folder: " + ec.message());
  }
  return temp;
}

void FinishDataset(const fs::path& temp, const fs::path& out_dir) {
  std::error_code ec;
  if (fs::exists(out_dir, ec)) fs::remove(out_dir, ec);  // the empty folder
  fs::rename(temp, out_dir, ec);
  if (ec) {
    fs::remove_all(temp, ec);
    throw InputError(out_dir.string(), "",
                     "cannot move the finished dataset into place: " + ec.message());
  }
}

}  // namespace toolframe::synth::internal
