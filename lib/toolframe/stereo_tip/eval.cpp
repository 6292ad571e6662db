#include "toolframe/stereo_tip/eval.h"

#include <algorithm>
#include <cmath>

#include "toolframe/core/numbers.h"

namespace toolframe::stereo_tip {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return AngleBetween(a, b) * 180.0 / M_PI;
}

nlohmann::ordered_json StatsJson(const ErrorStats& s) {
  return {{"n", s.n},     {"mean", s.mean}, {"median", s.median},
          {"std", s.std}, {"p95", s.p95},   {"max", s.max}};
}

}  // namespace

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "success";
    case Outcome::kNotFound:
      return "not found";
    case Outcome::kWrongPosition:
      return "wrong position";
    case Outcome::kWrongOrientation:
      return "wrong orientation";
    case Outcome::kFalsePositive:
      return "false positive";
    case Outcome::kTrueNegative:
      return "true negative";
    case Outcome::kHiddenTipFound:
      return "hidden tip found";
  }
  return "not found";
}

ErrorStats Stats(std::vector<double> v) {
  ErrorStats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  for (double x : v) s.mean += x / static_cast<double>(n);
  for (double x : v) s.std += (x - s.mean) * (x - s.mean);
  s.std = n > 1 ? std::sqrt(s.std / static_cast<double>(n - 1)) : 0.0;
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  // 95th percentile, linear interpolation between order statistics.
  const double r = 0.95 * static_cast<double>(n - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(r));
  const std::size_t hi = std::min(n - 1, lo + 1);
  s.p95 = v[lo] + (r - static_cast<double>(lo)) * (v[hi] - v[lo]);
  s.max = v.back();
  return s;
}

EvalReport Evaluate(const dataset::Truth& truth, const std::vector<Detection>& detections,
                    const EvalOptions& options,
                    const std::vector<std::pair<std::string, std::optional<Rigid3>>>& tools) {
  EvalReport report;
  std::vector<double> tip_all, axis_all, tip_ok, axis_ok;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  for (const char* name : {"success", "not found", "wrong position", "wrong orientation",
                           "false positive", "true negative", "hidden tip found"})
    report.counts[name] = 0;
  for (const Detection& d : detections) {
    const dataset::TruthFrame* t = truth.FindFrame(d.frame_id);
    if (!t) continue;
    FrameEval e;
    e.frame_id = d.frame_id;
    e.grasp = d.grasp;
    e.visible = t->tip_visible && t->tip_in_camera.has_value();
    e.found = options.aspect_threshold
                  ? (d.has_3d && d.checks_passed && d.aspect_ratio >= *options.aspect_threshold)
                  : d.status == Status::kFound;
    if (!e.visible) {
      e.outcome = e.found ? Outcome::kFalsePositive : Outcome::kTrueNegative;
      if (e.found && t->negative.empty() && t->tip_in_camera &&
          (d.tip_in_camera - *t->tip_in_camera).norm() <= options.position_tolerance_m) {
        e.outcome = Outcome::kHiddenTipFound;
      }
      ++report.not_visible;
    } else {
      ++report.visible;
      if (!e.found) {
        e.outcome = Outcome::kNotFound;
      } else {
        e.tip_error_m = (d.tip_in_camera - *t->tip_in_camera).norm();
        e.axis_error_deg = t->axis_in_camera ? AngleDeg(d.axis_in_camera, *t->axis_in_camera) : 0.0;
        if (e.tip_error_m > options.position_tolerance_m) {
          e.outcome = Outcome::kWrongPosition;
        } else if (e.axis_error_deg > options.axis_tolerance_deg) {
          e.outcome = Outcome::kWrongOrientation;
        } else {
          e.outcome = Outcome::kSuccess;
        }
        tip_all.push_back(e.tip_error_m * 1000);
        axis_all.push_back(e.axis_error_deg);
        if (e.outcome == Outcome::kSuccess) {
          tip_ok.push_back(e.tip_error_m * 1000);
          axis_ok.push_back(e.axis_error_deg);
        }
        if (const std::optional<Rigid3> truth_tip = truth.HandFromTip(d.grasp);
            truth_tip && d.hand_from_tip) {
          e.tip_error_in_hand = d.hand_from_tip->translation - truth_tip->translation;
          bias += e.tip_error_in_hand * 1000;
        }
      }
    }
    ++report.counts[OutcomeName(e.outcome)];
    report.frames.push_back(e);
  }
  report.success_rate =
      report.visible ? static_cast<double>(report.counts["success"]) / report.visible : 0.0;
  report.false_positive_rate =
      report.not_visible ? static_cast<double>(report.counts["false positive"]) / report.not_visible
                         : 0.0;
  report.tip_error_mm = Stats(tip_all);
  report.axis_error_deg = Stats(axis_all);
  report.tip_error_mm_success = Stats(tip_ok);
  report.axis_error_deg_success = Stats(axis_ok);
  if (!tip_all.empty()) report.tip_bias_in_hand_mm = bias / static_cast<double>(tip_all.size());
  std::vector<double> grasp_tip, grasp_axis;
  for (const auto& [grasp, fused] : tools) {
    GraspEval g;
    g.grasp = grasp;
    const std::optional<Rigid3> truth_tip = truth.HandFromTip(grasp);
    if (fused && truth_tip) {
      g.usable = true;
      g.tip_error_m = (fused->translation - truth_tip->translation).norm();
      g.axis_error_deg =
          AngleDeg(fused->RotationMatrix().col(2), truth_tip->RotationMatrix().col(2));
      grasp_tip.push_back(g.tip_error_m * 1000);
      grasp_axis.push_back(g.axis_error_deg);
    }
    report.grasps.push_back(g);
  }
  report.grasp_tip_error_mm = Stats(grasp_tip);
  report.grasp_axis_error_deg = Stats(grasp_axis);
  return report;
}

nlohmann::ordered_json ReportToJson(const EvalReport& r, const EvalOptions& options) {
  nlohmann::ordered_json j;
  j["tolerances"] = {{"position_m", options.position_tolerance_m},
                     {"axis_deg", options.axis_tolerance_deg}};
  if (options.aspect_threshold) j["aspect_threshold"] = *options.aspect_threshold;
  j["frames_visible"] = r.visible;
  j["frames_not_visible"] = r.not_visible;
  j["counts"] = r.counts;
  j["success_rate"] = r.success_rate;
  j["false_positive_rate"] = r.false_positive_rate;
  j["tip_error_mm"] = StatsJson(r.tip_error_mm);
  j["axis_error_deg"] = StatsJson(r.axis_error_deg);
  j["tip_error_mm_successes"] = StatsJson(r.tip_error_mm_success);
  j["axis_error_deg_successes"] = StatsJson(r.axis_error_deg_success);
  j["tip_bias_in_hand_mm"] = {r.tip_bias_in_hand_mm.x(), r.tip_bias_in_hand_mm.y(),
                              r.tip_bias_in_hand_mm.z()};
  if (!r.grasps.empty()) {
    j["fused_tip_error_mm"] = StatsJson(r.grasp_tip_error_mm);
    j["fused_axis_error_deg"] = StatsJson(r.grasp_axis_error_deg);
    nlohmann::ordered_json g = nlohmann::ordered_json::array();
    for (const GraspEval& e : r.grasps) {
      nlohmann::ordered_json row = {{"grasp", e.grasp}, {"usable", e.usable}};
      if (e.usable) {
        row["tip_error_mm"] = e.tip_error_m * 1000;
        row["axis_error_deg"] = e.axis_error_deg;
      }
      g.push_back(row);
    }
    j["grasps"] = g;
  }
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  for (const FrameEval& e : r.frames) {
    nlohmann::ordered_json row = {
        {"frame", e.frame_id}, {"grasp", e.grasp}, {"outcome", OutcomeName(e.outcome)}};
    if (e.found && e.visible) {
      row["tip_error_mm"] = e.tip_error_m * 1000;
      row["axis_error_deg"] = e.axis_error_deg;
    }
    frames.push_back(row);
  }
  j["frames"] = frames;
  return j;
}

std::vector<RocRow> RocSweep(const dataset::Truth& truth, const std::vector<Detection>& detections,
                             EvalOptions options, double from, double to, double step) {
  std::vector<RocRow> rows;
  const int n = static_cast<int>(std::floor((to - from) / step + 1e-9)) + 1;
  for (int i = 0; i < n; ++i) {
    options.aspect_threshold = from + step * i;
    const EvalReport r = Evaluate(truth, detections, options);
    RocRow row;
    row.threshold = *options.aspect_threshold;
    row.success_rate = r.success_rate;
    row.false_positive_rate = r.false_positive_rate;
    row.success = r.counts.at("success");
    row.not_found = r.counts.at("not found");
    row.wrong_position = r.counts.at("wrong position");
    row.wrong_orientation = r.counts.at("wrong orientation");
    row.false_positives = r.counts.at("false positive");
    rows.push_back(row);
  }
  return rows;
}

}  // namespace toolframe::stereo_tip
