#include "toolframe/synth/flap_depth.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>

#include "toolframe/core/atomic_file.h"
#include "toolframe/render/renderer.h"
#include "toolframe/synth/random.h"
#include "toolframe/synth/scene_parts.h"
#include "toolframe/synth/sensor.h"

namespace toolframe::synth {
namespace {

namespace fs = std::filesystem;
using namespace internal;  // NOLINT(google-build-using-namespace): the scene parts
using render::DrawItem;
using render::Material;
using render::TriangleMesh;

constexpr std::uint16_t kLabelFlap = kLabelTip;       // the moving part
constexpr std::uint16_t kLabelFinger = kLabelTarget;  // the second arm's finger

void WriteDepthPng(const fs::path& path, const std::vector<float>& depth_m, int width, int height,
                   double scale_m) {
  cv::Mat image(height, width, CV_16UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float z = depth_m[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                              static_cast<std::size_t>(x)];
      image.at<std::uint16_t>(y, x) =
          z > 0 ? static_cast<std::uint16_t>(std::min(65535.0, std::round(z / scale_m))) : 0;
    }
  }
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// An organized binary PCD (x y z float, NaN for no return), camera frame.
void WritePcd(const fs::path& path, const std::vector<float>& depth_m, int width, int height,
              const render::Intrinsics& k) {
  std::ostringstream header;
  header << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
         << "TYPE F F F\nCOUNT 1 1 1\nWIDTH " << width << "\nHEIGHT " << height
         << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << width * height << "\nDATA binary\n";
  std::string data = header.str();
  const std::size_t start = data.size();
  data.resize(start + static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 12);
  std::size_t at = start;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float z = depth_m[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                              static_cast<std::size_t>(x)];
      float p[3] = {NAN, NAN, NAN};
      if (z > 0) {
        p[0] = static_cast<float>((x - k.cx_px) / k.fx_px * z);
        p[1] = static_cast<float>((y - k.cy_px) / k.fy_px * z);
        p[2] = z;
      }
      std::memcpy(&data[at], p, sizeof(p));
      at += sizeof(p);
    }
  }
  WriteFileAtomic(path, data);
}

// An oriented box: its pose in the camera frame and its half extents.
struct Box {
  Rigid3 camera_from_box;
  Eigen::Vector3d half;
};

// Points on a mesh's surface no more than `spacing` apart along each triangle's edges (vertices
// alone would miss a long handle's middle), in the mesh's frame.
std::vector<Eigen::Vector3d> SurfaceSamples(const TriangleMesh& mesh, double spacing) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Eigen::Vector3d a = mesh.positions[mesh.indices[t]].cast<double>(),
                          b = mesh.positions[mesh.indices[t + 1]].cast<double>(),
                          c = mesh.positions[mesh.indices[t + 2]].cast<double>();
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        out.push_back(a + (b - a) * (static_cast<double>(i) / n) +
                      (c - a) * (static_cast<double>(j) / n));
      }
    }
  }
  return out;
}

// True when no sample, posed by camera_from_object, comes within `margin` of any box: a clutter
// object placed there does not pass through the tool, the hand or the finger at any angle of the
// sweep (the renderer does not test collisions; a flap sweeping through a hammer is no scene).
bool ClearOf(const std::vector<Eigen::Vector3d>& samples, const Rigid3& camera_from_object,
             const std::vector<Box>& boxes, double margin) {
  for (const Box& b : boxes) {
    const Rigid3 box_from_object = b.camera_from_box.Inverse() * camera_from_object;
    for (const Eigen::Vector3d& q : samples) {
      const Eigen::Vector3d p = box_from_object * q;
      const Eigen::Vector3d outside = (p.cwiseAbs() - b.half).cwiseMax(0.0);
      if (outside.norm() < margin) return false;
    }
  }
  return true;
}

}  // namespace

void ApplyDepthNoise(int width, int height, double fx_px, double fy_px, double cx_px, double cy_px,
                     std::vector<float>* depth_m, Random& random) {
  const std::vector<float> clean = *depth_m;
  auto at = [&](int x, int y) {
    return clean[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(x)];
  };
  constexpr double kFocal = 580.0, kBaseline = 0.075, kStep = 1.0 / 8.0;  // disparity, px
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float& out = (*depth_m)[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                              static_cast<std::size_t>(x)];
      const double z = at(x, y);
      if (z <= 0) continue;
      // Depth edges: any 4-neighbour more than 3 cm nearer or farther (or no surface).
      bool edge = false;
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int n = 0; n < 4; ++n) {
        const int nx = x + dx[n], ny = y + dy[n];
        if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
        const double nz = at(nx, ny);
        edge = edge || nz <= 0 || std::abs(nz - z) > 0.03;
      }
      if (edge && random.Bernoulli(0.5)) {
        out = 0;
        continue;
      }
      // Incidence angle from the clean depth's local plane (central differences).
      if (x > 0 && y > 0 && x + 1 < width && y + 1 < height && at(x - 1, y) > 0 &&
          at(x + 1, y) > 0 && at(x, y - 1) > 0 && at(x, y + 1) > 0) {
        auto point = [&](int px, int py) {
          const double pz = at(px, py);
          return Eigen::Vector3d((px - cx_px) / fx_px * pz, (py - cy_px) / fy_px * pz, pz);
        };
        const Eigen::Vector3d n =
            (point(x + 1, y) - point(x - 1, y)).cross(point(x, y + 1) - point(x, y - 1));
        const Eigen::Vector3d ray = point(x, y).normalized();
        if (n.norm() > 0) {
          const double angle = std::acos(std::min(1.0, std::abs(n.normalized().dot(ray))));
          const double deg = angle * 180.0 / kPi;
          if (deg > 75.0 && random.Bernoulli(std::min(1.0, (deg - 75.0) / 10.0))) {
            out = 0;
            continue;
          }
        }
      }
      if (random.Bernoulli(0.003)) {
        out = 0;
        continue;
      }
      const double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
      const double noisy = z + sigma * random.Normal();
      const double disparity = std::round(kFocal * kBaseline / noisy / kStep) * kStep;
      out = disparity > 0 ? static_cast<float>(kFocal * kBaseline / disparity) : 0.0f;
    }
  }
}

std::string FlapDepthOptions::Problem() const {
  if (count < 1 || count > 1000) return "--count: must be in 1..1000";
  if (frames < 2 || frames > 100000) return "--frames: must be in 2..100000";
  if (!(fps > 0.0 && fps <= 1000.0)) return "--fps: must be in (0, 1000]";
  if (!(angle_start_deg >= -30 && angle_end_deg <= 180 && angle_start_deg < angle_end_deg)) {
    return "--angle-start-deg/--angle-end-deg: need -30 <= start < end <= 180";
  }
  for (double v : {handle_length_m, handle_width_m, flap_length_m, flap_width_m}) {
    if (!(v >= 0.01 && v <= 0.5)) return "--handle-*/--flap-*: dimensions must be in [0.01, 0.5] m";
  }
  if (!(grasp_range_deg >= 0.0 && grasp_range_deg <= 30.0))
    return "--grasp-range-deg: must be in [0, 30]";
  if (image_format != "png" && image_format != "jpg") return "--image-format: png or jpg";
  if (jpeg_quality < 1 || jpeg_quality > 100) return "--jpeg-quality: must be in 1..100";
  return "";
}

SynthSummary WriteFlapDepthDataset(const FlapDepthOptions& options, const fs::path& out_dir) {
  if (const std::string why = options.Problem(); !why.empty()) throw std::invalid_argument(why);
  const Assets assets = LoadAssets(options.assets_dir, /*with_photos=*/false);  // plain backdrop
  const render::Intrinsics k = CentredIntrinsics(640, 480, 525.0);  // a Kinect-like camera
  constexpr double kDepthScale = 0.001;
  render::Renderer renderer(k.width_px, k.height_px);
  // The wiper in its frame W: the handle a plate along x from -L to 0 (thickness 1 cm, normal
  // z), the hinge along y at x = 0 on the plate's mid-plane, the flap a 4 mm plate from the hinge
  // along x (at angle 0 it continues the handle).
  const double hl = options.handle_length_m, fl = options.flap_length_m;
  TriangleMesh handle =
      render::Transformed(render::MakeBox({hl, options.handle_width_m, 0.01}),
                          Rigid3(Eigen::Quaterniond::Identity(), {-0.5 * hl, 0, 0}));
  render::Paint(&handle, {0.15f, 0.3f, 0.7f});
  TriangleMesh flap =
      render::Transformed(render::MakeBox({fl, options.flap_width_m, 0.004}),
                          Rigid3(Eigen::Quaterniond::Identity(), {0.5 * fl + 0.002, 0, 0}));
  render::Paint(&flap, {0.85f, 0.85f, 0.2f});
  TriangleMesh finger = render::MakeSphere(0.009, 24);
  render::Append(&finger, render::Transformed(render::MakeCylinder(0.009, 0.07, 24, false),
                                              Rigid3(Eigen::Quaterniond::Identity(), {0, 0, 0})));
  render::Paint(&finger, {0.35f, 0.37f, 0.4f});
  const int handle_mesh = renderer.AddMesh(handle);
  const int flap_mesh = renderer.AddMesh(flap);
  const int finger_mesh = renderer.AddMesh(finger);
  const int hand_mesh = renderer.AddMesh(Hand());
  const int table = renderer.AddMesh(render::MakeBox({1.5, 1.0, 0.02}));
  std::vector<int> clutter;
  clutter.reserve(assets.clutter_meshes.size());
  std::vector<std::vector<Eigen::Vector3d>> clutter_samples;
  for (const TriangleMesh& m : assets.clutter_meshes) {
    clutter.push_back(renderer.AddMesh(m));
    clutter_samples.push_back(SurfaceSamples(m, 0.01));
  }

  std::vector<std::string> folders = {"depth", "color", "truth/labels"};
  if (options.write_pcd) folders.emplace_back("clouds");
  const fs::path temp = BeginDataset(out_dir, folders);
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  nlohmann::ordered_json truth_frames = nlohmann::ordered_json::array();
  SynthSummary summary;
  Random master(options.seed);
  int index = 0;
  for (int sweep = 0; sweep < options.count; ++sweep) {
    Random random(master.Next());
    const std::string grasp_id = Id("f", sweep, 3);
    // The hand grips the handle 4 cm from its free end (x_W = -L + 0.04 at the hand's
    // (0, 0, 0.045)), the handle along x_H, turned about it by the grasp angle.
    const double grasp_angle = random.Uniform(-1, 1) * options.grasp_range_deg * kDeg;
    const Rigid3 hand_from_wiper(Aa(grasp_angle, Eigen::Vector3d::UnitX()),
                                 Eigen::Vector3d(hl - 0.04, 0, 0.045));
    // The camera faces the handle's plane from 0.4-0.55 m (within 20 degrees), so the flap turns
    // edge-on near 90 degrees.
    const double distance = random.Uniform(0.4, 0.55);
    const Eigen::Matrix3d face = Aa(random.Uniform(-20, 20) * kDeg, Eigen::Vector3d::UnitX()) *
                                 Aa(random.Uniform(-20, 20) * kDeg, Eigen::Vector3d::UnitY()) *
                                 Aa(random.Uniform(0, 2 * kPi), Eigen::Vector3d::UnitZ());
    // camera_from_wiper: the wiper's z towards the camera (-z of the camera), the hinge near the
    // image centre.
    const Eigen::Matrix3d flip = Aa(kPi, Eigen::Vector3d::UnitX());
    const Rigid3 camera_from_wiper(
        face * flip,
        Eigen::Vector3d(random.Uniform(-0.05, 0.05), random.Uniform(-0.04, 0.04), distance));
    const Rigid3 camera_from_hand = camera_from_wiper * hand_from_wiper.Inverse();
    const double l2 = random.Uniform(0.5, 0.8) * fl;  // contact distance from the hinge
    const Rigid3 camera_from_table(Aa(random.Uniform(-0.3, 0.3), Eigen::Vector3d::UnitX()),
                                   Eigen::Vector3d(0, 0, distance + random.Uniform(0.25, 0.5)));
    std::vector<DrawItem> scene;
    Material wood;
    wood.diffuse_rgb = {0.5f, 0.38f, 0.25f};
    wood.use_vertex_colors = false;
    scene.push_back({table, camera_from_table, wood, kLabelClutter});
    // What the clutter must keep clear of over the whole sweep: the handle, the flap at every
    // 5 degrees with the finger behind it, and the hand.
    std::vector<Box> keep_clear = {
        {camera_from_wiper * Rigid3(Eigen::Quaterniond::Identity(), {-0.5 * hl, 0, 0}),
         {0.5 * hl, 0.5 * options.handle_width_m, 0.005}},
        {camera_from_hand * Rigid3(Eigen::Quaterniond::Identity(), {0, 0, -0.0525}),
         {0.05, 0.05, 0.1475}}};
    const double a0 = std::min(options.angle_start_deg, options.angle_end_deg),
                 a1 = std::max(options.angle_start_deg, options.angle_end_deg);
    for (double a = a0;; a = std::min(a1, a + 5.0)) {
      const Rigid3 camera_from_flap =
          camera_from_wiper *
          Rigid3(Aa(-a * kDeg, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());
      keep_clear.push_back(
          {camera_from_flap * Rigid3(Eigen::Quaterniond::Identity(), {0.5 * fl + 0.002, 0, -0.038}),
           {0.5 * fl, 0.5 * options.flap_width_m, 0.042}});
      if (a >= a1) break;
    }
    for (int c = 0; c < random.Integer(1, 3); ++c) {
      Material m;
      m.diffuse_rgb = Eigen::Vector3f::Constant(static_cast<float>(random.Uniform(0.3, 0.8)));
      m.use_vertex_colors = false;
      // Redrawn (up to 20 times, else left out) while it would pass through the tool.
      for (int attempt = 0; attempt < 20; ++attempt) {
        const std::size_t mesh =
            static_cast<std::size_t>(random.Integer(0, static_cast<int>(clutter.size()) - 1));
        const Rigid3 pose(Eigen::Quaterniond(random.Rotation()),
                          Eigen::Vector3d(random.Uniform(-0.25, 0.25), random.Uniform(-0.2, 0.2),
                                          distance + random.Uniform(0.1, 0.2)));
        if (!ClearOf(clutter_samples[mesh], pose, keep_clear, 0.02)) continue;
        scene.push_back(
            {clutter[mesh], pose, m, static_cast<std::uint16_t>(kLabelClutter + 1 + c)});
        break;
      }
    }
    render::Lighting lighting;
    lighting.ambient_rgb = Eigen::Vector3f::Constant(static_cast<float>(random.Uniform(0.2, 0.35)));
    lighting.lights = {
        render::Light{Eigen::Vector3d(random.Uniform(-0.5, 0.5), -0.6, -1.0), true,
                      Eigen::Vector3f::Constant(static_cast<float>(random.Uniform(0.5, 0.8)))}};
    renderer.SetBackground(Eigen::Vector3f(0.2f, 0.2f, 0.22f));
    const SensorEffects effects = DrawSensorEffects(random);
    // The flap turns by -angle about y_W: the right-handed axis of angle_rad is -y_W.
    const Eigen::Vector3d hinge_axis = -camera_from_wiper.RotationMatrix().col(1);
    const Eigen::Vector3d hinge_point = camera_from_wiper.translation;

    for (int f = 0; f < options.frames; ++f, ++index) {
      const double s = static_cast<double>(f) / (options.frames - 1);
      const double angle =
          (options.angle_start_deg + s * (options.angle_end_deg - options.angle_start_deg)) * kDeg;
      // The flap turns about y_W by -angle (towards the camera side, +z_W).
      const Rigid3 wiper_from_flap(Aa(-angle, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero());
      const Rigid3 camera_from_flap = camera_from_wiper * wiper_from_flap;
      // The finger pushes the flap's back face at l2 from the hinge; its cylinder points away from
      // the flap along the flap's -z.
      const Eigen::Vector3d contact_in_flap(l2, 0, -0.002);
      const Eigen::Vector3d contact = camera_from_flap * contact_in_flap;
      const Eigen::Vector3d flap_normal = camera_from_flap.RotationMatrix().col(2);
      const Rigid3 camera_from_finger(
          camera_from_flap.RotationMatrix() * Aa(kPi, Eigen::Vector3d::UnitX()),
          camera_from_flap * Eigen::Vector3d(l2, 0, -0.011));
      const Eigen::Vector3d effector = camera_from_flap * Eigen::Vector3d(l2, 0, -0.08);
      std::vector<DrawItem> items = scene;
      items.push_back({handle_mesh, camera_from_wiper, Material{}, kLabelToolBody});
      items.push_back({flap_mesh, camera_from_flap, Material{}, kLabelFlap});
      items.push_back({finger_mesh, camera_from_finger, Material{}, kLabelFinger});
      items.push_back({hand_mesh, camera_from_hand, Material{}, kLabelHand});
      render::RenderedView view = renderer.Render(k, items, lighting);
      if (options.noise)
        ApplyDepthNoise(k.width_px, k.height_px, k.fx_px, k.fy_px, k.cx_px, k.cy_px, &view.depth_m,
                        random);
      // Visible flap: at least 10 % of its face-on area in pixels with a depth return (edge-on it
      // is a 4 mm sliver seen at grazing angles, which the sensor model drops).
      int flap_pixels = 0;
      for (std::size_t i = 0; i < view.labels.size(); ++i) {
        flap_pixels += view.labels[i] == kLabelFlap && view.depth_m[i] > 0 ? 1 : 0;
      }
      ApplySensorEffects(effects, k.width_px, k.height_px, &view.rgb, random);
      const std::string id = Id("", index, 5);
      const std::string depth_file = "depth/" + id + ".png";
      const std::string color_file = "color/" + id + "." + options.image_format;
      const std::string label_file = "truth/labels/" + id + ".png";
      WriteDepthPng(temp / depth_file, view.depth_m, k.width_px, k.height_px, kDepthScale);
      WriteImage(temp / color_file, view.rgb, k.width_px, k.height_px, options.jpeg_quality);
      WriteLabels(temp / label_file, view.labels, k.width_px, k.height_px);
      nlohmann::ordered_json files = {{"depth", depth_file}, {"color", color_file}};
      if (options.write_pcd) {
        const std::string cloud_file = "clouds/" + id + ".pcd";
        WritePcd(temp / cloud_file, view.depth_m, k.width_px, k.height_px, k);
        files["cloud"] = cloud_file;
      }
      nlohmann::ordered_json frame;
      frame["id"] = id;
      frame["timestamp_ns"] = static_cast<std::int64_t>(std::llround(index * 1e9 / options.fps));
      frame["sensor"] = "rgbd";
      frame["grasp"] = grasp_id;
      frame["files"] = files;
      frame["camera_from_hand"] = Matrix(camera_from_hand);
      frame["contact_in_camera"] = Vector(contact);
      frame["effector_in_camera"] = Vector(effector);
      frames.push_back(frame);
      const double flap_area_px =
          options.flap_length_m * options.flap_width_m * k.fx_px * k.fy_px / (distance * distance);
      const bool flap_visible = flap_pixels > 0.1 * flap_area_px;
      nlohmann::ordered_json t;
      t["id"] = id;
      t["tip_visible"] = false;  // no tool tip in this scene: the hinge is the truth
      t["hinge"] = {{"axis_in_camera", Vector(hinge_axis)},
                    {"point_in_camera", Vector(hinge_point)},
                    {"angle_rad", angle}};
      t["flap_normal_in_camera"] = Vector(flap_normal);
      t["flap_visible"] = flap_visible;
      t["l1_m"] =
          (effector - hinge_point - hinge_axis.dot(effector - hinge_point) * hinge_axis).norm();
      t["l2_m"] = l2;
      t["label_files"] = {{"color", label_file}};
      truth_frames.push_back(t);
      ++summary.frames;
      summary.visible += flap_visible ? 1 : 0;
    }
  }
  nlohmann::ordered_json manifest = ManifestHeader(
      options.name.empty() ? "flap-depth-seed" + std::to_string(options.seed) : options.name,
      "Synthetic RGB-D sweeps of a finger flipping a wiper's flap about its hinge (toolframe "
      "synth flap-depth, seed " +
          std::to_string(options.seed) + ").");
  manifest["tool"] = {{"name", "wiper"}};
  manifest["sensors"] = {{"rgbd",
                          {{"type", "rgbd"},
                           {"intrinsics",
                            {{"width", k.width_px},
                             {"height", k.height_px},
                             {"fx", k.fx_px},
                             {"fy", k.fy_px},
                             {"cx", k.cx_px},
                             {"cy", k.cy_px}}},
                           {"depth_scale_m", kDepthScale}}}};
  manifest["frames"] = frames;
  nlohmann::ordered_json truth;
  truth["format"] = "toolframe.truth/1";
  truth["frames"] = truth_frames;
  WriteManifestAndTruth(temp, manifest, truth);
  FinishDataset(temp, out_dir);
  return summary;
}

}  // namespace toolframe::synth
