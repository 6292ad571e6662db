#include "toolframe/synth/stereo_tip.h"

#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "toolframe/camera/calibration_io.h"
#include "toolframe/camera/stereo.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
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

// One camera of the raw rig: its calibration, the pinhole canvas actually rendered (same focal
// length, wide enough for every ray the distorted image sees) and the map from the distorted image
// to the canvas.
struct Lens {
  camera::PinholeCamera camera;
  render::Intrinsics canvas;
  cv::Mat map_x, map_y;  // CV_32F, image size: where each distorted pixel samples the canvas
};

// The ideal (undistorted) normalised coordinates of every pixel of `camera`, row-major.
std::vector<cv::Point2f> UndistortedGrid(const camera::PinholeCamera& camera) {
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(camera.width_px) *
                 static_cast<std::size_t>(camera.height_px));
  for (int y = 0; y < camera.height_px; ++y) {
    for (int x = 0; x < camera.width_px; ++x)
      pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  const cv::Matx33d k(camera.fx_px, 0, camera.cx_px, 0, camera.fy_px, camera.cy_px, 0, 0, 1);
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(
      pixels, normalised, k, camera.distortion, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  return normalised;
}

// Lenses for both cameras, sharing one canvas size (the renderer's).
std::pair<Lens, Lens> MakeLenses(const camera::PinholeCamera& left,
                                 const camera::PinholeCamera& right) {
  std::pair<Lens, Lens> lenses;
  const camera::PinholeCamera* cameras[2] = {&left, &right};
  Lens* out[2] = {&lenses.first, &lenses.second};
  std::vector<cv::Point2f> grids[2];
  double lo_u[2], lo_v[2], width = 0, height = 0;
  for (int i = 0; i < 2; ++i) {
    grids[i] = UndistortedGrid(*cameras[i]);
    double min_u = 1e9, max_u = -1e9, min_v = 1e9, max_v = -1e9;
    for (const cv::Point2f& p : grids[i]) {
      const double u = cameras[i]->fx_px * p.x + cameras[i]->cx_px;
      const double v = cameras[i]->fy_px * p.y + cameras[i]->cy_px;
      min_u = std::min(min_u, u);
      max_u = std::max(max_u, u);
      min_v = std::min(min_v, v);
      max_v = std::max(max_v, v);
    }
    lo_u[i] = min_u - 3;  // a 3 px border for the bilinear interpolation
    lo_v[i] = min_v - 3;
    width = std::max(width, max_u - min_u + 7);
    height = std::max(height, max_v - min_v + 7);
  }
  for (int i = 0; i < 2; ++i) {
    Lens& lens = *out[i];
    lens.camera = *cameras[i];
    lens.canvas.width_px = static_cast<int>(std::ceil(width));
    lens.canvas.height_px = static_cast<int>(std::ceil(height));
    lens.canvas.fx_px = cameras[i]->fx_px;
    lens.canvas.fy_px = cameras[i]->fy_px;
    lens.canvas.cx_px = cameras[i]->cx_px - lo_u[i];
    lens.canvas.cy_px = cameras[i]->cy_px - lo_v[i];
    lens.map_x.create(cameras[i]->height_px, cameras[i]->width_px, CV_32F);
    lens.map_y.create(cameras[i]->height_px, cameras[i]->width_px, CV_32F);
    for (int y = 0; y < cameras[i]->height_px; ++y) {
      for (int x = 0; x < cameras[i]->width_px; ++x) {
        const cv::Point2f& p =
            grids[i][static_cast<std::size_t>(y) * static_cast<std::size_t>(cameras[i]->width_px) +
                     static_cast<std::size_t>(x)];
        lens.map_x.at<float>(y, x) =
            static_cast<float>(lens.canvas.fx_px * p.x + lens.canvas.cx_px);
        lens.map_y.at<float>(y, x) =
            static_cast<float>(lens.canvas.fy_px * p.y + lens.canvas.cy_px);
      }
    }
  }
  return lenses;
}

// The rendered canvas seen through the lens: colour bilinear, labels nearest.
render::RenderedView Distort(const render::RenderedView& canvas, const Lens& lens) {
  cv::Mat rgb(canvas.height, canvas.width, CV_8UC3, const_cast<std::uint8_t*>(canvas.rgb.data()));
  cv::Mat labels(canvas.height, canvas.width, CV_16UC1,
                 const_cast<std::uint16_t*>(canvas.labels.data()));
  cv::Mat rgb_out, labels_out;
  cv::remap(rgb, rgb_out, lens.map_x, lens.map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::remap(labels, labels_out, lens.map_x, lens.map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  render::RenderedView view;
  view.width = lens.camera.width_px;
  view.height = lens.camera.height_px;
  view.rgb.assign(rgb_out.data, rgb_out.data + rgb_out.total() * 3);
  view.labels.assign(labels_out.ptr<std::uint16_t>(),
                     labels_out.ptr<std::uint16_t>() + labels_out.total());
  return view;
}

}  // namespace

std::filesystem::path DefaultAssetsDir() {
  return fs::path(TOOLFRAME_SOURCE_DIR) / "datasets" / "third_party";
}

std::string StereoTipOptions::Problem() const {
  if (count < 1 || count > 100000) return "--count: must be in 1..100000";
  if (views_per_grasp < 1 || views_per_grasp > 100) return "--views-per-grasp: must be in 1..100";
  if (!(negatives >= 0.0 && negatives <= 1.0)) return "--negatives: must be in [0, 1]";
  if (!(grasp_range_deg >= 0.0 && grasp_range_deg <= 30.0)) {
    return "--grasp-range-deg: must be in [0, 30]";
  }
  if (!(grasp_jitter_m >= 0.0 && grasp_jitter_m <= 0.02))
    return "--grasp-jitter-m: must be in [0, 0.02]";
  if (std::string why = CheckCamera(width_px, height_px, focal_px); !why.empty()) return why;
  if (tool != "drill" && tool != "screwdriver" && tool != "pencil" && tool != "mesh") {
    return "--tool: drill, screwdriver, pencil or mesh";
  }
  if (tool == "mesh" && tool_mesh.empty()) return "--tool-mesh: required with --tool mesh";
  if (!(tool_mesh_scale_to_m > 0.0 && tool_mesh_scale_to_m <= 1.0)) {
    return "--tool-mesh-scale: must be in (0, 1]";
  }
  if (!(baseline_m > 0.005 && baseline_m < 2.0)) return "--baseline-m: must be in (0.005, 2)";
  if (!(bit_length_m >= 0.01 && bit_length_m <= 0.3))
    return "--bit-length-m: must be in [0.01, 0.3]";
  if (!(bit_diameter_m >= 0.001 && bit_diameter_m <= 0.025 && bit_diameter_m < bit_length_m)) {
    return "--bit-diameter-m: must be in [0.001, 0.025] and below the length";
  }
  return CheckImageFormatAndClutter(image_format, jpeg_quality, clutter_min, clutter_max);
}

SynthSummary WriteStereoTipDataset(const StereoTipOptions& options, const fs::path& out_dir) {
  if (const std::string why = options.Problem(); !why.empty()) throw std::invalid_argument(why);
  const Assets loaded = LoadAssets(options.assets_dir);
  const std::vector<TriangleMesh>& clutter_meshes = loaded.clutter_meshes;
  const std::vector<cv::Mat>& photos = loaded.photos;

  // The rig: rectified, identical intrinsics, the right camera `baseline` along +x of the left;
  // or raw (see StereoTipOptions::raw), drawn from its own stream so the scenes stay the same.
  const render::Intrinsics k =
      CentredIntrinsics(options.width_px, options.height_px, options.focal_px);
  Rigid3 right_from_left = Translation({-options.baseline_m, 0, 0});
  camera::StereoCalibration calibration;
  calibration.left = calibration.right = ToPinhole(k);
  calibration.rectified = !options.raw;
  std::optional<std::pair<Lens, Lens>> lenses;
  if (options.raw) {
    Random rig(options.seed ^ 0x5ee5ee5ee5ee5eeULL);
    for (camera::PinholeCamera* c : {&calibration.left, &calibration.right}) {
      c->distortion = {rig.Uniform(-0.2, -0.05), rig.Uniform(0.0, 0.1), rig.Uniform(-1e-3, 1e-3),
                       rig.Uniform(-1e-3, 1e-3), 0.0};
    }
    calibration.right.fx_px *= rig.Uniform(0.99, 1.01);
    calibration.right.fy_px = calibration.right.fx_px * rig.Uniform(0.998, 1.002);
    calibration.right.cx_px += rig.Uniform(-4, 4);
    calibration.right.cy_px += rig.Uniform(-4, 4);
    const Eigen::Matrix3d turn = Aa(rig.Uniform(-0.5, 0.5) * kDeg, Eigen::Vector3d::UnitX()) *
                                 Aa(rig.Uniform(-0.5, 0.5) * kDeg, Eigen::Vector3d::UnitY()) *
                                 Aa(rig.Uniform(-0.5, 0.5) * kDeg, Eigen::Vector3d::UnitZ());
    right_from_left = Rigid3(turn, Eigen::Vector3d(-options.baseline_m, rig.Uniform(-0.002, 0.002),
                                                   rig.Uniform(-0.002, 0.002)));
    lenses = MakeLenses(calibration.left, calibration.right);
  }
  calibration.right_from_left = right_from_left;
  if (const auto why = calibration.Check()) throw std::logic_error("synth rig: " + *why);
  const render::Intrinsics canvas_left = lenses ? lenses->first.canvas : k;
  const render::Intrinsics canvas_right = lenses ? lenses->second.canvas : k;

  HeldTool held;
  if (options.tool == "drill") {
    held = DrillTool(options.bit_length_m, options.bit_diameter_m);
  } else if (options.tool == "screwdriver") {
    held = ScrewdriverTool(options.bit_length_m, options.bit_diameter_m);
  } else if (options.tool == "pencil") {
    held = PencilTool(0.17, 0.0074);
  } else {
    render::MeshLoadOptions load;
    load.scale_to_m = options.tool_mesh_scale_to_m;
    held = MeshToolWithTip(render::LoadMesh(options.tool_mesh, load), options.tip_in_mesh_m,
                           options.axis_in_mesh);
  }
  if (held.tip_part.indices.empty() || held.body.indices.empty()) {
    throw std::invalid_argument("--tip-in-mesh: no triangles near the tip, or none away from it");
  }
  render::Renderer renderer(canvas_left.width_px, canvas_left.height_px);
  const int drill_body = renderer.AddMesh(held.body);
  const int drill_bit = renderer.AddMesh(held.tip_part);
  const int hand = renderer.AddMesh(Hand());
  const int target_disk = renderer.AddMesh(render::MakeDisk(0.015, 48));
  const int target_block = renderer.AddMesh(render::MakeBox({0.07, 0.07, 0.04}));
  const int occluder = renderer.AddMesh(render::MakeBox({0.05, 0.05, 0.01}));
  std::vector<int> clutter;
  clutter.reserve(clutter_meshes.size() + 3);
  for (const TriangleMesh& m : clutter_meshes) clutter.push_back(renderer.AddMesh(m));
  clutter.push_back(renderer.AddMesh(render::MakeSphere(0.04, 32)));
  clutter.push_back(renderer.AddMesh(render::MakeCylinder(0.03, 0.12, 32)));
  clutter.push_back(renderer.AddMesh(render::MakeBox({0.1, 0.06, 0.04})));
  const Backdrops backdrops = AddBackdrops(&renderer, photos);

  const fs::path temp = BeginDataset(out_dir, {"left", "right", "calib", "truth/labels"});

  camera::WriteStereoCalibration(temp / "calib" / "stereo.yaml", calibration);

  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  nlohmann::ordered_json truth_frames = nlohmann::ordered_json::array();
  nlohmann::ordered_json grasps = nlohmann::ordered_json::object();
  SynthSummary summary;
  Random master(options.seed);
  for (int trial = 0; trial < options.count; ++trial) {
    Random random(master.Next());  // one stream per trial: a trial's content does not depend on
                                   // how many numbers earlier trials drew
    const std::string grasp_id = Id("g", trial, 4);
    const double grasp_angle = random.Uniform(-1.0, 1.0) * options.grasp_range_deg * kDeg;
    const Eigen::Vector3d jitter(random.Uniform(-1, 1), random.Uniform(-1, 1),
                                 random.Uniform(-1, 1));
    const Rigid3 hand_from_drill = HandFromTool(held, grasp_angle, options.grasp_jitter_m * jitter);
    const Rigid3 hand_from_tip = hand_from_drill * held.tool_from_tip;
    grasps[grasp_id] = {{"hand_from_tip", Matrix(hand_from_tip)}};
    // Negative kind for this trial: 0 none, 1 no bit, 2 occluded tip, 3 tip out of view.
    const int negative = random.Bernoulli(options.negatives) ? random.Integer(1, 3) : 0;

    for (int view = 0; view < options.views_per_grasp; ++view) {
      const int index = trial * options.views_per_grasp + view;
      const std::string id = Id("", index, 4);
      // Where the tip is and where it points, in the left camera: mostly across the view (paper
      // 1 shows the drill from the side), 0.45-0.75 m away.
      const double z = random.Uniform(0.45, 0.75);
      Eigen::Vector3d tip_in_camera(random.Uniform(-0.25, 0.25) * z, random.Uniform(-0.2, 0.2) * z,
                                    z);
      if (negative == 3) {  // beyond the left or right image border by 10-60 % of the width
        const double side = random.Bernoulli(0.5) ? 1.0 : -1.0;
        tip_in_camera.x() = side * z * (0.5 * k.width_px / k.fx_px) * random.Uniform(1.1, 1.6);
      }
      const double azimuth = random.Uniform(0, 2 * kPi);
      const double elevation = random.Uniform(-35, 35) * kDeg;  // out of the image plane
      const Eigen::Vector3d axis_in_camera(std::cos(elevation) * std::cos(azimuth),
                                           std::cos(elevation) * std::sin(azimuth),
                                           std::sin(elevation));
      // camera_from_tip: z along the axis, a random roll about it.
      const Eigen::Vector3d helper =
          std::abs(axis_in_camera.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d x_axis = helper.cross(axis_in_camera).normalized();
      Eigen::Matrix3d r;
      r.col(0) = x_axis;
      r.col(1) = axis_in_camera.cross(x_axis);
      r.col(2) = axis_in_camera;
      r = r * Aa(random.Uniform(0, 2 * kPi), Eigen::Vector3d::UnitZ());
      const Rigid3 camera_from_tip(r, tip_in_camera);
      const Rigid3 camera_from_hand = camera_from_tip * hand_from_tip.Inverse();
      const Rigid3 camera_from_drill = camera_from_hand * hand_from_drill;

      // The target: a red disk on a block 2-5 cm ahead of the tip along the axis, facing it.
      const Eigen::Vector3d target_in_camera =
          tip_in_camera + random.Uniform(0.02, 0.05) * axis_in_camera +
          0.004 * Eigen::Vector3d(random.Uniform(-1, 1), random.Uniform(-1, 1), 0);
      Eigen::Matrix3d target_r;  // disk normal (+z of the disk) towards the tip: -axis
      target_r.col(2) = -axis_in_camera;
      target_r.col(0) = x_axis;
      target_r.col(1) = target_r.col(2).cross(x_axis);
      const Rigid3 camera_from_disk(target_r, target_in_camera);
      const Rigid3 camera_from_block = camera_from_disk * Translation({0, 0, -0.0201});

      Material drill_material;
      drill_material.specular = 0.25f;
      Material metal;
      metal.specular = 0.6f;
      metal.shininess = 64.0f;
      Material red;
      red.diffuse_rgb = {0.85f, 0.05f, 0.04f};
      red.use_vertex_colors = false;
      Material block_material;
      block_material.diffuse_rgb = Eigen::Vector3f(static_cast<float>(random.Uniform(0.3, 0.8)),
                                                   static_cast<float>(random.Uniform(0.3, 0.8)),
                                                   static_cast<float>(random.Uniform(0.3, 0.8)));
      block_material.use_vertex_colors = false;
      std::vector<DrawItem> items = {
          {drill_body, camera_from_drill, drill_material, kLabelToolBody},
          {hand, camera_from_hand, Material{}, kLabelHand},
          {target_disk, camera_from_disk, red, kLabelTarget},
          {target_block, camera_from_block, block_material, kLabelTarget}};
      if (negative != 1) items.push_back({drill_bit, camera_from_drill, metal, kLabelTip});
      std::uint16_t next_label = kLabelClutter;
      if (negative == 2) {  // a plate between the camera and the tip, 3-8 cm in front of it
        const Rigid3 camera_from_occluder(
            Eigen::Quaterniond(random.Rotation()),
            tip_in_camera * (1.0 - random.Uniform(0.03, 0.08) / tip_in_camera.norm()));
        Material grey;
        grey.diffuse_rgb = {0.5f, 0.5f, 0.5f};
        grey.use_vertex_colors = false;
        items.push_back({occluder, camera_from_occluder, grey, next_label++});
      }
      const int clutter_count = random.Integer(options.clutter_min, options.clutter_max);
      for (int c = 0; c < clutter_count; ++c) {
        const int mesh = clutter[static_cast<std::size_t>(
            random.Integer(0, static_cast<int>(clutter.size()) - 1))];
        const double cz = random.Uniform(z + 0.15, z + 0.6);
        const Eigen::Vector3d position(random.Uniform(-0.4, 0.4) * cz,
                                       random.Uniform(-0.3, 0.3) * cz, cz);
        const Material m = RandomMaterial(random, 0.15, 0.9, 0.5);
        items.push_back(
            {mesh, Rigid3(Eigen::Quaterniond(random.Rotation()), position), m, next_label++});
      }
      // A photo on a wall behind the clutter (10-70 cm behind its farthest); the same photo as a
      // screen backdrop wherever the wall does not reach (a tilted wall's corner, a raw canvas).
      items.push_back(BackdropItem(backdrops, random, k, z + 0.7));
      const render::Lighting lighting = RandomLighting(random, 0.12, 0.35, 3);
      renderer.SetBackground(Crop(photos[static_cast<std::size_t>(random.Integer(0, 2))], random,
                                  canvas_left.width_px, canvas_left.height_px));
      render::RenderedView left = renderer.Render(canvas_left, items, lighting);
      std::vector<DrawItem> right_items = items;
      for (DrawItem& item : right_items)
        item.camera_from_object = right_from_left * item.camera_from_object;
      render::RenderedView right = renderer.Render(canvas_right, right_items, lighting);

      const Eigen::Vector3d tip_in_right = right_from_left * tip_in_camera;
      // tip_px through the calibration's own model (distortion included); visibility on the
      // rendered canvases, and inside the final images.
      const Eigen::Vector2d tip_left = calibration.left.Project(tip_in_camera);
      const Eigen::Vector2d tip_right = calibration.right.Project(tip_in_right);
      auto canvas_px = [](const render::Intrinsics& c, const Eigen::Vector3d& x) {
        return Eigen::Vector2d(c.fx_px * x.x() / x.z() + c.cx_px,
                               c.fy_px * x.y() / x.z() + c.cy_px);
      };
      auto inside = [&](const Eigen::Vector2d& px) {
        return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < k.width_px - 0.5 &&
               px.y() < k.height_px - 0.5;
      };
      const bool visible =
          negative != 1 && inside(tip_left) && inside(tip_right) &&
          TipSeen(left, canvas_px(canvas_left, tip_in_camera), tip_in_camera.z(), kLabelTip) &&
          TipSeen(right, canvas_px(canvas_right, tip_in_right), tip_in_right.z(), kLabelTip);
      if (lenses) {
        left = Distort(left, lenses->first);
        right = Distort(right, lenses->second);
      }

      const SensorEffects effects = DrawSensorEffects(random);
      ApplySensorEffects(effects, k.width_px, k.height_px, &left.rgb, random);
      ApplySensorEffects(effects, k.width_px, k.height_px, &right.rgb, random);
      const std::string left_file = "left/" + id + "." + options.image_format;
      const std::string right_file = "right/" + id + "." + options.image_format;
      WriteImage(temp / left_file, left.rgb, k.width_px, k.height_px, options.jpeg_quality);
      WriteImage(temp / right_file, right.rgb, k.width_px, k.height_px, options.jpeg_quality);
      const std::string left_labels = "truth/labels/" + id + "_left.png";
      const std::string right_labels = "truth/labels/" + id + "_right.png";
      WriteLabels(temp / left_labels, left.labels, k.width_px, k.height_px);
      WriteLabels(temp / right_labels, right.labels, k.width_px, k.height_px);

      nlohmann::ordered_json frame;
      frame["id"] = id;
      frame["timestamp_ns"] = static_cast<std::int64_t>(index) * 1000000000LL;
      frame["sensor"] = "stereo";
      frame["grasp"] = grasp_id;
      frame["files"] = {{"left", left_file}, {"right", right_file}};
      frame["camera_from_hand"] = Matrix(camera_from_hand);
      frame["target_in_camera"] = Vector(target_in_camera);
      frames.push_back(frame);

      nlohmann::ordered_json t;
      t["id"] = id;
      t["tip_visible"] = visible;
      t["tip_in_camera"] = Vector(tip_in_camera);
      t["axis_in_camera"] = Vector(axis_in_camera);
      t["tip_px"] = {{"left", {tip_left.x(), tip_left.y()}},
                     {"right", {tip_right.x(), tip_right.y()}}};
      static const char* kNegatives[] = {"", "no bit", "tip occluded", "tip out of view"};
      if (negative != 0) t["negative"] = kNegatives[negative];
      // Extension of the truth contract: the instance labels of each view (16-bit PNG, Label).
      t["label_files"] = {{"left", left_labels}, {"right", right_labels}};
      truth_frames.push_back(t);
      ++summary.frames;
      summary.visible += visible ? 1 : 0;
    }
  }

  nlohmann::ordered_json manifest = ManifestHeader(
      options.name.empty() ? "stereo-tip-seed" + std::to_string(options.seed) : options.name,
      "Synthetic stereo pairs of a hand holding a " + options.tool +
          " (toolframe synth stereo-tip, seed " + std::to_string(options.seed) +
          "): rectified rig, clutter, real photos as background.");
  manifest["tool"] = {
      {"name", options.tool == "mesh" ? options.tool_mesh.stem().string() : options.tool}};
  if (held.tip_length_m > 0) {
    manifest["tool"]["tip_length_m"] = held.tip_length_m;
    manifest["tool"]["tip_diameter_m"] = held.tip_diameter_m;
  }
  // The robot hand's body (toolframe's robot.hand_shapes extension): the detector drops its
  // matched points and knows that a bit running into it is partly hidden (check i at the hand).
  manifest["robot"]["hand_shapes"] = HandShapesJson();
  manifest["sensors"] = {{"stereo", {{"type", "stereo"}, {"calibration", "calib/stereo.yaml"}}}};
  manifest["frames"] = frames;
  nlohmann::ordered_json truth;
  truth["format"] = "toolframe.truth/1";
  truth["grasps"] = grasps;
  if (held.tip_length_m > 0) {
    truth["tip"] = {{"length_m", held.tip_length_m}, {"diameter_m", held.tip_diameter_m}};
  }
  truth["frames"] = truth_frames;
  WriteManifestAndTruth(temp, manifest, truth);

  FinishDataset(temp, out_dir);
  return summary;
}

}  // namespace toolframe::synth
