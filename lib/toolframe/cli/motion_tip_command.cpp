#include "toolframe/cli/motion_tip_command.h"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>

#include "toolframe/cli/app.h"
#include "toolframe/cli/command_util.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"
#include "toolframe/core/numbers.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/motion_tip/eval.h"
#include "toolframe/motion_tip/records.h"
#include "toolframe/motion_tip/tracker.h"
#include "toolframe/tip_estimation/estimator.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using motion_tip::Detection;
using motion_tip::Status;

nlohmann::json Config(const MotionTipCommandOptions& o) {
  const motion_tip::DetectorOptions& d = o.detector;
  nlohmann::json j = {{"blur_sigma_px", d.edges.blur_sigma_px},
                      {"canny_low", d.edges.canny_low},
                      {"canny_high", d.edges.canny_high},
                      {"max_edges", d.edges.max_edges},
                      {"patch_radius_px", d.motion.patch_radius_px},
                      {"search_radius_px", d.motion.search_radius_px},
                      {"orientation_tolerance_deg", d.motion.orientation_tolerance_deg},
                      {"noise_grey", d.motion.noise_grey},
                      {"affine_iterations", d.motion.affine_iterations},
                      {"tukey_c", d.motion.tukey_c},
                      {"max_weight", d.motion.max_weight},
                      {"min_radius_px", d.interest.min_radius_px},
                      {"scales", d.interest.scales},
                      {"min_response", d.interest.min_response},
                      {"prior_radius_m", o.prior_radius_m},
                      {"min_rotation_spread_deg", o.min_rotation_spread_deg},
                      {"min_observations", o.min_observations},
                      {"solver", o.nelder_mead ? "nelder-mead" : "ceres"}};
  j["sigma_t_px"] = o.sigma_t_px ? nlohmann::json(*o.sigma_t_px) : nlohmann::json("em");
  j["max_sigma_t_px"] = o.max_sigma_t_px;
  j["sigma_f_px"] = o.sigma_f_px   ? nlohmann::json(*o.sigma_f_px)
                    : o.em_sigma_f ? nlohmann::json("em")
                                   : nlohmann::json("half diagonal");
  j["mixing"] = o.mixing ? nlohmann::json(*o.mixing) : nlohmann::json("em");
  j["distal_cluster"] = o.distal_cluster;
  // The toolframe stages' switches (docs/motion-tip.md, stages 6b-6d).
  j["colour_edges"] = d.edges.colour;
  j["distal_fraction"] = d.distal_fraction;
  j["end_min_ratio"] = d.end_min_ratio;
  j["extend_along_axis"] = d.extend_along_axis;
  j["axis_ridge_grey"] = d.axis_ridge_grey;
  return j;
}

// The tip frame: origin at the tip, z from the hand's origin toward it (paper 2 measures a point,
// not an axis), x the hand's x made orthogonal to z. The covariance: the position's, and the
// axis's small rotation by the same linearisation (z = t / |t|), the roll unobservable.
tool::ToolFrame TipFrame(const std::string& name, const std::string& hand_frame,
                         const tip_estimation::Estimate& e) {
  const Eigen::Vector3d t = e.tip_in_hand_m;
  const Eigen::Vector3d z = t.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  tool::ToolFrame f = tool::MakeToolFrame(name, hand_frame, "tool_tip", Rigid3(r, t), "motion-tip");
  // d z = (I - z z^T) d t / |t|; in the tip frame, z_true ~ z + ry x - rx y.
  Eigen::Matrix<double, 5, 3> j = Eigen::Matrix<double, 5, 3>::Zero();
  j.topRows<3>() = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d p = (Eigen::Matrix3d::Identity() - z * z.transpose()) / t.norm();
  j.row(3) = -(r.col(1).transpose() * p);
  j.row(4) = r.col(0).transpose() * p;
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  c.topLeftCorner<5, 5>() = j * e.covariance_m2 * j.transpose();
  c(5, 5) = M_PI * M_PI / 3.0;
  c = 0.5 * (c + c.transpose()).eval();
  f.covariance = c;
  return f;
}

}  // namespace

int RunMotionTip(const MotionTipCommandOptions& options, std::ostream& out, std::ostream& err) {
  if (options.dataset_dir.empty() || options.out_dir.empty()) {
    err << "error: --dataset DIR and --out DIR are required\n";
    return kExitBadInput;
  }
  if (const std::string why = options.detector.Problem(); !why.empty()) {
    err << "error: " << why << "\n";
    return kExitBadInput;
  }
  if (!(options.prior_radius_m > 0) || !(options.min_rotation_spread_deg >= 0) ||
      options.min_observations < 2 || (options.sigma_t_px && !(*options.sigma_t_px > 0)) ||
      !(options.max_sigma_t_px > 0 && std::isfinite(options.max_sigma_t_px)) ||
      (options.sigma_f_px && !(*options.sigma_f_px > 0)) ||
      (options.mixing && !(*options.mixing >= 0 && *options.mixing < 1))) {
    err << "error: --prior-radius-m, --sigma-t-px, --max-sigma-t-px, --sigma-f-px > 0, "
           "--mixing in [0, 1), --min-rotation-deg >= 0, --min-observations >= 2\n";
    return kExitBadInput;
  }
  const std::optional<dataset::Dataset> data =
      OpenDatasetAndOutput(options.dataset_dir, options.out_dir, err);
  if (!data) return kExitBadInput;
  std::vector<Detection> detections;
  if (options.detections_file.empty()) {
    detections = motion_tip::DetectAll(*data, options.detector);
  } else {
    try {
      detections = motion_tip::ReadDetections(options.detections_file);
      std::map<std::string, std::size_t> index;
      for (const dataset::Frame& f : data->frames()) index[f.id] = f.index;
      for (Detection& d : detections) {
        const auto it = index.find(d.frame_id);
        if (it == index.end()) {
          throw InputError(options.detections_file, "frame \"" + d.frame_id + "\"",
                           "not a frame of the dataset (detections of another dataset?)");
        }
        d.frame_index = it->second;
        d.demonstration = data->frame(it->second).demonstration;
      }
    } catch (const InputError& e) {
      err << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  if (detections.empty()) {
    err << "error: " << data->manifest_path().string() << ": no frame of a mono or stereo camera\n";
    return kExitBadInput;
  }

  // The robot's grasps: frames with a hand pose, not demonstrations.
  std::vector<std::string> grasps;
  std::map<std::string, std::vector<const Detection*>> by_grasp;
  for (const Detection& d : detections) {
    const dataset::Frame& f = data->frame(d.frame_index);
    if (d.demonstration || !f.has_hand_pose) continue;
    if (!by_grasp.count(d.grasp)) grasps.push_back(d.grasp);
    by_grasp[d.grasp].push_back(&d);
  }
  const std::string name = !options.name.empty()                 ? options.name
                           : !data->manifest().tool.name.empty() ? data->manifest().tool.name
                                                                 : "tool";
  tip_estimation::EstimateOptions eo;
  eo.sigma_t_px = options.sigma_t_px;
  eo.max_sigma_t_px = options.max_sigma_t_px;
  eo.sigma_f_px = options.sigma_f_px;
  eo.mixing = options.mixing;
  eo.estimate_sigma_f = options.em_sigma_f;
  eo.prior.max_distance_m = options.prior_radius_m;
  // The robot's body for the prior (paper 2: near-zero probability inside it): the detector's hand
  // shapes without their margin, a capsule as spheres along its segment 2 cm apart.
  motion_tip::HandModel hand = motion_tip::HandModelFor(data->manifest(), options.detector);
  for (const dataset::HandShape& shape : hand.shapes) {
    if (shape.kind == dataset::HandShape::Kind::kBox) {
      eo.prior.body_boxes.push_back({shape.a_m, shape.b_m});
      continue;
    }
    const int steps =
        std::max(1, static_cast<int>(std::ceil((shape.b_m - shape.a_m).norm() / 0.02)));
    for (int k = 0; k <= steps; ++k) {
      eo.prior.body_spheres.push_back(
          {shape.a_m + (shape.b_m - shape.a_m) * (static_cast<double>(k) / steps), shape.radius_m});
    }
  }
  eo.min_rotation_spread_deg = options.min_rotation_spread_deg;
  eo.min_observations = options.min_observations;
  eo.solver =
      options.nelder_mead ? tip_estimation::Solver::kNelderMead : tip_estimation::Solver::kCeres;
  tool::ToolFile file;
  file.is_array = grasps.size() > 1;
  std::string tracks;  // tracks.jsonl, with --track
  int usable = 0;
  nlohmann::ordered_json summary = nlohmann::ordered_json::array();
  for (const std::string& grasp : grasps) {
    std::vector<tip_estimation::Observation> obs;
    int not_found = 0, failed = 0;
    const camera::PinholeCamera* cam = nullptr;
    std::string camera_problem;
    for (const Detection* d : by_grasp[grasp]) {
      const dataset::Frame& f = data->frame(d->frame_index);
      const camera::PinholeCamera& c = motion_tip::CameraOf(*data, f);
      if (cam && cam != &c) camera_problem = "the grasp's frames come from different cameras";
      cam = &c;
      // (A record read back as "found" without candidates counts as not found.)
      if (d->status != Status::kFound || d->candidates.empty()) {
        not_found += d->status == Status::kNotFound;
        failed += d->status == Status::kFailed;
        continue;
      }
      obs.push_back({d->candidates.front().px, f.camera_from_hand});
    }
    tip_estimation::Estimate e, other;
    if (!camera_problem.empty()) {
      e.reason = camera_problem;
    } else {
      e = options.distal_cluster ? tip_estimation::EstimateDistalTip(
                                       *cam, obs, eo, tip_estimation::DistalOptions{}, &other)
                                 : tip_estimation::EstimateTip(*cam, obs, eo);
    }
    tool::ToolFrame frame = e.usable
                                ? TipFrame(name, data->manifest().hand_frame, e)
                                : tool::MakeToolFrame(name, data->manifest().hand_frame, "tool_tip",
                                                      Rigid3::Identity(), "motion-tip");
    if (!grasp.empty() || file.is_array)
      frame.grasp = grasp.empty() ? std::string("default") : grasp;
    frame.provenance.dataset_name = data->manifest().name;
    frame.provenance.config = Config(options);
    frame.quality.usable = e.usable;
    frame.quality.reason = e.usable ? "" : e.reason;
    frame.quality.views_used = e.inliers;
    frame.quality.views_rejected = static_cast<int>(by_grasp[grasp].size()) - e.inliers;
    nlohmann::ordered_json g = {
        {"grasp", grasp}, {"frames", by_grasp[grasp].size()}, {"detections", obs.size()}};
    if (e.usable) {
      ++usable;
      frame.quality.extra = {{"sigma_t_px", e.sigma_t_px},
                             {"sigma_f_px", e.sigma_f_px},
                             {"mixing", e.mixing},
                             {"inlier_reprojection_rms_px", e.rms_inlier_reprojection_px},
                             {"rotation_spread_deg", e.rotation_spread_deg},
                             {"frames_not_found", not_found},
                             {"frames_failed", failed},
                             {"axis", "from the hand's origin toward the tip (not measured)"},
                             {"roll", "not observable: x is the hand's x made orthogonal to z"}};
      if (other.usable) {
        // The other consistent point EstimateDistalTip found: the first estimate when the farther
        // point won, or the point the detections called false agree on when it was not farther.
        const Eigen::Vector3d p = other.tip_in_hand_m * 1000.0;
        frame.quality.extra["other_point_in_hand_mm"] = {p.x(), p.y(), p.z()};
        frame.quality.extra["other_point_views"] = other.inliers;
      }
      const Eigen::Vector3d t = e.tip_in_hand_m * 1000.0;
      g["tip_in_hand_mm"] = {t.x(), t.y(), t.z()};
      g["sigma_mm"] = {std::sqrt(e.covariance_m2(0, 0)) * 1000,
                       std::sqrt(e.covariance_m2(1, 1)) * 1000,
                       std::sqrt(e.covariance_m2(2, 2)) * 1000};
      g["inliers"] = e.inliers;
      g["sigma_t_px"] = e.sigma_t_px;
      g["mixing"] = e.mixing;
    } else {
      g["reason"] = e.reason;
    }
    if (options.track && e.usable) {
      const std::vector<motion_tip::TrackResult> tr =
          motion_tip::TrackGrasp(*data, by_grasp[grasp], e.tip_in_hand_m);
      int tracked = 0;
      for (const motion_tip::TrackResult& t : tr) {
        tracked += t.tracked;
        nlohmann::ordered_json j = {{"format", "toolframe.motion-tip-track/1"},
                                    {"frame", t.frame_id},
                                    {"grasp", grasp},
                                    {"tracked", t.tracked}};
        if (t.tracked) {
          j["predicted_px"] = {t.predicted_px.x(), t.predicted_px.y()};
          j["tracked_px"] = {t.tracked_px.x(), t.tracked_px.y()};
          j["score"] = t.score;
          j["tip_visual_in_hand_m"] = {t.tip_visual_in_hand_m.x(), t.tip_visual_in_hand_m.y(),
                                       t.tip_visual_in_hand_m.z()};
        }
        tracks += j.dump() + "\n";
      }
      g["tracked_frames"] = tracked;
    }
    file.tools.push_back(frame);
    summary.push_back(g);
  }
  try {
    if (options.detections_file.empty())
      motion_tip::WriteDetections(fs::path(options.out_dir) / "detections.jsonl", detections);
    if (!file.tools.empty()) tool::WriteToolFile(fs::path(options.out_dir) / "tool.json", file);
    if (options.track) WriteFileAtomic(fs::path(options.out_dir) / "tracks.jsonl", tracks);
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }

  std::map<std::string, int> counts;
  std::vector<double> total, edges, motion, affine, weighting, interest;
  for (const Detection& d : detections) {
    ++counts[motion_tip::StatusName(d.status)];
    if (d.status == Status::kFailed) continue;
    total.push_back(d.times.total);
    edges.push_back(d.times.edges);
    motion.push_back(d.times.motion);
    affine.push_back(d.times.affine);
    weighting.push_back(d.times.weighting);
    interest.push_back(d.times.interest);
  }
  if (options.json) {
    nlohmann::ordered_json j;
    j["frames"] = detections.size();
    j["status"] = counts;
    j["median_ms"] = {{"total", Median(total)},         {"edges", Median(edges)},
                      {"motion", Median(motion)},       {"affine", Median(affine)},
                      {"weighting", Median(weighting)}, {"interest", Median(interest)}};
    j["grasps"] = summary;
    out << j.dump(2) << "\n";
  } else {
    out << "motion-tip: " << detections.size() << " frames: " << counts["found"] << " found, "
        << counts["not found"] << " not found, " << counts["failed"] << " failed\n";
    out << std::fixed << std::setprecision(1) << "median per frame " << Median(total)
        << " ms (edges " << Median(edges) << ", motion " << Median(motion) << ", affine "
        << Median(affine) << ", weighting " << Median(weighting) << ", interest "
        << Median(interest) << ")\n";
    for (const auto& g : summary) {
      out << "grasp "
          << (g["grasp"].get<std::string>().empty() ? "(default)" : g["grasp"].get<std::string>())
          << ": ";
      if (g.contains("tip_in_hand_mm")) {
        out << "tip in hand (" << g["tip_in_hand_mm"][0].get<double>() << ", "
            << g["tip_in_hand_mm"][1].get<double>() << ", " << g["tip_in_hand_mm"][2].get<double>()
            << ") mm +- (" << g["sigma_mm"][0].get<double>() << ", "
            << g["sigma_mm"][1].get<double>() << ", " << g["sigma_mm"][2].get<double>() << ") from "
            << g["inliers"].get<int>() << " of " << g["detections"].get<std::size_t>()
            << " detections\n";
      } else {
        out << "not usable: " << g["reason"].get<std::string>() << "\n";
      }
    }
    std::vector<std::string> written;
    if (options.detections_file.empty()) written.push_back("detections.jsonl");
    if (!file.tools.empty()) written.push_back("tool.json");
    if (options.track) written.push_back("tracks.jsonl");
    out << "wrote";
    for (std::size_t i = 0; i < written.size(); ++i)
      out << (i == 0 ? " " : ", ") << (fs::path(options.out_dir) / written[i]).string();
    out << "\n";
  }
  return usable > 0 || grasps.empty() ? kExitOk : kExitFailed;
}

int RunEvalMotionTip(const EvalMotionTipOptions& o, std::ostream& out, std::ostream& err) {
  if (!(o.min_tolerance_px > 0)) {
    err << "error: --min-tolerance-px must be > 0\n";
    return kExitBadInput;
  }
  try {
    const dataset::Dataset data = dataset::Dataset::Open(o.dataset_dir);
    if (!data.has_truth())
      throw InputError(data.truth_path().string(), "",
                       "no truth.json: nothing to evaluate against");
    const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
    dataset::CheckTruthAgainst(truth, data.manifest(), data.truth_path().string());
    const std::vector<Detection> detections = motion_tip::ReadDetections(o.detections_file);
    for (const Detection& d : detections) {
      if (!truth.FindFrame(d.frame_id)) {
        throw InputError(
            o.detections_file, "frame \"" + d.frame_id + "\"",
            "not a frame of the dataset's truth.json (detections of another dataset?)");
      }
    }
    std::vector<motion_tip::ToolEstimate> tools;
    if (!o.tool_file.empty()) {
      const tool::ToolFile file = tool::ReadToolFile(o.tool_file);
      for (const tool::ToolFrame& t : file.tools) {
        motion_tip::ToolEstimate e;
        e.grasp = t.grasp.value_or("");
        if (t.quality.usable) e.tip_in_hand_m = t.parent_from_child.translation;
        e.reason = t.quality.reason;
        tools.push_back(e);
      }
    }
    motion_tip::EvalOptions eo;
    eo.min_tolerance_px = o.min_tolerance_px;
    const motion_tip::EvalReport r =
        motion_tip::Evaluate(truth, data.root(), detections, eo, tools);
    nlohmann::ordered_json j = motion_tip::ReportToJson(r, eo);
    std::optional<motion_tip::TrackEval> te;
    if (!o.tracks_file.empty()) {
      std::vector<std::pair<std::string, Eigen::Vector2d>> tracked;
      ForEachJsonLine(o.tracks_file, [&](const nlohmann::json& t, std::size_t line) {
        if (!t.is_object() || !t.contains("frame") || !t.at("frame").is_string())
          throw InputError(o.tracks_file, "line " + std::to_string(line) + ": /frame",
                           "expected the frame id");
        if (!t.value("tracked", false)) return;
        const nlohmann::json& p = t.contains("tracked_px") ? t.at("tracked_px") : nlohmann::json();
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
          throw InputError(o.tracks_file, "line " + std::to_string(line) + ": /tracked_px",
                           "expected [u, v]");
        tracked.emplace_back(t.at("frame").get<std::string>(),
                             Eigen::Vector2d(p[0].get<double>(), p[1].get<double>()));
      });
      te = motion_tip::EvaluateTracks(truth, data.root(), tracked, eo);
      j["tracks"] = {{"visible_frames", te->visible},
                     {"hits", te->hits},
                     {"hit_rate", te->visible ? double(te->hits) / te->visible : 0.0},
                     {"error_px_median", te->error_px.median},
                     {"error_px_p95", te->error_px.p95}};
    }
    if (!o.out_dir.empty()) {
      fs::create_directories(o.out_dir);
      WriteFileAtomic(fs::path(o.out_dir) / "eval.json", j.dump(2) + "\n");
    }
    if (o.json) {
      out << j.dump(2) << "\n";
      return kExitOk;
    }
    out << std::fixed << std::setprecision(1);
    if (r.robot_visible > 0) {
      out << "robot frames with a visible tip: " << r.robot_visible
          << ", strongest candidate within "
          << "max(" << o.min_tolerance_px << " px, tip radius): " << r.robot_hits << " ("
          << 100.0 * r.robot_hits / r.robot_visible << " %); error median "
          << r.robot_error_px.median << " px, p95 " << r.robot_error_px.p95 << "\n";
      if (r.robot_hits_primary != r.robot_hits) {
        out << "  of which on the tool's first tip (truth's tip, not one of its other_tips): "
            << r.robot_hits_primary << " (" << 100.0 * r.robot_hits_primary / r.robot_visible
            << " %)\n";
      }
    }
    if (r.demo_visible > 0) {
      out << "demonstration frames with a visible tip: " << r.demo_visible << ", strongest hits "
          << r.demo_hits << " (" << 100.0 * r.demo_hits / r.demo_visible << " %), any of the "
          << "candidates " << r.demo_hits_any << " (" << 100.0 * r.demo_hits_any / r.demo_visible
          << " %)\n";
    }
    if (te && te->visible > 0) {
      out << "tracked frames with a visible tip: " << te->visible
          << ", within the tolerance: " << te->hits << " (" << 100.0 * te->hits / te->visible
          << " %); error median " << te->error_px.median << " px, p95 " << te->error_px.p95 << "\n";
    }
    out << "frames without a visible tip: " << r.not_visible << ", failed: " << r.failed << "\n";
    for (const motion_tip::GraspEval& g : r.grasps) {
      out << "grasp " << (g.grasp.empty() ? "(default)" : g.grasp) << ": ";
      if (g.usable) {
        out << std::setprecision(2) << "tip error " << g.tip_error_mm << " mm\n"
            << std::setprecision(1);
      } else {
        out << "not usable" << (g.reason.empty() ? "" : ": " + g.reason) << "\n";
      }
    }
    if (r.grasp_error_mm.n > 0) {
      out << std::setprecision(2) << "tip error over " << r.grasp_error_mm.n
          << " usable grasps: median " << r.grasp_error_mm.median << " mm, max "
          << r.grasp_error_mm.max << " mm\n";
    }
    return kExitOk;
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

}  // namespace toolframe::cli
