#include "toolframe/cli/flap_command.h"

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "toolframe/articulation/eval.h"
#include "toolframe/articulation/flap.h"
#include "toolframe/articulation/records.h"
#include "toolframe/cli/app.h"
#include "toolframe/cli/command_util.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using articulation::FlapOptions;
using articulation::GraspResult;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json Config(const FlapOptions& o, const std::string& self_mesh) {
  nlohmann::json boxes = nlohmann::json::array();
  for (const articulation::HandBox& b : o.crop.self_boxes)
    boxes.push_back({Vec(b.min_m), Vec(b.max_m)});
  return {{"roi_min_m", Vec(o.crop.roi.min_m)},
          {"roi_max_m", Vec(o.crop.roi.max_m)},
          {"self_boxes_m", boxes},
          {"self_mesh", self_mesh},
          {"self_padding_m", o.crop.self_padding_m},
          {"finger_radius_m", o.crop.finger_radius_m},
          {"normals", articulation::NormalMethodName(o.normals.method)},
          {"normal_smoothing_px", o.normals.smoothing_px},
          {"max_depth_change_factor", o.normals.max_depth_change_factor},
          {"bins", o.bins},
          {"min_part_points", o.clusters.min_points},
          {"max_parts", o.clusters.max_parts},
          {"merge_deg", o.clusters.merge_deg},
          {"max_point_deg", o.clusters.max_point_deg},
          {"largest_region", o.largest_region},
          {"contact_patch_m", o.contact_patch_m},
          {"patch_min_deg", o.patch_min_deg},
          {"patch_face_deg", o.patch_face_deg},
          {"patch_max_view_deg", o.patch_max_view_deg},
          {"angle_reference", o.patch_reference ? "contact patch at rest" : "handle"},
          {"min_spread_deg", o.axis.min_spread_deg},
          {"face_offset_sigma_m", o.axis.face_offset_sigma_m},
          {"axis_window", o.axis_window},
          {"velocity_window", o.velocity_window},
          {"kalman_gain", o.filter.fixed_gain > 0 ? nlohmann::json(o.filter.fixed_gain)
                                                  : nlohmann::json("from variances")},
          {"process_sigma_deg_per_s", o.filter.process_sigma_rad_per_s / kDeg},
          {"gate_sigma", o.filter.gate_sigma},
          {"min_turn_deg", o.min_turn_deg},
          {"theta", o.smooth ? "smoothed offline (final axis)" : "causal filter"}};
}

// The tool: parent the hand, child the flap's contact frame at theta = 0 (origin the contact point
// rotated back to theta 0, x from the hinge toward it, y the hinge axis, z = x cross y); one
// revolute joint, the hinge, moving the child frame "flap".
tool::ToolFrame FlapTool(const std::string& name, const std::string& hand_frame,
                         const GraspResult& g) {
  Eigen::Vector3d x = g.contact0_in_hand_m - g.axis_point_in_hand_m;
  x -= g.axis_in_hand * g.axis_in_hand.dot(x);
  x = x.norm() > 1e-9 ? x.normalized() : g.axis_in_hand.unitOrthogonal();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = g.axis_in_hand;
  r.col(2) = x.cross(g.axis_in_hand);
  tool::ToolFrame f = tool::MakeToolFrame(name, hand_frame, "flap_contact",
                                          Rigid3(r, g.contact0_in_hand_m), "flap");
  tool::Joint j;
  j.type = "revolute";
  j.axis_in_parent = g.axis_in_hand;
  j.point_in_parent_m = g.axis_point_in_hand_m;
  j.angle_rad = g.theta_last_rad;
  j.child_frame = "flap";
  j.range = std::make_pair(g.theta_min_rad, g.theta_max_rad);
  j.extra = {{"l1_in_parent_m", Vec(g.l1_in_hand_m)},
             {"l2_in_parent_m", Vec(g.l2_in_hand_m)},
             {"l1_m", g.l1_in_hand_m.norm()},
             {"l2_m", g.l2_in_hand_m.norm()}};
  f.joints.push_back(j);
  return f;
}

}  // namespace

struct FlapCommands::State {
  CLI::App* run = nullptr;
  CLI::App* eval = nullptr;
  std::string dataset_dir, out_dir, name, self_mesh;
  bool json = false;
  FlapOptions options;
  std::vector<double> roi_min, roi_max;
  std::vector<std::string> self_boxes;
  double self_mesh_scale = 1.0;
  std::string normals = "integral-3d-gradient";
  std::string overlays;
  bool causal = false;
  bool all_regions = false;
  bool handle_reference = false;
  double process_sigma_deg = 0.15 / kDeg;
  // eval
  std::string records_file, tool_file, eval_out;
  bool eval_json = false;
  articulation::FlapEvalOptions eval_options;

  int RunFlap(std::ostream& out, std::ostream& err);
  int RunEval(std::ostream& out, std::ostream& err);
};

FlapCommands::FlapCommands(CLI::App& app, CLI::App& eval) : state_(std::make_unique<State>()) {
  State& s = *state_;
  FlapOptions& o = s.options;
  CLI::App* c = app.add_subcommand(
      "flap", "Paper 3's flap tracker: hinge axis, flap angle, L1, L2, per grasp");
  s.run = c;
  c->add_option("--dataset", s.dataset_dir, "Dataset folder (rgbd frames)")->required();
  c->add_option("--out", s.out_dir, "Output folder (flap.jsonl, tool.json)")->required();
  c->add_flag("--json", s.json, "Print the summary as JSON");
  c->add_option("--name", s.name, "The tool's name");
  c->add_option("--threads", o.threads, "Worker threads over frames (0: all cores)");
  c->add_option("--roi-min", s.roi_min, "Region of interest, hand frame: min corner X,Y,Z, m")
      ->expected(3)
      ->delimiter(',');
  c->add_option("--roi-max", s.roi_max, "Region of interest, hand frame: max corner X,Y,Z, m")
      ->expected(3)
      ->delimiter(',');
  c->add_option("--self-box", s.self_boxes,
                "The robot's own points: a box in the hand frame XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, m "
                "(repeatable)");
  c->add_option("--self-mesh", s.self_mesh,
                "The robot's own points: a mesh (assimp) in the hand frame");
  c->add_option("--self-mesh-scale", s.self_mesh_scale,
                "The mesh's units in metres (0.001 for mm)");
  c->add_option("--self-padding-m", o.crop.self_padding_m, "Self-filter padding, m");
  c->add_option("--finger-radius-m", o.crop.finger_radius_m,
                "The finger capsule (contact to effector) radius, m; 0: off");
  c->add_option("--max-depth-jump-m", o.crop.max_depth_jump_m,
                "Connected components: largest depth step, m");
  c->add_option("--min-component-points", o.crop.min_component_points,
                "Connected components: smallest kept");
  c->add_option(
       "--normals", s.normals,
       "integral-3d-gradient (default), integral-covariance, integral-depth-change or kdtree")
      ->check(CLI::IsMember(
          {"integral-covariance", "integral-3d-gradient", "integral-depth-change", "kdtree"}));
  c->add_option("--normal-smoothing-px", o.normals.smoothing_px, "Integral image: window size, px");
  c->add_option("--max-depth-change-factor", o.normals.max_depth_change_factor,
                "Integral image: depth change factor");
  c->add_option("--kdtree-radius-m", o.normals.kdtree_radius_m,
                "k-d tree normals: neighbourhood radius, m");
  c->add_option("--bins", o.bins, "Normal histogram bins per axis (paper 3: 11)");
  c->add_option("--min-part-points", o.clusters.min_points, "A part has at least this many points");
  c->add_option("--max-parts", o.clusters.max_parts,
                "Largest histogram blobs kept as parts (2: handle and flap)");
  c->add_option("--merge-deg", o.clusters.merge_deg, "Parts whose mean normals are closer are one");
  c->add_option("--max-point-deg", o.clusters.max_point_deg,
                "Points farther from their part's normal are dropped");
  c->add_option("--min-spread-deg", o.axis.min_spread_deg,
                "The flap's planes must span this to define the hinge");
  c->add_option("--face-offset-sigma-m", o.axis.face_offset_sigma_m,
                "Prior sigma of the flap face's offset from the hinge (half thickness); 0: none");
  c->add_option("--axis-window", o.axis_window,
                "The causal axis: the last N frames' planes (0: all)");
  c->add_option("--velocity-window", o.velocity_window, "Contact velocity: frames in the line fit");
  c->add_option("--kalman-gain", o.filter.fixed_gain,
                "Eq. (5)'s fixed gain w (0: from the variances)");
  c->add_option("--process-sigma-deg-per-s", s.process_sigma_deg,
                "Angle filter: process noise, deg/sqrt(s)");
  c->add_option("--gate-sigma", o.filter.gate_sigma,
                "Angle filter: measurements beyond this many sigma are rejected");
  c->add_option("--min-turn-deg", o.min_turn_deg,
                "The flap must turn this far, else the grasp is unusable");
  c->add_option(
      "--contact-patch-m", o.contact_patch_m,
      "Before the normals split: the flap is the plane within this of the contact (0: off)");
  c->add_option("--patch-face-deg", o.patch_face_deg,
                "With the axis known, the patch becomes the face beyond the hinge when within this "
                "(0: never)");
  c->add_option("--patch-max-view-deg", o.patch_max_view_deg,
                "The contact's patch is used only when seen within this of face-on");
  c->add_option("--patch-min-deg", o.patch_min_deg,
                "The contact's patch is the flap when tilted more than this from the reference");
  c->add_flag("--all-regions", s.all_regions,
              "A part keeps all its points, not only its largest connected region");
  c->add_flag("--handle-reference", s.handle_reference,
              "The angle's reference is the handle (first frame's part, then the handle seen "
              "apart), not the first frame's contact patch");
  c->add_flag("--causal", s.causal, "theta_rad is the causal filter's (no offline smoothing pass)");
  c->add_option("--overlays", s.overlays, "Write a PNG per frame coloured by part there");

  CLI::App* e = eval.add_subcommand("flap", "Hinge axis, axis point, L1/L2 and flap angle errors");
  s.eval = e;
  e->add_option("--dataset", s.dataset_dir, "Dataset folder (with truth.json)")->required();
  e->add_option("--records", s.records_file, "flap.jsonl of toolframe flap")->required();
  e->add_option("--tool", s.tool_file, "tool.json of toolframe flap (the final estimates)");
  e->add_option("--out", s.eval_out, "Folder for eval.json");
  e->add_option("--turned-deg", s.eval_options.turned_deg,
                "Axis figures count frames turned at least this far");
  e->add_flag("--json", s.eval_json, "Print the report as JSON");
}

FlapCommands::~FlapCommands() = default;

bool FlapCommands::parsed() const { return state_->run->parsed() || state_->eval->parsed(); }

int FlapCommands::Run(std::ostream& out, std::ostream& err) {
  return state_->run->parsed() ? state_->RunFlap(out, err) : state_->RunEval(out, err);
}

int FlapCommands::State::RunFlap(std::ostream& out, std::ostream& err) {
  FlapOptions& o = options;
  if (!roi_min.empty()) o.crop.roi.min_m = {roi_min[0], roi_min[1], roi_min[2]};
  if (!roi_max.empty()) o.crop.roi.max_m = {roi_max[0], roi_max[1], roi_max[2]};
  for (const std::string& text : self_boxes) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(item, &used));
        if (used != item.size()) v.push_back(NAN);
      } catch (const std::exception&) {
        v.push_back(NAN);
      }
    }
    if (v.size() != 6 ||
        !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) {
      err << "error: --self-box \"" << text
          << "\": expected six numbers XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX\n";
      return kExitBadInput;
    }
    o.crop.self_boxes.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}});
  }
  o.normals.method = *articulation::ParseNormalMethod(normals);
  o.filter.process_sigma_rad_per_s = process_sigma_deg * kDeg;
  o.overlays = overlays;
  o.smooth = !causal;
  o.largest_region = !all_regions;
  o.patch_reference = !handle_reference;
  if (const std::string why = o.Problem(); !why.empty()) {
    err << "error: " << why << "\n";
    return kExitBadInput;
  }
  if (!self_mesh.empty()) {
    try {
      o.crop.self_mesh_samples = articulation::SampleMeshSurface(self_mesh, 0.003, self_mesh_scale);
    } catch (const InputError& e) {
      err << "error: --self-mesh: " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  const std::optional<dataset::Dataset> data = OpenDatasetAndOutput(dataset_dir, out_dir, err);
  if (!data) return kExitBadInput;
  articulation::FlapRun result;
  try {
    result = articulation::RunFlap(*data, o);
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  articulation::WriteFrameRecords(fs::path(out_dir) / "flap.jsonl", result.frames);
  const std::string tool_name = !name.empty()                         ? name
                                : !data->manifest().tool.name.empty() ? data->manifest().tool.name
                                                                      : "tool";
  tool::ToolFile file;
  file.is_array = result.grasps.size() > 1;
  nlohmann::ordered_json summary = nlohmann::ordered_json::array();
  int usable = 0;
  for (const GraspResult& g : result.grasps) {
    tool::ToolFrame f = g.usable ? FlapTool(tool_name, data->manifest().hand_frame, g)
                                 : tool::MakeToolFrame(tool_name, data->manifest().hand_frame,
                                                       "flap_contact", Rigid3::Identity(), "flap");
    if (!g.grasp.empty() || file.is_array)
      f.grasp = g.grasp.empty() ? std::string("default") : g.grasp;
    f.provenance.dataset_name = data->manifest().name;
    f.provenance.config = Config(o, self_mesh);
    f.quality.usable = g.usable;
    f.quality.reason = g.reason;
    f.quality.views_used = g.frames_flap_visible;
    f.quality.views_rejected = g.frames - g.frames_flap_visible;
    nlohmann::ordered_json s = {{"grasp", g.grasp},
                                {"frames", g.frames},
                                {"frames_failed", g.frames_failed},
                                {"flap_visible", g.frames_flap_visible}};
    if (g.usable) {
      ++usable;
      f.quality.residual_rms_m = g.axis_residual_m;
      f.quality.extra = {{"axis_spread_deg", g.axis_spread_deg},
                         {"planes_used", g.planes_used},
                         {"frames_failed", g.frames_failed}};
      s["axis_in_hand"] = Vec(g.axis_in_hand);
      s["axis_point_in_hand_mm"] = Vec(g.axis_point_in_hand_m * 1000.0);
      s["l1_mm"] = g.l1_in_hand_m.norm() * 1000.0;
      s["l2_mm"] = g.l2_in_hand_m.norm() * 1000.0;
      s["theta_range_deg"] = {g.theta_min_rad / kDeg, g.theta_max_rad / kDeg};
      s["axis_spread_deg"] = g.axis_spread_deg;
    } else {
      s["reason"] = g.reason;
    }
    file.tools.push_back(f);
    summary.push_back(s);
  }
  tool::WriteToolFile(fs::path(out_dir) / "tool.json", file);
  if (json) {
    out << nlohmann::ordered_json({{"grasps", summary}, {"usable", usable}}).dump(2) << "\n";
  } else {
    out << "flap: " << result.frames.size() << " frames, " << result.grasps.size() << " grasps, "
        << usable << " usable\n";
    for (const auto& s : summary) {
      out << "  grasp " << s["grasp"].get<std::string>() << ": ";
      if (s.contains("reason")) {
        out << "not usable: " << s["reason"].get<std::string>() << "\n";
      } else {
        out << "L1 " << FormatFixed(s["l1_mm"].get<double>(), 1) << " mm, L2 "
            << FormatFixed(s["l2_mm"].get<double>(), 1) << " mm, theta "
            << FormatFixed(s["theta_range_deg"][0].get<double>(), 1) << ".."
            << FormatFixed(s["theta_range_deg"][1].get<double>(), 1) << " deg, planes spread "
            << FormatFixed(s["axis_spread_deg"].get<double>(), 1) << " deg\n";
      }
    }
    out << "wrote " << (fs::path(out_dir) / "flap.jsonl").string() << " and "
        << (fs::path(out_dir) / "tool.json").string() << "\n";
  }
  return usable > 0 ? kExitOk : kExitFailed;
}

int FlapCommands::State::RunEval(std::ostream& out, std::ostream& err) {
  try {
    const dataset::Dataset data = dataset::Dataset::Open(dataset_dir);
    if (!data.has_truth()) {
      err << "error: " << data.truth_path().string()
          << ": no truth.json (evaluation needs the hinge truth)\n";
      return kExitBadInput;
    }
    const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
    const std::vector<articulation::FrameRecord> records =
        articulation::ReadFrameRecords(records_file);
    std::vector<articulation::FinalEstimate> finals;
    if (!tool_file.empty()) {
      const tool::ToolFile tf = tool::ReadToolFile(tool_file);
      for (const tool::ToolFrame& t : tf.tools) {
        articulation::FinalEstimate fe;
        fe.grasp = t.grasp.value_or("");
        if (fe.grasp == "default") fe.grasp = "";
        fe.usable = t.quality.usable && !t.joints.empty();
        if (fe.usable) {
          fe.axis_in_hand = t.joints.front().axis_in_parent;
          fe.point_in_hand_m = t.joints.front().point_in_parent_m;
        }
        finals.push_back(fe);
      }
    }
    const articulation::FlapEvalReport report =
        articulation::EvaluateFlap(data, truth, records, finals, eval_options);
    const nlohmann::ordered_json j = articulation::FlapReportToJson(report, eval_options);
    if (!eval_out.empty()) {
      fs::create_directories(eval_out);
      WriteFileAtomic(fs::path(eval_out) / "eval.json", j.dump(2) + "\n");
    }
    if (eval_json) {
      out << j.dump(2) << "\n";
    } else {
      out << "flap eval: " << report.grasps.size() << " grasps (" << report.grasps_usable
          << " usable tool files)\n"
          << "  axis direction error (turned >= " << eval_options.turned_deg << " deg): median "
          << FormatFixed(report.axis_error_deg.median, 2) << ", p95 "
          << FormatFixed(report.axis_error_deg.p95, 2) << ", max "
          << FormatFixed(report.axis_error_deg.max, 2) << " deg; within "
          << eval_options.axis_tolerance_deg
          << " deg: " << FormatFixed(100 * report.axis_within_tolerance, 1) << " %\n"
          << "  axis point error: median " << FormatFixed(report.point_error_mm.median, 2)
          << ", p95 " << FormatFixed(report.point_error_mm.p95, 2) << " mm; within "
          << eval_options.point_tolerance_mm
          << " mm: " << FormatFixed(100 * report.point_within_tolerance, 1) << " %\n"
          << "  converged (every later frame within tolerance): axis in "
          << report.grasps_axis_converged << "/" << report.grasps.size() << " grasps, median turn "
          << FormatFixed(report.axis_converged_deg.median, 1) << " deg, max "
          << FormatFixed(report.axis_converged_deg.max, 1) << "; point in "
          << report.grasps_point_converged << "/" << report.grasps.size() << ", median turn "
          << FormatFixed(report.point_converged_deg.median, 1) << " deg, max "
          << FormatFixed(report.point_converged_deg.max, 1) << "\n"
          << "  L1/L2 error: median " << FormatFixed(report.foot_error_mm.median, 2) << ", p95 "
          << FormatFixed(report.foot_error_mm.p95, 2) << " mm\n"
          << "  theta RMS: " << FormatFixed(report.theta_rms_deg, 2) << " deg (invisible frames "
          << FormatFixed(report.theta_rms_invisible_deg, 2) << " deg); per grasp max "
          << FormatFixed(report.grasp_theta_rms_deg.max, 2) << "; causal filter "
          << FormatFixed(report.theta_causal_rms_deg, 2) << " deg\n";
      if (!tool_file.empty()) {
        out << "  final axis error: median " << FormatFixed(report.final_axis_error_deg.median, 2)
            << ", max " << FormatFixed(report.final_axis_error_deg.max, 2) << " deg; point median "
            << FormatFixed(report.final_point_error_mm.median, 2) << ", max "
            << FormatFixed(report.final_point_error_mm.max, 2) << " mm\n";
      }
    }
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace toolframe::cli
