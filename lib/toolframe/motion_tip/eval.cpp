#include "toolframe/motion_tip/eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"

namespace toolframe::motion_tip {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The 16-bit instance labels of a frame as int32 (read once per frame by TipTargets).
cv::Mat1i ReadLabels(const std::filesystem::path& label_file) {
  const cv::Mat labels = cv::imread(label_file.string(), cv::IMREAD_UNCHANGED);
  if (labels.empty()) throw InputError(label_file.string(), "", "cannot read the label image");
  if (labels.channels() != 1) throw InputError(label_file.string(), "", "expected one channel");
  cv::Mat1i l;
  labels.convertTo(l, CV_32S);
  return l;
}

double TipRadiusPx(const cv::Mat1i& l, const Eigen::Vector2d& tip, double window) {
  int n = 0;
  const int r = static_cast<int>(std::ceil(window));
  for (int y = static_cast<int>(tip.y()) - r; y <= static_cast<int>(tip.y()) + r; ++y) {
    for (int x = static_cast<int>(tip.x()) - r; x <= static_cast<int>(tip.x()) + r; ++x) {
      if (x < 0 || y < 0 || x >= l.cols || y >= l.rows) continue;
      if (std::hypot(x - tip.x(), y - tip.y()) <= window && l(y, x) == 2) ++n;
    }
  }
  return std::sqrt(n / kPi);
}

// The visible tip targets of a frame: its tip (index 0) when `primary_only`, else also every
// visible one of other_tips. Each end's pixel is its role "image", else "left"; its tolerance
// max(min_tolerance_px, the radius from that role's label image, read once for the frame).
std::vector<TipTarget> TipTargets(const dataset::TruthFrame& t,
                                  const std::filesystem::path& dataset_dir,
                                  const EvalOptions& options, bool primary_only) {
  std::vector<TipTarget> tips;
  std::map<std::string, cv::Mat1i> labels;  // role -> labels, read on first use
  auto add = [&](const std::map<std::string, Eigen::Vector2d>& tip_px, bool visible, int index) {
    const auto px =
        tip_px.find("image") != tip_px.end() ? tip_px.find("image") : tip_px.find("left");
    if (!visible || px == tip_px.end()) return;
    TipTarget target;
    target.px = px->second;
    target.index = index;
    double radius = 0;
    const auto lf = t.label_files.find(px->first);
    if (lf != t.label_files.end()) {
      auto it = labels.find(px->first);
      if (it == labels.end())
        it = labels.emplace(px->first, ReadLabels(dataset_dir / lf->second)).first;
      radius = TipRadiusPx(it->second, px->second, options.radius_window_px);
    }
    target.tolerance_px = std::max(options.min_tolerance_px, radius);
    tips.push_back(target);
  };
  add(t.tip_px, t.tip_visible, 0);
  if (primary_only) return tips;
  for (std::size_t k = 0; k < t.other_tips.size(); ++k)
    add(t.other_tips[k].tip_px, t.other_tips[k].tip_visible, static_cast<int>(k) + 1);
  return tips;
}

}  // namespace

EvalReport Evaluate(const dataset::Truth& truth, const std::filesystem::path& dataset_dir,
                    const std::vector<Detection>& detections, const EvalOptions& options,
                    const std::vector<ToolEstimate>& tools) {
  EvalReport r;
  std::vector<double> robot_err, demo_err;
  for (const Detection& d : detections) {
    const dataset::TruthFrame* t = truth.FindFrame(d.frame_id);
    if (!t) continue;
    FrameEval e;
    e.frame_id = d.frame_id;
    e.grasp = d.grasp;
    e.demonstration = d.demonstration;
    const std::vector<TipTarget> tips = VisibleTips(*t, dataset_dir, options);
    e.visible = !tips.empty();
    e.found = d.status == Status::kFound && !d.candidates.empty();
    if (d.status == Status::kFailed) ++r.failed;
    if (!e.visible) {
      ++r.not_visible;
      r.frames.push_back(e);
      continue;
    }
    e.tolerance_px = tips.front().tolerance_px;
    e.tip_index = tips.front().index;
    if (e.found) {
      // The nearest end relative to its tolerance (a hit on any end counts).
      double best = std::numeric_limits<double>::infinity();
      for (const TipTarget& tip : tips) {
        const double err = (d.candidates.front().px - tip.px).norm();
        if (err / tip.tolerance_px < best) {
          best = err / tip.tolerance_px;
          e.error_px = err;
          e.tolerance_px = tip.tolerance_px;
          e.tip_index = tip.index;
        }
        if (tip.index == 0 && err <= tip.tolerance_px) e.hit_primary = true;
        for (const Candidate& c : d.candidates)
          if ((c.px - tip.px).norm() <= tip.tolerance_px) e.hit_any = true;
      }
      e.hit = e.error_px <= e.tolerance_px;
      (e.demonstration ? demo_err : robot_err).push_back(e.error_px);
    }
    if (e.demonstration) {
      ++r.demo_visible;
      r.demo_hits += e.hit;
      r.demo_hits_any += e.hit_any;
    } else {
      ++r.robot_visible;
      r.robot_hits += e.hit;
      r.robot_hits_primary += e.hit_primary;
    }
    r.frames.push_back(e);
  }
  r.robot_error_px = ComputeStats(robot_err);
  r.demo_error_px = ComputeStats(demo_err);
  std::vector<double> grasp_err;
  for (const ToolEstimate& tool : tools) {
    GraspEval g;
    g.grasp = tool.grasp;
    g.reason = tool.reason;
    const std::optional<Rigid3> truth_tip = truth.HandFromTip(tool.grasp);
    if (tool.tip_in_hand_m && truth_tip) {
      g.usable = true;
      g.tip_error_mm = 1000.0 * (*tool.tip_in_hand_m - truth_tip->translation).norm();
      const auto others = truth.other_tips_in_hand.find(tool.grasp);
      if (others != truth.other_tips_in_hand.end()) {
        for (std::size_t k = 0; k < others->second.size(); ++k) {
          const double err = 1000.0 * (*tool.tip_in_hand_m - others->second[k]).norm();
          if (err < g.tip_error_mm) {
            g.tip_error_mm = err;
            g.tip_index = static_cast<int>(k) + 1;
          }
        }
      }
      grasp_err.push_back(g.tip_error_mm);
    }
    r.grasps.push_back(g);
  }
  r.grasp_error_mm = ComputeStats(grasp_err);
  return r;
}

bool TipAndTolerance(const dataset::TruthFrame& t, const std::filesystem::path& dataset_dir,
                     const EvalOptions& options, Eigen::Vector2d* tip_px, double* tolerance_px) {
  const std::vector<TipTarget> tips = TipTargets(t, dataset_dir, options, true);
  if (tips.empty()) return false;
  *tip_px = tips.front().px;
  *tolerance_px = tips.front().tolerance_px;
  return true;
}

std::vector<TipTarget> VisibleTips(const dataset::TruthFrame& t,
                                   const std::filesystem::path& dataset_dir,
                                   const EvalOptions& options) {
  return TipTargets(t, dataset_dir, options, false);
}

TrackEval EvaluateTracks(const dataset::Truth& truth, const std::filesystem::path& dataset_dir,
                         const std::vector<std::pair<std::string, Eigen::Vector2d>>& tracked,
                         const EvalOptions& options) {
  TrackEval r;
  std::vector<double> errors;
  for (const auto& [id, px] : tracked) {
    const dataset::TruthFrame* t = truth.FindFrame(id);
    if (!t) continue;
    const std::vector<TipTarget> tips = VisibleTips(*t, dataset_dir, options);
    if (tips.empty()) continue;
    ++r.visible;
    double e = std::numeric_limits<double>::infinity();
    bool hit = false;
    for (const TipTarget& tip : tips) {
      e = std::min(e, (px - tip.px).norm());
      hit = hit || (px - tip.px).norm() <= tip.tolerance_px;
    }
    errors.push_back(e);
    r.hits += hit;
  }
  r.error_px = ComputeStats(errors);
  return r;
}

nlohmann::ordered_json ReportToJson(const EvalReport& r, const EvalOptions& o) {
  nlohmann::ordered_json j;
  j["tolerance"] = {{"min_px", o.min_tolerance_px}, {"radius_window_px", o.radius_window_px}};
  j["robot"] = {{"visible_frames", r.robot_visible},
                {"hits", r.robot_hits},
                {"hit_rate", r.robot_visible ? double(r.robot_hits) / r.robot_visible : 0.0},
                {"hits_primary_tip", r.robot_hits_primary},
                {"error_px", StatsToJson(r.robot_error_px)}};
  j["demonstration"] = {
      {"visible_frames", r.demo_visible},
      {"hits_strongest", r.demo_hits},
      {"hits_any_candidate", r.demo_hits_any},
      {"hit_rate_strongest", r.demo_visible ? double(r.demo_hits) / r.demo_visible : 0.0},
      {"hit_rate_any", r.demo_visible ? double(r.demo_hits_any) / r.demo_visible : 0.0},
      {"error_px", StatsToJson(r.demo_error_px)}};
  j["frames_tip_not_visible"] = r.not_visible;
  j["frames_failed"] = r.failed;
  nlohmann::ordered_json g = nlohmann::ordered_json::array();
  for (const GraspEval& e : r.grasps) {
    nlohmann::ordered_json x = {{"grasp", e.grasp}, {"usable", e.usable}};
    if (e.usable) x["tip_error_mm"] = e.tip_error_mm;
    if (e.usable && e.tip_index != 0) x["tip_index"] = e.tip_index;
    if (!e.reason.empty()) x["reason"] = e.reason;
    g.push_back(x);
  }
  j["grasps"] = g;
  j["grasp_tip_error_mm"] = StatsToJson(r.grasp_error_mm);
  nlohmann::ordered_json f = nlohmann::ordered_json::array();
  for (const FrameEval& e : r.frames) {
    nlohmann::ordered_json x = {{"frame", e.frame_id}, {"visible", e.visible}, {"found", e.found}};
    if (e.visible) {
      x["tolerance_px"] = e.tolerance_px;
      if (e.found) {
        x["error_px"] = e.error_px;
        x["hit"] = e.hit;
        if (e.tip_index != 0) x["tip_index"] = e.tip_index;
        if (e.demonstration) x["hit_any"] = e.hit_any;
      }
    }
    f.push_back(x);
  }
  j["frames"] = f;
  return j;
}

}  // namespace toolframe::motion_tip
