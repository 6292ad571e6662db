#include "toolframe/cli/stereo_tip_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "toolframe/cli/app.h"
#include "toolframe/cli/command_util.h"
#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/stereo_tip/fuse.h"
#include "toolframe/stereo_tip/records.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using stereo_tip::Detection;
using stereo_tip::Status;

nlohmann::json Config(const stereo_tip::DetectorOptions& o) {
  return {{"sgbm_block_size", o.disparity.block_size},
          {"sgbm_uniqueness_ratio", o.disparity.uniqueness_ratio},
          {"sgbm_downsample", o.disparity.downsample},
          {"sgbm_three_way", o.disparity.three_way},
          {"sgbm_p1", o.disparity.p1_per_channel_px},
          {"sgbm_p2", o.disparity.p2_per_channel_px},
          {"sgbm_lr_check_px", o.disparity.disp12_max_diff},
          {"sgbm_speckle_window", o.disparity.speckle_window},
          {"extend_bit", o.extend_bit},
          {"extension_cone_deg", o.extension.cone_deg},
          {"extension_min_contrast_grey", o.extension.min_contrast_grey},
          {"extension_max_cost_grey", o.extension.max_cost_grey},
          {"extension_distinct_ratio", o.extension.distinct_ratio},
          {"extension_max_gap_steps", o.extension.max_gap_steps},
          {"levelset", o.levelset},
          {"levelset_ring_px", o.levelset_ring_px},
          {"levelset_core_px", o.levelset_core_px},
          {"levelset_disc_bit_lengths", o.levelset_disc_bit_lengths},
          {"window_bit_lengths", o.window_bit_lengths},
          {"depth_margin_m", o.depth_margin_m},
          {"depth_jump_px", o.depth_jump_px},
          {"depth_gap_px", o.depth_gap_px},
          {"hand_reach_m", o.hand_reach_m},
          {"target_radius_m", o.target_radius_m},
          {"min_region_px", o.min_region_px},
          {"expand_px", o.expand_px},
          {"mu", o.mu},
          {"lambda_inside", o.lambda_inside},
          {"lambda_outside", o.lambda_outside},
          {"levelset_max_iterations", o.levelset_max_iterations},
          {"aspect_threshold", o.aspect_threshold},
          {"second_point_by_length", o.second_point_by_length},
          {"centre_line_axis", o.centre_line_axis},
          {"second_point_from_image", o.second_point_from_image},
          {"bit_end_edge_fraction", o.bit_end.edge_fraction},
          {"contour_close_px", o.contour_close_px},
          {"depth_from", o.depth_from},
          {"surface_to_axis_radii", o.surface_to_axis_radii},
          {"bit_length_m", o.bit_length_m},
          {"reprojection_tolerance_px", o.reprojection_tolerance_px},
          {"axis_tolerance_deg", o.axis_tolerance_deg},
          {"occlusion_margin_m", o.occlusion_margin_m},
          {"max_width_diameters", o.max_width_diameters},
          {"min_length_fraction", o.min_length_fraction},
          {"max_length_fraction", o.max_length_fraction},
          {"min_length_fraction_at_hand", o.min_length_fraction_at_hand},
          {"drop_hand_pixels", o.drop_hand_pixels},
          {"image_trimmed_width", o.image_trimmed_width},
          {"axis_walk_tolerance_px", o.axis_walk_tolerance_px},
          {"axis_walk_min_row_angle_deg", o.axis_walk_min_row_angle_deg},
          {"refine_right_axis", o.refine_right_axis},
          {"border_margin_px", o.border_margin_px}};
}

}  // namespace

int RunStereoTip(const StereoTipCommandOptions& options, std::ostream& out, std::ostream& err) {
  if (options.dataset_dir.empty() || options.out_dir.empty()) {
    err << "error: --dataset DIR and --out DIR are required\n";
    return kExitBadInput;
  }
  if (const std::string why = options.detector.Problem(); !why.empty()) {
    err << "error: " << why << "\n";
    return kExitBadInput;
  }
  const std::optional<dataset::Dataset> data =
      OpenDatasetAndOutput(options.dataset_dir, options.out_dir, err);
  if (!data) return kExitBadInput;
  const std::vector<Detection> detections = stereo_tip::DetectAll(
      *data, options.detector,
      options.overlays ? (fs::path(options.out_dir) / "overlays").string() : "");
  if (detections.empty()) {
    err << "error: " << data->manifest_path().string() << ": no frame of a stereo sensor\n";
    return kExitBadInput;
  }

  // One tool per grasp, in order of first appearance.
  std::vector<std::string> grasps;
  std::map<std::string, std::vector<const Detection*>> by_grasp;
  for (const Detection& d : detections) {
    if (!by_grasp.count(d.grasp)) grasps.push_back(d.grasp);
    by_grasp[d.grasp].push_back(&d);
  }
  const std::string name = !options.name.empty()                 ? options.name
                           : !data->manifest().tool.name.empty() ? data->manifest().tool.name
                                                                 : "tool";
  tool::ToolFile file;
  file.is_array = grasps.size() > 1;
  int usable = 0;
  nlohmann::ordered_json grasp_summary = nlohmann::ordered_json::array();
  for (const std::string& grasp : grasps) {
    std::vector<Rigid3> views;
    int not_found = 0, rejected = 0, failed = 0;
    for (const Detection* d : by_grasp[grasp]) {
      if (d->status == Status::kFound) views.push_back(*d->hand_from_tip);
      not_found += d->status == Status::kNotFound;
      rejected += d->status == Status::kRejected;
      failed += d->status == Status::kFailed;
    }
    const std::optional<stereo_tip::FusedTip> fused = stereo_tip::FuseViews(views);
    tool::ToolFrame frame =
        tool::MakeToolFrame(name, data->manifest().hand_frame, "tool_tip",
                            fused ? fused->hand_from_tip : Rigid3::Identity(), "stereo-tip");
    if (!grasp.empty() || file.is_array)
      frame.grasp = grasp.empty() ? std::string("default") : grasp;
    frame.provenance.dataset_name = data->manifest().name;
    frame.provenance.config = Config(options.detector);
    nlohmann::ordered_json summary = {{"grasp", grasp}, {"frames", by_grasp[grasp].size()}};
    if (fused) {
      frame.quality.usable = true;
      frame.quality.reason = "";
      frame.quality.views_used = fused->used;
      frame.quality.views_rejected = fused->rejected + not_found + rejected + failed;
      if (fused->used >= 2) frame.quality.residual_rms_m = fused->position_rms_m;
      frame.covariance = fused->covariance;
      frame.quality.extra = {
          {"axis_rms_deg", fused->axis_rms_rad * 180.0 / M_PI},
          {"frames_not_found", not_found},
          {"frames_rejected_by_checks", rejected},
          {"frames_failed", failed},
          {"roll", "not observable: x is the hand's x made orthogonal to the axis"}};
      ++usable;
      const Eigen::Vector3d t = fused->hand_from_tip.translation;
      summary["tip_in_hand_mm"] = {t.x() * 1000, t.y() * 1000, t.z() * 1000};
      const Eigen::Vector3d z = fused->hand_from_tip.RotationMatrix().col(2);
      summary["axis_in_hand"] = {z.x(), z.y(), z.z()};
      summary["views_used"] = fused->used;
      if (fused->used >= 2) summary["position_rms_mm"] = fused->position_rms_m * 1000;
    } else {
      frame.quality.usable = false;
      frame.quality.reason = "no accepted frame (" + std::to_string(not_found) + " not found, " +
                             std::to_string(rejected) + " rejected by the sanity checks, " +
                             std::to_string(failed) + " failed)";
      frame.quality.views_rejected = not_found + rejected + failed;
      summary["reason"] = frame.quality.reason;
    }
    file.tools.push_back(frame);
    grasp_summary.push_back(summary);
  }
  try {
    stereo_tip::WriteDetections(fs::path(options.out_dir) / "detections.jsonl", detections);
    tool::WriteToolFile(fs::path(options.out_dir) / "tool.json", file);
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }

  std::map<std::string, int> counts;
  std::vector<double> total, disparity, segmentation, levelset, extension, right, geometry;
  for (const Detection& d : detections) {
    ++counts[stereo_tip::StatusName(d.status)];
    if (d.status == Status::kFailed) continue;
    total.push_back(d.times.total);
    disparity.push_back(d.times.disparity);
    segmentation.push_back(d.times.segmentation);
    levelset.push_back(d.times.levelset);
    extension.push_back(d.times.extension);
    right.push_back(d.times.right);
    geometry.push_back(d.times.geometry);
  }
  if (options.json) {
    nlohmann::ordered_json j;
    j["frames"] = detections.size();
    j["status"] = counts;
    j["median_ms"] = {{"total", Median(total)},
                      {"disparity", Median(disparity)},
                      {"segmentation", Median(segmentation)},
                      {"levelset", Median(levelset)},
                      {"extension", Median(extension)},
                      {"right", Median(right)},
                      {"geometry", Median(geometry)}};
    j["grasps"] = grasp_summary;
    out << j.dump(2) << "\n";
  } else {
    out << "stereo-tip: " << detections.size() << " frames: " << counts["found"] << " found, "
        << counts["not found"] << " not found, " << counts["rejected"] << " rejected, "
        << counts["failed"] << " failed\n";
    out << std::fixed << std::setprecision(1) << "median per frame " << Median(total)
        << " ms (disparity " << Median(disparity) << ", segmentation " << Median(segmentation)
        << ", level set " << Median(levelset) << ", bit extension " << Median(extension)
        << ", right image " << Median(right) << ", geometry " << Median(geometry) << ")\n";
    for (const auto& g : grasp_summary) {
      out << "grasp "
          << (g["grasp"].get<std::string>().empty() ? "(default)" : g["grasp"].get<std::string>())
          << ": ";
      if (g.contains("tip_in_hand_mm")) {
        out << "tip in hand (" << g["tip_in_hand_mm"][0].get<double>() << ", "
            << g["tip_in_hand_mm"][1].get<double>() << ", " << g["tip_in_hand_mm"][2].get<double>()
            << ") mm, axis (" << std::setprecision(3) << g["axis_in_hand"][0].get<double>() << ", "
            << g["axis_in_hand"][1].get<double>() << ", " << g["axis_in_hand"][2].get<double>()
            << ") from " << g["views_used"].get<int>() << " view(s)";
        if (g.contains("position_rms_mm")) {
          out << std::setprecision(1) << ", spread " << g["position_rms_mm"].get<double>()
              << " mm RMS";
        }
        out << std::setprecision(1) << "\n";
      } else {
        out << "not usable: " << g["reason"].get<std::string>() << "\n";
      }
    }
    out << "wrote " << (fs::path(options.out_dir) / "tool.json").string()
        << " and detections.jsonl\n";
  }
  return usable > 0 ? kExitOk : kExitFailed;
}

}  // namespace toolframe::cli
