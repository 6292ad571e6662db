#include "toolframe/synth/motion_tip.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "toolframe/camera/calibration_io.h"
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

}  // namespace

std::string MotionTipOptions::Problem() const {
  if (count < 0 || count > 10000) return "--count: must be in 0..10000";
  if (demonstrations < 0 || demonstrations > 10000) return "--demonstrations: must be in 0..10000";
  if (count + demonstrations < 1)
    return "--count: need at least one sequence (or --demonstrations)";
  if (frames < 2 || frames > 100000) return "--frames: must be in 2..100000";
  if (!(fps > 0.0 && fps <= 1000.0)) return "--fps: must be in (0, 1000]";
  static const char* kTools[] = {
      "drill",     "pencil",           "flat-screwdriver", "screwdriver",     "file",
      "allen-key", "machinist-hammer", "rubber-mallet",    "nut-screwdriver", "flat-brush"};
  if (std::find(std::begin(kTools), std::end(kTools), tool) == std::end(kTools)) {
    return "--tool: one of drill, pencil, flat-screwdriver, screwdriver, file, allen-key, "
           "machinist-hammer, rubber-mallet, nut-screwdriver, flat-brush";
  }
  if (!(grasp_range_deg >= 0.0 && grasp_range_deg <= 30.0))
    return "--grasp-range-deg: must be in [0, 30]";
  if (std::string why = CheckCamera(width_px, height_px, focal_px); !why.empty()) return why;
  if (!(camera_orbit_deg >= 0.0 && camera_orbit_deg <= 45.0)) {
    return "--camera-orbit-deg: must be in [0, 45]";
  }
  if (!(rotation_amplitude_deg >= 0.0 && rotation_amplitude_deg <= 90.0)) {
    return "--rotation-amplitude-deg: must be in [0, 90]";
  }
  return CheckImageFormatAndClutter(image_format, jpeg_quality, clutter_min, clutter_max);
}

SynthSummary WriteMotionTipDataset(const MotionTipOptions& options, const fs::path& out_dir) {
  if (const std::string why = options.Problem(); !why.empty()) throw std::invalid_argument(why);
  const Assets assets = LoadAssets(options.assets_dir);
  HeldTool held = options.tool == "pencil"             ? PencilTool(0.17, 0.0074)
                  : options.tool == "flat-screwdriver" ? ScrewdriverTool(0.1, 0.006)
                  : options.tool == "flat-brush"       ? FlatBrushTool(0.025)
                                                       : DrillTool(0.07, 0.006);
  for (std::size_t i = 0; i < assets.clutter_names.size(); ++i) {
    if (assets.clutter_names[i] == options.tool) {
      held = MeshTool(assets.clutter_meshes[i],
                      options.tool == "machinist-hammer" || options.tool == "rubber-mallet");
    }
  }
  // The held-out tools (flat-brush above, nut-screwdriver here) were added after the detector's
  // development, to measure it on tools it was never tuned on; they are no clutter, so that the
  // other tools' datasets stay as they were.
  if (options.tool == "nut-screwdriver")
    held = MeshTool(LoadWorkshopMesh(options.assets_dir, "nut-screwdriver"), false);
  const render::Intrinsics k =
      CentredIntrinsics(options.width_px, options.height_px, options.focal_px);
  render::Renderer renderer(k.width_px, k.height_px);
  const int body = renderer.AddMesh(held.body);
  const int tip_part = renderer.AddMesh(held.tip_part);
  const int hand = renderer.AddMesh(Hand());
  const int human_hand = renderer.AddMesh(HumanHand());
  std::vector<int> clutter;
  clutter.reserve(assets.clutter_meshes.size() + 2);
  for (const TriangleMesh& m : assets.clutter_meshes) clutter.push_back(renderer.AddMesh(m));
  clutter.push_back(renderer.AddMesh(render::MakeSphere(0.04, 32)));
  clutter.push_back(renderer.AddMesh(render::MakeBox({0.1, 0.06, 0.04})));
  const Backdrops backdrops = AddBackdrops(&renderer, assets.photos);

  const fs::path temp = BeginDataset(out_dir, {"images", "calib", "truth/labels"});
  camera::WriteMonoCalibration(temp / "calib" / "camera.yaml", ToPinhole(k));

  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  nlohmann::ordered_json truth_frames = nlohmann::ordered_json::array();
  nlohmann::ordered_json grasps = nlohmann::ordered_json::object();
  SynthSummary summary;
  Random master(options.seed);
  int index = 0;
  for (int sequence = 0; sequence < options.count + options.demonstrations; ++sequence) {
    Random random(master.Next());
    const bool demonstration = sequence >= options.count;
    const std::string grasp_id =
        demonstration ? Id("d", sequence - options.count, 3) : Id("s", sequence, 3);
    const double grasp_angle = random.Uniform(-1.0, 1.0) * options.grasp_range_deg * kDeg;
    const Rigid3 hand_from_tool = HandFromTool(held, grasp_angle, Eigen::Vector3d::Zero());
    const Rigid3 hand_from_tip = hand_from_tool * held.tool_from_tip;
    // A demonstrator's grasp is no robot hand's: no hand_from_tip for it.
    if (!demonstration) {
      grasps[grasp_id] = {{"hand_from_tip", Matrix(hand_from_tip)}};
      // A tool's other working ends (a hammer's peen, a mallet's second face): toolframe's
      // other_tips_in_hand extension.
      if (!held.other_tips.empty()) {
        nlohmann::ordered_json others = nlohmann::ordered_json::array();
        for (const HeldTool::OtherTip& o : held.other_tips)
          others.push_back(Vector(hand_from_tool * o.in_tool));
        grasps[grasp_id]["other_tips_in_hand"] = others;
      }
    }

    // The static scene: clutter 25-70 cm behind the hand, light, background, sensor.
    const double hand_z = random.Uniform(0.4, 0.55);
    // Mean orientation: the tool's tip axis across the view (within 20 degrees of the image
    // plane), rolled at random about it, so that the wrist's swing sweeps the tip over the image.
    const Eigen::Vector3d tip_axis_in_hand = hand_from_tip.RotationMatrix().col(2);
    const double azimuth = random.Uniform(0, 2 * kPi), tilt = random.Uniform(-20, 20) * kDeg;
    const Eigen::Vector3d across(std::cos(tilt) * std::cos(azimuth),
                                 std::cos(tilt) * std::sin(azimuth), std::sin(tilt));
    const Eigen::Matrix3d r0 =
        Aa(random.Uniform(0, 2 * kPi), across) *
        Eigen::Quaterniond::FromTwoVectors(tip_axis_in_hand, across).toRotationMatrix();
    // The hand placed so that the tip's mean position lies in the central 40 % of the view, at the
    // hand's depth.
    const Eigen::Vector3d tip_mean(random.Uniform(-0.2, 0.2) * hand_z * k.width_px / k.fx_px,
                                   random.Uniform(-0.2, 0.2) * hand_z * k.height_px / k.fy_px,
                                   hand_z);
    const Eigen::Vector3d hand_centre = tip_mean - r0 * hand_from_tip.translation;
    // Swing amplitudes: the option, but no more than moves the tip by 30 % of the view's width
    // (a drill's tip is 0.3 m from the hand: 60 degrees would throw it out of the image).
    const double lever = hand_from_tip.translation.norm();
    const double largest = 0.3 * hand_z * k.width_px / k.fx_px / std::max(lever, 1e-3);
    const double amplitude = std::min(options.rotation_amplitude_deg * kDeg, largest);
    const double a1 = amplitude * random.Uniform(0.8, 1.0);
    const double a2 = 0.5 * amplitude * random.Uniform(0.6, 1.0);
    const double f1 = random.Uniform(0.35, 0.6), f2 = random.Uniform(0.6, 0.9);
    const double phase = random.Uniform(0, 2 * kPi);
    // Demonstrations: the task plane through the tip's mean position, its normal within 30 degrees
    // of the optical axis; brushing strokes back and forth (u) and up and down (v) in it, and the
    // tool turned about the plane's normal, strongly during the first second (the protocol of
    // sec. IV: "the human rotating the tool so that the tip moves rapidly"), gently after.
    const Eigen::Vector3d normal =
        (Aa(random.Uniform(-30, 30) * kDeg, Eigen::Vector3d::UnitX()) *
         Aa(random.Uniform(-30, 30) * kDeg, Eigen::Vector3d::UnitY()) * -Eigen::Vector3d::UnitZ())
            .normalized();
    const Eigen::Vector3d u = normal.unitOrthogonal();
    const Eigen::Vector3d v = normal.cross(u);
    const double stroke = random.Uniform(0.1, 0.2) * hand_z * k.width_px / k.fx_px;
    const double lift = random.Uniform(0.05, 0.12) * hand_z * k.height_px / k.fy_px;
    const double stroke_hz = random.Uniform(0.6, 1.2), lift_hz = random.Uniform(0.3, 0.7);
    const double wave_deg = random.Uniform(25, 40), turn_deg = random.Uniform(5, 15);
    // The strokes' centre moved from the tip's mean toward the hand, so that the demonstrator's
    // hand enters the view too (paper 2, Fig. 7).
    Eigen::Vector3d toward_hand = -0.3 * (r0 * hand_from_tip.translation);
    toward_hand -= toward_hand.dot(normal) * normal;
    const Eigen::Vector3d stroke_centre =
        Eigen::Vector3d(0.5 * tip_mean.x(), 0.5 * tip_mean.y(), tip_mean.z()) - toward_hand;
    std::vector<DrawItem> scene;
    const int clutter_count = random.Integer(options.clutter_min, options.clutter_max);
    for (int c = 0; c < clutter_count; ++c) {
      const int mesh = clutter[static_cast<std::size_t>(
          random.Integer(0, static_cast<int>(clutter.size()) - 1))];
      const double cz = random.Uniform(hand_z + 0.25, hand_z + 0.7);
      const Material m = RandomMaterial(random, 0.15, 0.9, 0.3);
      scene.push_back({mesh,
                       Rigid3(Eigen::Quaterniond(random.Rotation()),
                              Eigen::Vector3d(random.Uniform(-0.4, 0.4) * cz,
                                              random.Uniform(-0.3, 0.3) * cz, cz)),
                       m, static_cast<std::uint16_t>(kLabelClutter + c)});
    }
    // The photo on a wall behind the clutter: it moves with the static scene when the camera
    // orbits; the screen backdrop only fills what the wall does not cover.
    scene.push_back(BackdropItem(backdrops, random, k, hand_z + 0.8));
    const render::Lighting lighting = RandomLighting(random, 0.15, 0.35, 3);
    renderer.SetBackground(Crop(assets.photos[static_cast<std::size_t>(random.Integer(0, 2))],
                                random, k.width_px, k.height_px));
    const SensorEffects effects = DrawSensorEffects(random);
    Material tool_material;
    tool_material.specular = 0.3f;
    if (held.body.colors.empty()) {
      tool_material.diffuse_rgb = {0.6f, 0.25f, 0.15f};
    }
    Material metal;
    metal.diffuse_rgb = {0.7f, 0.7f, 0.72f};
    metal.specular = 0.6f;
    metal.shininess = 64.0f;

    for (int f = 0; f < options.frames; ++f, ++index) {
      const double t = f / options.fps;
      const Eigen::Matrix3d wrist =
          Aa(a1 * std::sin(2 * kPi * f1 * t), Eigen::Vector3d::UnitX()) *
          Aa(a2 * std::sin(2 * kPi * f2 * t + phase), Eigen::Vector3d::UnitY());
      // The hand in the world frame (= the camera's frame at t = 0); with a moving camera the
      // camera orbits the hand's mean position (yaw and pitch of up to the option's amplitude),
      // so the static scene moves in the image too.
      Rigid3 world_from_hand(
          r0 * wrist, hand_centre + Eigen::Vector3d(0.01 * std::sin(2 * kPi * 0.3 * t), 0, 0));
      if (demonstration) {
        const double turn = (turn_deg + (wave_deg - turn_deg) * std::exp(-t / 0.7)) * kDeg *
                            std::sin(2 * kPi * 1.3 * t);
        const Eigen::Vector3d tip_at = stroke_centre +
                                       stroke * std::sin(2 * kPi * stroke_hz * t) * u +
                                       lift * std::sin(2 * kPi * lift_hz * t + phase) * v;
        const Rigid3 world_from_tip(Aa(turn, normal) * r0 * hand_from_tip.RotationMatrix(), tip_at);
        world_from_hand = world_from_tip * hand_from_tip.Inverse();
      }
      Rigid3 camera_from_world = Rigid3::Identity();
      if (options.camera_orbit_deg > 0.0) {
        const double amp = options.camera_orbit_deg * kDeg;
        const Eigen::Matrix3d orbit =
            Aa(amp * std::sin(2 * kPi * 0.2 * t), Eigen::Vector3d::UnitY()) *
            Aa(0.5 * amp * std::sin(2 * kPi * 0.13 * t), Eigen::Vector3d::UnitX());
        // Rotate the world about the hand's mean position: camera_from_world = T(c) R T(-c).
        camera_from_world = Rigid3(orbit, hand_centre - orbit * hand_centre);
      }
      const Rigid3 camera_from_hand = camera_from_world * world_from_hand;
      std::vector<DrawItem> items = scene;
      for (DrawItem& item : items)
        item.camera_from_object = camera_from_world * item.camera_from_object;
      items.push_back({body, camera_from_hand * hand_from_tool, tool_material, kLabelToolBody});
      // A hammer's ends and a brush's bristles are drawn as the rest of the tool (the mesh's
      // colours); another tool's tip part as a metal blade, bit or point.
      items.push_back({tip_part, camera_from_hand * hand_from_tool,
                       held.tip_is_metal ? metal : tool_material, kLabelTip});
      items.push_back(
          {demonstration ? human_hand : hand, camera_from_hand, Material{}, kLabelHand});
      render::RenderedView view = renderer.Render(k, items, lighting);
      const Rigid3 camera_from_tip = camera_from_hand * hand_from_tip;
      const Eigen::Vector3d tip = camera_from_tip.translation;
      const Eigen::Vector2d px(k.fx_px * tip.x() / tip.z() + k.cx_px,
                               k.fy_px * tip.y() / tip.z() + k.cy_px);
      // A point or a small end is seen where its centre is; a hammer's end is a face 1-2 cm
      // across that shows as the head's end from any side, so it is seen where the surface at
      // its projection is its own tip part, in depth within the end's half-extent + 1.5 cm.
      const double end_reach = held.other_tips.empty() ? 0.0 : 0.015;
      const bool visible =
          TipSeen(view, px, tip.z(), kLabelTip, std::max(0.005, held.end_radius_m) + end_reach);
      ApplySensorEffects(effects, k.width_px, k.height_px, &view.rgb, random);
      const std::string id = Id("", index, 5);
      const std::string image_file = "images/" + id + "." + options.image_format;
      const std::string label_file = "truth/labels/" + id + ".png";
      WriteImage(temp / image_file, view.rgb, k.width_px, k.height_px, options.jpeg_quality);
      WriteLabels(temp / label_file, view.labels, k.width_px, k.height_px);
      nlohmann::ordered_json frame;
      frame["id"] = id;
      frame["timestamp_ns"] = static_cast<std::int64_t>(std::llround(index * 1e9 / options.fps));
      frame["sensor"] = "camera";
      frame["grasp"] = grasp_id;
      frame["files"] = {{"image", image_file}};
      if (demonstration) {
        frame["demonstration"] = true;
      } else {
        frame["camera_from_hand"] = Matrix(camera_from_hand);
      }
      frames.push_back(frame);
      nlohmann::ordered_json tf;
      tf["id"] = id;
      tf["tip_visible"] = visible;
      tf["tip_in_camera"] = Vector(tip);
      tf["axis_in_camera"] = Vector(camera_from_tip.RotationMatrix().col(2));
      tf["tip_px"] = {{"image", {px.x(), px.y()}}};
      tf["label_files"] = {{"image", label_file}};
      if (!held.other_tips.empty()) {
        nlohmann::ordered_json others = nlohmann::ordered_json::array();
        for (const HeldTool::OtherTip& o : held.other_tips) {
          const Eigen::Vector3d c = camera_from_hand * (hand_from_tool * o.in_tool);
          const Eigen::Vector2d q(k.fx_px * c.x() / c.z() + k.cx_px,
                                  k.fy_px * c.y() / c.z() + k.cy_px);
          const bool seen =
              TipSeen(view, q, c.z(), kLabelTip, std::max(0.005, o.end_radius_m) + end_reach);
          others.push_back({{"tip_visible", seen},
                            {"tip_in_camera", Vector(c)},
                            {"tip_px", {{"image", {q.x(), q.y()}}}}});
        }
        tf["other_tips"] = others;
      }
      truth_frames.push_back(tf);
      ++summary.frames;
      summary.visible += visible ? 1 : 0;
    }
  }
  nlohmann::ordered_json manifest = ManifestHeader(
      options.name.empty() ? "motion-tip-seed" + std::to_string(options.seed) : options.name,
      "Synthetic mono video of a hand rotating a grasped " + options.tool +
          " (toolframe synth motion-tip, seed " + std::to_string(options.seed) + ").");
  // The robot hand's body (toolframe's robot.hand_shapes extension): the detector ignores
  // candidates on its image, and the estimate's prior keeps the tip out of it.
  manifest["robot"]["hand_shapes"] = HandShapesJson();
  manifest["tool"] = {{"name", options.tool}};
  manifest["sensors"] = {{"camera", {{"type", "mono"}, {"calibration", "calib/camera.yaml"}}}};
  manifest["frames"] = frames;
  nlohmann::ordered_json truth;
  truth["format"] = "toolframe.truth/1";
  truth["grasps"] = grasps;
  truth["frames"] = truth_frames;
  WriteManifestAndTruth(temp, manifest, truth);
  FinishDataset(temp, out_dir);
  return summary;
}

}  // namespace toolframe::synth
