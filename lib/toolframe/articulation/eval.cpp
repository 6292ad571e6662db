#include "toolframe/articulation/eval.h"

#include <cmath>
#include <map>

#include "toolframe/articulation/stages.h"
#include "toolframe/core/error.h"

namespace toolframe::articulation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& point,
                      const Eigen::Vector3d& dir) {
  Eigen::Vector3d d = p - point;
  d -= dir * dir.dot(d);
  return d.norm();
}

Eigen::Vector3d Foot(const Eigen::Vector3d& p, const Eigen::Vector3d& point,
                     const Eigen::Vector3d& dir) {
  return point + dir * dir.dot(p - point);
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

}  // namespace

FlapEvalReport EvaluateFlap(const dataset::Dataset& dataset, const dataset::Truth& truth,
                            const std::vector<FrameRecord>& records,
                            const std::vector<FinalEstimate>& finals,
                            const FlapEvalOptions& options) {
  std::map<std::string, std::size_t> index;
  for (const dataset::Frame& f : dataset.frames()) index[f.id] = f.index;
  std::vector<std::string> order;
  std::map<std::string, std::vector<const FrameRecord*>> by_grasp;
  for (const FrameRecord& r : records) {
    if (!index.count(r.frame_id)) {
      throw InputError(
          dataset.manifest_path().string(), "frame \"" + r.frame_id + "\"",
          "the records name a frame the dataset does not have (records of another dataset?)");
    }
    const dataset::TruthFrame* t = truth.FindFrame(r.frame_id);
    if (t == nullptr || !t->hinge) {
      throw InputError(dataset.truth_path().string(), "frame \"" + r.frame_id + "\"",
                       "no hinge truth for this frame");
    }
    if (!by_grasp.count(r.grasp)) order.push_back(r.grasp);
    by_grasp[r.grasp].push_back(&r);
  }
  FlapEvalReport report;
  std::vector<double> all_axis, all_point, all_foot, all_theta, all_theta_invisible,
      all_theta_causal;
  int all_turned = 0, all_axis_ok = 0, all_point_ok = 0;
  for (const std::string& grasp : order) {
    GraspFlapEval g;
    g.grasp = grasp;
    std::vector<double> axis_err, point_err, foot_err, eff_err, theta_err, theta_inv, theta_causal;
    std::vector<double> turn_deg, all_axis_err, all_point_err;  // every frame with an estimate
    const std::vector<const FrameRecord*>& recs = by_grasp[grasp];
    const double angle0 = truth.FindFrame(recs.front()->frame_id)->hinge->angle_rad;
    // Sign of the estimated axis relative to the truth's: the final estimate's, else the last
    // valid causal one's (the angle is right-handed about each, so it flips with the axis).
    double sign = 1.0;
    const FinalEstimate* fin = nullptr;
    for (const FinalEstimate& f : finals) {
      if (f.grasp == grasp) fin = &f;
    }
    {
      Eigen::Vector3d k_est = Eigen::Vector3d::Zero();
      const dataset::Frame* frame = nullptr;
      for (const FrameRecord* r : recs) {
        if (r->axis_valid) k_est = r->axis_in_hand, frame = &dataset.frame(index.at(r->frame_id));
      }
      if (fin && fin->usable)
        k_est = fin->axis_in_hand, frame = &dataset.frame(index.at(recs.back()->frame_id));
      if (frame) {
        const Eigen::Vector3d k_true = truth.FindFrame(frame->id)->hinge->axis_in_camera;
        sign = (frame->camera_from_hand.rotation * k_est).dot(k_true) < 0 ? -1.0 : 1.0;
      }
    }
    for (const FrameRecord* r : recs) {
      const dataset::Frame& f = dataset.frame(index.at(r->frame_id));
      const dataset::TruthFrame& t = *truth.FindFrame(r->frame_id);
      const dataset::HingeTruth& h = *t.hinge;
      ++g.frames;
      const double th_err = sign * r->theta_rad - h.angle_rad;
      theta_err.push_back(th_err / kDeg);
      theta_causal.push_back((sign * r->theta_causal_rad - h.angle_rad) / kDeg);
      // Truth's flap visibility when the synth wrote it, else the tracker's.
      const bool visible = t.flap_visible.value_or(r->flap_visible);
      if (!visible) theta_inv.push_back(th_err / kDeg), ++g.frames_invisible;
      if (r->axis_valid) {
        const Eigen::Vector3d k = f.camera_from_hand.rotation * r->axis_in_hand;
        const Eigen::Vector3d p = f.camera_from_hand * r->axis_point_in_hand_m;
        turn_deg.push_back(std::abs(h.angle_rad - angle0) / kDeg);
        all_axis_err.push_back(LineAngle(k, h.axis_in_camera) / kDeg);
        all_point_err.push_back(DistanceToLine(p, h.point_in_camera, h.axis_in_camera) * 1000.0);
      }
      if (std::abs(h.angle_rad - angle0) < options.turned_deg * kDeg) continue;
      ++g.frames_turned;
      if (!r->axis_valid) continue;
      ++g.frames_axis_valid;
      const Eigen::Vector3d k = f.camera_from_hand.rotation * r->axis_in_hand;
      const Eigen::Vector3d p = f.camera_from_hand * r->axis_point_in_hand_m;
      axis_err.push_back(LineAngle(k, h.axis_in_camera) / kDeg);
      point_err.push_back(DistanceToLine(p, h.point_in_camera, h.axis_in_camera) * 1000.0);
      if (f.contact_in_camera) {
        // L1 = F - hand and L2 = F - contact share their error: the foot F of the contact on the
        // axis is the only estimated point.
        const Eigen::Vector3d foot_est = Foot(*f.contact_in_camera, p, k);
        const Eigen::Vector3d foot_true =
            Foot(*f.contact_in_camera, h.point_in_camera, h.axis_in_camera);
        foot_err.push_back((foot_est - foot_true).norm() * 1000.0);
      }
      if (f.effector_in_camera) {
        if (t.l1_m)
          eff_err.push_back(std::abs(DistanceToLine(*f.effector_in_camera, p, k) - *t.l1_m) *
                            1000.0);
      }
    }
    g.axis_error_deg = ComputeStats(axis_err);
    g.point_error_mm = ComputeStats(point_err);
    g.foot_error_mm = ComputeStats(foot_err);
    g.effector_distance_error_mm = ComputeStats(eff_err);
    int axis_ok = 0, point_ok = 0;
    for (double e : axis_err) axis_ok += e <= options.axis_tolerance_deg;
    for (double e : point_err) point_ok += e <= options.point_tolerance_mm;
    g.axis_within_tolerance =
        g.frames_turned > 0 ? static_cast<double>(axis_ok) / g.frames_turned : 0.0;
    g.point_within_tolerance =
        g.frames_turned > 0 ? static_cast<double>(point_ok) / g.frames_turned : 0.0;
    // Convergence: the turn of the first frame after the last one out of tolerance.
    auto converged = [&](const std::vector<double>& err, double tol) -> std::optional<double> {
      if (err.empty() || err.back() > tol) return std::nullopt;
      std::size_t first = 0;
      for (std::size_t i = 0; i < err.size(); ++i) {
        if (err[i] > tol) first = i + 1;
      }
      return turn_deg[first];
    };
    g.axis_converged_deg = converged(all_axis_err, options.axis_tolerance_deg);
    g.point_converged_deg = converged(all_point_err, options.point_tolerance_mm);
    g.theta_rms_deg = Rms(theta_err);
    g.theta_causal_rms_deg = Rms(theta_causal);
    g.theta_rms_invisible_deg = Rms(theta_inv);
    for (double e : theta_err) g.theta_max_error_deg = std::max(g.theta_max_error_deg, std::abs(e));
    if (fin) {
      g.has_final = true;
      g.final_usable = fin->usable;
      if (fin->usable) {
        const dataset::Frame& f = dataset.frame(index.at(recs.back()->frame_id));
        const dataset::HingeTruth& h = *truth.FindFrame(f.id)->hinge;
        const Eigen::Vector3d k = f.camera_from_hand.rotation * fin->axis_in_hand;
        g.final_axis_error_deg = LineAngle(k, h.axis_in_camera) / kDeg;
        g.final_point_error_mm = DistanceToLine(f.camera_from_hand * fin->point_in_hand_m,
                                                h.point_in_camera, h.axis_in_camera) *
                                 1000.0;
        ++report.grasps_usable;
      }
    }
    all_axis.insert(all_axis.end(), axis_err.begin(), axis_err.end());
    all_point.insert(all_point.end(), point_err.begin(), point_err.end());
    all_foot.insert(all_foot.end(), foot_err.begin(), foot_err.end());
    all_theta.insert(all_theta.end(), theta_err.begin(), theta_err.end());
    all_theta_causal.insert(all_theta_causal.end(), theta_causal.begin(), theta_causal.end());
    all_theta_invisible.insert(all_theta_invisible.end(), theta_inv.begin(), theta_inv.end());
    all_turned += g.frames_turned, all_axis_ok += axis_ok, all_point_ok += point_ok;
    report.grasps.push_back(g);
  }
  report.axis_error_deg = ComputeStats(all_axis);
  report.point_error_mm = ComputeStats(all_point);
  report.foot_error_mm = ComputeStats(all_foot);
  report.axis_within_tolerance =
      all_turned > 0 ? static_cast<double>(all_axis_ok) / all_turned : 0.0;
  report.point_within_tolerance =
      all_turned > 0 ? static_cast<double>(all_point_ok) / all_turned : 0.0;
  report.theta_rms_deg = Rms(all_theta);
  report.theta_causal_rms_deg = Rms(all_theta_causal);
  report.theta_rms_invisible_deg = Rms(all_theta_invisible);
  std::vector<double> fa, fp, gt, ac, pc;
  for (const GraspFlapEval& g : report.grasps) {
    if (g.axis_converged_deg) ac.push_back(*g.axis_converged_deg), ++report.grasps_axis_converged;
    if (g.point_converged_deg)
      pc.push_back(*g.point_converged_deg), ++report.grasps_point_converged;
    if (g.final_usable) fa.push_back(g.final_axis_error_deg), fp.push_back(g.final_point_error_mm);
    gt.push_back(g.theta_rms_deg);
  }
  report.final_axis_error_deg = ComputeStats(fa);
  report.final_point_error_mm = ComputeStats(fp);
  report.grasp_theta_rms_deg = ComputeStats(gt);
  report.axis_converged_deg = ComputeStats(ac);
  report.point_converged_deg = ComputeStats(pc);
  return report;
}

nlohmann::ordered_json FlapReportToJson(const FlapEvalReport& r, const FlapEvalOptions& o) {
  nlohmann::ordered_json j;
  j["format"] = "toolframe.flap-eval/1";
  j["tolerances"] = {{"turned_deg", o.turned_deg},
                     {"axis_deg", o.axis_tolerance_deg},
                     {"point_mm", o.point_tolerance_mm}};
  j["grasps"] = r.grasps.size();
  j["grasps_usable"] = r.grasps_usable;
  j["axis_error_deg"] = StatsToJson(r.axis_error_deg);
  j["axis_within_tolerance"] = r.axis_within_tolerance;
  j["axis_point_error_mm"] = StatsToJson(r.point_error_mm);
  j["axis_point_within_tolerance"] = r.point_within_tolerance;
  j["l1_l2_error_mm"] = StatsToJson(r.foot_error_mm);
  j["theta_rms_deg"] = r.theta_rms_deg;
  j["theta_rms_invisible_deg"] = r.theta_rms_invisible_deg;
  j["theta_causal_rms_deg"] = r.theta_causal_rms_deg;
  j["grasp_theta_rms_deg"] = StatsToJson(r.grasp_theta_rms_deg);
  j["axis_converged_turn_deg"] = StatsToJson(r.axis_converged_deg);
  j["grasps_axis_converged"] = r.grasps_axis_converged;
  j["axis_point_converged_turn_deg"] = StatsToJson(r.point_converged_deg);
  j["grasps_axis_point_converged"] = r.grasps_point_converged;
  j["final_axis_error_deg"] = StatsToJson(r.final_axis_error_deg);
  j["final_axis_point_error_mm"] = StatsToJson(r.final_point_error_mm);
  nlohmann::ordered_json gs = nlohmann::ordered_json::array();
  for (const GraspFlapEval& g : r.grasps) {
    nlohmann::ordered_json x = {
        {"grasp", g.grasp},
        {"frames", g.frames},
        {"frames_turned", g.frames_turned},
        {"frames_axis_valid", g.frames_axis_valid},
        {"frames_invisible", g.frames_invisible},
        {"axis_error_deg", StatsToJson(g.axis_error_deg)},
        {"axis_within_tolerance", g.axis_within_tolerance},
        {"axis_point_error_mm", StatsToJson(g.point_error_mm)},
        {"axis_point_within_tolerance", g.point_within_tolerance},
        {"l1_l2_error_mm", StatsToJson(g.foot_error_mm)},
        {"effector_distance_error_mm", StatsToJson(g.effector_distance_error_mm)},
        {"theta_rms_deg", g.theta_rms_deg},
        {"theta_rms_invisible_deg", g.theta_rms_invisible_deg},
        {"theta_causal_rms_deg", g.theta_causal_rms_deg},
        {"theta_max_error_deg", g.theta_max_error_deg}};
    x["axis_converged_turn_deg"] =
        g.axis_converged_deg ? nlohmann::json(*g.axis_converged_deg) : nlohmann::json(nullptr);
    x["axis_point_converged_turn_deg"] =
        g.point_converged_deg ? nlohmann::json(*g.point_converged_deg) : nlohmann::json(nullptr);
    if (g.has_final) {
      x["final_usable"] = g.final_usable;
      if (g.final_usable) {
        x["final_axis_error_deg"] = g.final_axis_error_deg;
        x["final_axis_point_error_mm"] = g.final_point_error_mm;
      }
    }
    gs.push_back(x);
  }
  j["per_grasp"] = gs;
  return j;
}

}  // namespace toolframe::articulation
