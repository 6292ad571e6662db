#include "toolframe/cli/sim_command.h"

#include <CLI/CLI.hpp>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "toolframe/cli/app.h"
#include "toolframe/control/tactile_map.h"
#include "toolframe/control/tool_chain.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/sim/contact.h"
#include "toolframe/sim/flip.h"
#include "toolframe/sim/pencil.h"
#include "toolframe/sim/reach.h"
#include "toolframe/sim/servo.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;

struct Run {
  std::string name;
  sim::AvoidanceMode mode;
  double beta_max;
  bool guard;
};

nlohmann::ordered_json Metrics(const sim::ReachResult& r) {
  return {{"final_tip_error_m", r.final_tip_error_m},
          {"min_clearance_m", r.min_clearance_m},
          {"min_joint_limit_margin_rad", r.min_limit_margin_rad},
          {"time_to_reach_s",
           r.time_to_reach_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.time_to_reach_s)},
          {"tip_path_length_m", r.path_length_m},
          {"max_tool_axis_error_deg", r.max_axis_error_deg}};
}

}  // namespace

struct SimCommands::State {
  CLI::App* reach = nullptr;
  CLI::App* drill = nullptr;
  CLI::App* servo = nullptr;
  CLI::App* contact = nullptr;
  CLI::App* edge = nullptr;
  CLI::App* pencil = nullptr;
  CLI::App* flip = nullptr;
  sim::FlipOptions flip_options;
  int flip_trials = 10;
  std::string flip_roll = "vision";
  bool flip_no_centring = false;
  int RunFlip(std::ostream& out, std::ostream& err) const;
  sim::PencilOptions pencil_options;
  int pencil_trials = 20;
  std::string pencil_record, pencil_map;
  int RunPencil(std::ostream& out, std::ostream& err) const;
  sim::EdgeOptions edge_options;
  int edge_trials = 5;
  int RunEdge(std::ostream& out, std::ostream& err) const;
  sim::ContactOptions contact_options;
  int contact_trials = 20;
  int RunContact(std::ostream& out, std::ostream& err) const;
  sim::ServoOptions servo_options;
  int RunServo(std::ostream& out, std::ostream& err) const;
  std::string out_dir, robots_dir;
  double duration_s = 12.0;
  sim::DrillOptions drill_options;
  std::string drill_dataset, drill_tools;
  int RunDrill(std::ostream& out, std::ostream& err) const;
};

namespace {

// A scenario's bad input (an unreadable model, a bad option): one error line, exit 2.
int Refused(const std::exception& e, std::ostream& err) {
  if (!dynamic_cast<const InputError*>(&e) && !dynamic_cast<const std::invalid_argument*>(&e))
    throw;  // not bad input: the app's top level reports it
  err << "error: " << e.what() << "\n";
  return kExitBadInput;
}

// The output folder, created once the run has something to write.
bool MakeOutput(const std::string& dir, std::ostream& err) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) err << "error: " << dir << ": cannot create the folder: " << ec.message() << "\n";
  return !ec;
}

// The mean of a trial statistic, NaN when no trial gave one (printed and written as such).
double MeanOrNan(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

nlohmann::ordered_json Summary(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * v.size())) - 1)];
  };
  return {
      {"median", v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2])},
      {"p95", at(0.95)},
      {"max", v.back()}};
}

}  // namespace

int SimCommands::State::RunDrill(std::ostream& out, std::ostream& err) const {
  std::vector<sim::DrillGrasp> grasps;
  sim::DrillOptions options = drill_options;
  options.robots_dir = robots_dir;
  try {
    if (!drill_dataset.empty()) {
      // The dataset's grasps: the plant holds each truth; the nominal frame is their chordal
      // mean (one fixed frame for every grasp: what a controller has without a per-grasp
      // estimate); the estimate is the tool file's tool of that grasp when usable.
      const dataset::Truth truth = dataset::ReadTruth(fs::path(drill_dataset) / "truth.json");
      std::map<std::string, control::Pose> estimates;
      if (!drill_tools.empty()) {
        for (const tool::ToolFrame& t : tool::ReadToolFile(drill_tools).tools) {
          if (t.quality.usable && t.grasp)
            estimates[*t.grasp] = control::ToPose(t.parent_from_child);
        }
      }
      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& [id, t] : truth.grasps) {
        sim::DrillGraspFrames g;
        g.grasp = id;
        g.truth = control::ToPose(t);
        if (const auto e = estimates.find(id); e != estimates.end()) g.estimate = e->second;
        options.given.push_back(g);
        sum += g.truth.rotation;
        mean += g.truth.translation;
      }
      if (options.given.empty())
        throw InputError((fs::path(drill_dataset) / "truth.json").string(), "/grasps",
                         "no grasp with a hand_from_tip");
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
      if (r.determinant() < 0) {
        Eigen::Matrix3d u = svd.matrixU();
        u.col(2) *= -1;
        r = u * svd.matrixV().transpose();
      }
      options.nominal.rotation = r;
      options.nominal.translation = mean / static_cast<double>(options.given.size());
    }
    grasps = sim::RunDrill(options);
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  std::vector<double> nominal, truth, nominal_axis, true_axis, estimated, estimated_axis, force,
      height;
  int without_estimate = 0;
  std::ostringstream csv;
  csv << "grasp,rotation_deg,nominal_error_m,true_error_m,nominal_axis_error_deg,"
         "true_axis_error_deg,estimated_error_m,estimated_axis_error_deg\n";
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const sim::DrillGrasp& g = grasps[i];
    nominal.push_back(g.nominal_error_m);
    truth.push_back(g.true_error_m);
    nominal_axis.push_back(g.nominal_axis_error_deg);
    true_axis.push_back(g.true_axis_error_deg);
    force.push_back(g.true_push_force_n);
    height.push_back(g.true_tip_height_m);
    if (g.estimated_error_m) {
      estimated.push_back(*g.estimated_error_m);
      estimated_axis.push_back(*g.estimated_axis_error_deg);
    } else {
      ++without_estimate;
    }
    csv << g.grasp << "," << g.rotation_deg << "," << g.nominal_error_m << "," << g.true_error_m
        << "," << g.nominal_axis_error_deg << "," << g.true_axis_error_deg << ","
        << (g.estimated_error_m ? std::to_string(*g.estimated_error_m) : "") << ","
        << (g.estimated_axis_error_deg ? std::to_string(*g.estimated_axis_error_deg) : "") << "\n";
  }
  const nlohmann::ordered_json n = Summary(nominal), t = Summary(truth);
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "drill";
  const bool given = !options.given.empty();
  report["setup"] =
      given ? nlohmann::ordered_json{{"dataset", drill_dataset},
                                     {"tools", drill_tools},
                                     {"grasps", grasps.size()},
                                     {"nominal", "the chordal mean of the grasps' truths"}}
            : nlohmann::ordered_json{{"grasps", drill_options.grasps},
                                     {"seed", drill_options.seed},
                                     {"max_rotation_deg", drill_options.max_rotation_deg},
                                     {"bit_length_m", 0.20},
                                     {"pivot_from_palm_m", 0.06}};
  const nlohmann::ordered_json e =
      estimated.empty()
          ? nlohmann::ordered_json{{"median", nullptr}, {"p95", nullptr}, {"max", nullptr}}
          : Summary(estimated);
  report["metrics"] = {
      {"placement_error_median_m",
       {{"nominal", n["median"]}, {"estimated", e["median"]}, {"true", t["median"]}}},
      {"placement_error_p95_m",
       {{"nominal", n["p95"]}, {"estimated", e["p95"]}, {"true", t["p95"]}}},
      {"placement_error_max_m",
       {{"nominal", n["max"]}, {"estimated", e["max"]}, {"true", t["max"]}}},
      {"bit_axis_error_median_deg",
       {{"nominal", Summary(nominal_axis)["median"]},
        {"estimated", estimated_axis.empty() ? nlohmann::ordered_json(nullptr)
                                             : Summary(estimated_axis)["median"]},
        {"true", Summary(true_axis)["median"]}}},
      {"grasps_without_estimate", without_estimate},
      {"push_force_median_n", Summary(force)["median"]},
      {"tip_height_at_push_median_m", Summary(height)["median"]}};
  if (estimated.empty())
    report["estimated_missing"] = given
                                      ? "no usable tool in --tools for these grasps"
                                      : "drawn grasps: give --dataset and --tools for an estimate";
  // The controller places the true frame within 3 mm; with an estimate, its median too.
  const bool pass = t["median"].get<double>() <= 0.003 &&
                    (estimated.empty() || e["median"].get<double>() <= 0.003);
  report["pass"] = pass;
  WriteFileAtomic(fs::path(out_dir) / "grasps.csv", csv.str());
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "sim drill, " << grasps.size() << " grasps: placement error median nominal "
      << n["median"].get<double>() * 1000 << " mm, true frame " << t["median"].get<double>() * 1000
      << " mm";
  if (!estimated.empty())
    out << ", estimated " << e["median"].get<double>() * 1000 << " mm (" << without_estimate
        << " grasps without an estimate)";
  out << "\n";
  out << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

SimCommands::SimCommands(CLI::App& app) : state_(std::make_unique<State>()) {
  CLI::App* sim = app.add_subcommand(
      "sim", "Closed-loop checks of the control runtime in MuJoCo (docs/sim.md)");
  sim->require_subcommand(1);
  State& s = *state_;
  s.reach = sim->add_subcommand(
      "reach",
      "Tip to a target, tool axis vertical, joint limits, an obstacle: strict hierarchy vs the "
      "relaxed scheme (paper 4 eqs. 2-10)");
  // Every scenario: its output folder (required) and the robot models' folder.
  auto add_out_and_robots = [&s](CLI::App* c, const std::string& outputs) {
    c->add_option("--out", s.out_dir, "Output folder (" + outputs + ")")->required();
    c->add_option("--robots", s.robots_dir, "Folder with kuka_lwr4.xml (default: robots/)");
  };
  add_out_and_robots(s.reach, "report.json, trace-<run>.csv");
  s.reach->add_option("--duration-s", s.duration_s, "Simulated time per run");
  s.drill = sim->add_subcommand(
      "drill",
      "Paper 1 sec. 4.2: the bit's tip to a target on a block over grasps rotated +-26 deg, "
      "with the nominal and the true tool frame");
  add_out_and_robots(s.drill, "report.json, grasps.csv");
  s.drill->add_option("--grasps", s.drill_options.grasps, "Grasps drawn");
  s.drill->add_option("--seed", s.drill_options.seed, "Random seed of the grasps");
  s.drill->add_option("--max-rotation-deg", s.drill_options.max_rotation_deg,
                      "Grasp rotation, uniform +-");
  s.drill->add_option("--dataset", s.drill_dataset,
                      "Instead of drawn grasps: a dataset's grasps (truth.json's hand_from_tip)");
  s.drill->add_option("--tools", s.drill_tools,
                      "With --dataset: the estimated tool file, one tool per grasp (stereo-tip)");
  s.servo = sim->add_subcommand(
      "visual-servo",
      "Paper 2 sec. VI: virtual springs on the visually re-estimated tip and on the hand, with a "
      "tool file 2 cm off");
  add_out_and_robots(s.servo, "report.json, trace-<run>.csv");
  s.servo->add_option("--tool-error-m", s.servo_options.tool_error_m,
                      "The tool file's tip error (sideways)");
  s.servo->add_option("--pixel-noise", s.servo_options.pixel_noise, "Detection noise, px");
  s.servo->add_option("--seed", s.servo_options.seed, "Random seed of the detection noise");
  s.contact = sim->add_subcommand(
      "contact",
      "Paper 4 sec. 4.1 / Table 1: the tactile array keeps a contact at its centre with a given "
      "pressure on a rigid pen, a foam box and a soft ball");
  add_out_and_robots(s.contact, "report.json, trace-<object>.csv");
  s.contact->add_option("--trials", s.contact_trials, "Trials per object (paper 4: 20)")
      ->capture_default_str();
  s.contact->add_option("--seed", s.contact_options.seed, "First trial's seed (offsets, noise)")
      ->capture_default_str();
  s.contact->add_option("--target-kpa", s.contact_options.target_kpa, "Pressure to keep")
      ->capture_default_str();
  s.contact->add_option("--servo-s", s.contact_options.servo_s, "Simulated time after contact")
      ->capture_default_str();
  s.contact
      ->add_option("--steady-s", s.contact_options.steady_s,
                   "The statistics' window after the response")
      ->capture_default_str();
  s.pencil = sim->add_subcommand(
      "pencil",
      "Paper 1 sec. 5: a pencil in an unknown place between two 2 x 2 force-sensor arrays draws "
      "on a surface of unknown slope with a bump, its height from the learned tactile map");
  add_out_and_robots(s.pencil, "report.json, trace.csv");
  s.pencil->add_option("--trials", s.pencil_trials, "Placements and slopes drawn")
      ->capture_default_str();
  s.pencil->add_option("--seed", s.pencil_options.seed, "First trial's seed")
      ->capture_default_str();
  s.pencil->add_option("--max-slope-deg", s.pencil_options.max_slope_deg, "Slope, uniform +-")
      ->capture_default_str();
  s.pencil->add_option("--control-hz", s.pencil_options.control_hz, "Eq. (10)'s rate")
      ->capture_default_str();
  s.pencil->add_option("--record", s.pencil_record,
                       "Write the first trial's exploration here as a tactile dataset (the input "
                       "of `toolframe tactile learn`)");
  s.pencil->add_option("--map", s.pencil_map,
                       "Draw with this map file (`toolframe tactile learn`'s) instead of the one "
                       "learnt in memory; a map fits one grasp: use it with that trial's --seed");
  s.flip = sim->add_subcommand(
      "flip",
      "Paper 3 sec. III-A: the curved fingertip flips a hinged flap, keeping the contact (eq. 1) "
      "and rolling its normal onto the flap's (eq. 3, from a model of the flap tracker)");
  add_out_and_robots(s.flip, "report.json, trace.csv");
  s.flip->add_option("--trials", s.flip_trials, "Flaps (each its own size, hinge and pose)")
      ->capture_default_str();
  s.flip->add_option("--seed", s.flip_options.seed, "First flap's seed")->capture_default_str();
  s.flip
      ->add_option("--roll", s.flip_roll,
                   "What rolls the fingertip while flipping: vision (eq. 3), tactile (eq. 1's "
                   "w_z), none")
      ->check(CLI::IsMember({"vision", "tactile", "none"}))
      ->capture_default_str();
  s.flip->add_flag(
      "--rate-feedforward", s.flip_options.rate_feedforward,
      "toolframe's addition to eq. 3: the flap's rate (eq. 6) fed forward to the roll");
  s.flip->add_flag("--no-centring", s.flip_no_centring,
                   "Phase 2 keeps the start's 10-25 deg misalignment (eq. 3 removes it)");
  s.flip
      ->add_option("--push-speed", s.flip_options.push_speed,
                   "Feed-forward along the pad's normal, m/s")
      ->capture_default_str();
  s.flip->add_option("--goal-deg", s.flip_options.goal_deg, "The flap's turn that ends the flip")
      ->capture_default_str();
  s.flip->add_option("--kp-vision", s.flip_options.kp_vision, "Eq. (3)'s k_Pv, 1/s")
      ->capture_default_str();
  s.flip
      ->add_option("--kp-roll", s.flip_options.kp_roll,
                   "Eq. (1) gain: the contact's x to the roll w_z, rad/s per m")
      ->capture_default_str();
  s.flip
      ->add_option("--kp-tilt", s.flip_options.kp_tilt,
                   "Eq. (1) gain: the contact's z to the tilt w_x, rad/s per m")
      ->capture_default_str();
  s.flip
      ->add_option("--normal-noise-deg", s.flip_options.normal_noise_deg,
                   "The tracker's normal noise face-on, deg")
      ->capture_default_str();
  s.edge = sim->add_subcommand(
      "edge",
      "Paper 4 sec. 4.4: follow a cable of unknown shape with the array, an external guidance "
      "twist along its y axis, P = diag(1, 1, 1, 0, 0, 1)");
  add_out_and_robots(s.edge, "report.json, trace.csv, cable.csv");
  s.edge->add_option("--trials", s.edge_trials, "Cables (each its own shape)")
      ->capture_default_str();
  s.edge->add_option("--seed", s.edge_options.seed, "First cable's seed")->capture_default_str();
  s.edge
      ->add_option("--guidance-speed", s.edge_options.guidance_speed,
                   "V_ext along the sensor's y, m/s")
      ->capture_default_str();
  s.edge->add_option("--duration-s", s.edge_options.duration_s, "Simulated time after contact")
      ->capture_default_str();
  s.edge->add_option("--kp-angle", s.edge_options.kp_angle, "Eq. (13) gain: edge angle to w_z, 1/s")
      ->capture_default_str();
  s.contact
      ->add_option("--kp-position", s.contact_options.kp_position,
                   "Eq. (13) gain: COP error to sliding, 1/s")
      ->capture_default_str();
  s.contact
      ->add_option("--kp-pressure", s.contact_options.kp_pressure,
                   "Eq. (13) gain: pressure error to the normal motion, m/s per kPa")
      ->capture_default_str();
  s.contact
      ->add_option("--ki-pressure", s.contact_options.ki_pressure,
                   "Eq. (13) gain: the pressure error's integral, m/s per kPa s")
      ->capture_default_str();
  s.contact
      ->add_option("--kd-pressure", s.contact_options.kd_pressure,
                   "Eq. (13) gain: the pressure error's difference per cycle")
      ->capture_default_str();
  s.contact
      ->add_option("--approach-speed", s.contact_options.approach_speed,
                   "Speed toward the object before the contact, m/s")
      ->capture_default_str();
}

// Paper 4 Table 1 (20 trials, 20 s after convergence, target pressure 1 in the sensor's units):
// steady-state error and response time per object, the error relative to the target.
struct TableRow {
  sim::ContactObject object;
  double steady_error_rel, std_rel, response_s;
};
constexpr TableRow kTable1[] = {{sim::ContactObject::kRigidPen, 0.0032, 0.039, 2.5},
                                {sim::ContactObject::kFoamBox, 0.0026, 0.039, 2.0},
                                {sim::ContactObject::kSoftBall, 0.0010, 0.043, 2.0}};

int SimCommands::State::RunContact(std::ostream& out, std::ostream& err) const {
  if (contact_trials < 1 || contact_trials > 1000) {
    err << "error: --trials: must be in 1..1000\n";
    return kExitBadInput;
  }
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  nlohmann::ordered_json metrics;
  bool pass = true;
  std::vector<std::pair<std::string, sim::ContactResult>> first;
  struct Aggregate {
    std::vector<double> error, std, response, cop_error, cop_std, cop_response, max_p;
    int never = 0, lost = 0;
  };
  std::vector<Aggregate> all(std::size(kTable1));
  try {
    for (std::size_t k = 0; k < std::size(kTable1); ++k) {
      for (int trial = 0; trial < contact_trials; ++trial) {
        sim::ContactOptions o = contact_options;
        o.robots_dir = robots_dir;
        o.object = kTable1[k].object;
        o.seed = contact_options.seed + static_cast<std::uint64_t>(trial);
        const sim::ContactResult r = sim::RunContact(o);
        Aggregate& a = all[k];
        if (trial == 0) first.emplace_back(r.object, r);
        if (r.contact_time_s < 0 || r.pressure_response_s < 0 || r.window_s <= 0) {
          ++a.never;
          continue;
        }
        a.error.push_back(std::abs(r.steady_error_kpa) / o.target_kpa);
        a.std.push_back(r.steady_std_kpa / o.target_kpa);
        a.response.push_back(r.pressure_response_s);
        a.cop_error.push_back(
            std::hypot(r.steady_cop_error_tactel[0], r.steady_cop_error_tactel[1]));
        a.cop_std.push_back(std::hypot(r.steady_cop_std_tactel[0], r.steady_cop_std_tactel[1]));
        a.cop_response.push_back(r.position_response_s);
        a.max_p.push_back(r.max_pressure_kpa / o.target_kpa);
        a.lost += r.contact_lost_cycles;
      }
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  const auto& mean = MeanOrNan;
  for (std::size_t k = 0; k < std::size(kTable1); ++k) {
    const Aggregate& a = all[k];
    const std::string name = sim::ContactObjectName(kTable1[k].object);
    const bool ok = a.never == 0 && mean(a.error) <= kTable1[k].steady_error_rel &&
                    mean(a.response) <= kTable1[k].response_s;
    pass = pass && ok;
    nlohmann::ordered_json m = {
        {"trials", contact_trials},
        {"trials_without_convergence", a.never},
        {"steady_error_rel", mean(a.error)},
        {"steady_std_rel", mean(a.std)},
        {"response_s", mean(a.response)},
        {"cop_steady_error_tactel", mean(a.cop_error)},
        {"cop_steady_std_tactel", mean(a.cop_std)},
        {"cop_response_s", mean(a.cop_response)},
        {"max_pressure_rel",
         a.max_p.empty() ? 0.0 : *std::max_element(a.max_p.begin(), a.max_p.end())},
        {"contact_lost_cycles", a.lost},
        {"paper_steady_error_rel", kTable1[k].steady_error_rel},
        {"paper_steady_std_rel", kTable1[k].std_rel},
        {"paper_response_s", kTable1[k].response_s},
        {"pass", ok}};
    for (auto it = m.begin(); it != m.end(); ++it) metrics[name + "_" + it.key()] = it.value();
    objects.push_back({{"object", name}, {"metrics", m}});
    out << "sim contact " << name << ": steady error " << 100 * mean(a.error) << " % (paper "
        << 100 * kTable1[k].steady_error_rel << " %), std " << 100 * mean(a.std) << " %, response "
        << mean(a.response) << " s (paper " << kTable1[k].response_s << " s); COP "
        << mean(a.cop_error) << " +- " << mean(a.cop_std) << " tactel, " << mean(a.cop_response)
        << " s; " << a.never << " of " << contact_trials << " trials without convergence"
        << (ok ? "" : "  [FAIL]") << "\n";
  }
  for (const auto& [name, r] : first) {
    std::ostringstream csv;
    csv << "time_s,pressure_kpa,smoothed_kpa,cop_x_tactel,cop_y_tactel,force_n,area_tactels\n";
    for (const sim::ContactSample& t : r.trace)
      csv << t.time_s << "," << t.pressure_kpa << "," << t.smoothed_kpa << "," << t.cop_x_tactel
          << "," << t.cop_y_tactel << "," << t.force_n << "," << t.area_tactels << "\n";
    WriteFileAtomic(fs::path(out_dir) / ("trace-" + name + ".csv"), csv.str());
  }
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "contact";
  report["setup"] = {{"arm", "KUKA LWR 4+ (robots/kuka_lwr4.xml)"},
                     {"sensor",
                      "16 x 16 tactels at 5 mm on a foam layer (1 mm grid, applied as the pad's "
                      "wrench), noisy squashed characteristic, bench calibration"},
                     {"target_kpa", contact_options.target_kpa},
                     {"servo_s", contact_options.servo_s},
                     {"steady_s", contact_options.steady_s},
                     {"trials", contact_trials},
                     {"seed", contact_options.seed},
                     {"control_hz", 250},
                     {"projector", "diag(1, 1, 1, 0, 0, 0)"}};
  report["metrics"] = metrics;
  report["objects"] = objects;
  report["pass"] = pass;
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

int SimCommands::State::RunPencil(std::ostream& out, std::ostream& err) const {
  if (pencil_trials < 1 || pencil_trials > 1000) {
    err << "error: --trials: must be in 1..1000\n";
    return kExitBadInput;
  }
  std::vector<sim::PencilResult> results;
  try {
    sim::PencilOptions base = pencil_options;
    if (!pencil_map.empty()) base.map = control::ReadTactileMap(pencil_map);
    for (int trial = 0; trial < pencil_trials; ++trial) {
      sim::PencilOptions o = base;
      o.seed = pencil_options.seed + static_cast<std::uint64_t>(trial);
      results.push_back(sim::RunPencil(o));
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  if (!pencil_record.empty()) {
    // The first trial's exploration in the dataset contract (docs/dataset-format.md): one tactile
    // sensor of 2 x 4 values (pad 0's 2 x 2, then pad 1's), the commanded height as the action.
    const sim::PencilResult& first = results.front();
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    for (Eigen::Index t = 0; t < first.exploration_readings.rows(); ++t) {
      std::vector<double> values(first.exploration_readings.cols());
      for (Eigen::Index k = 0; k < first.exploration_readings.cols(); ++k)
        values[static_cast<std::size_t>(k)] = first.exploration_readings(t, k);
      std::ostringstream id;
      id << "probe-" << t;
      frames.push_back({{"id", id.str()},
                        {"timestamp_ns", static_cast<long long>(t) * 100000000LL},
                        {"sensor", "gripper"},
                        {"tactile", {{"gripper", values}}},
                        {"action", {first.exploration_actions(t, 0)}}});
    }
    nlohmann::ordered_json dataset = {
        {"format", "toolframe.dataset/1"},
        {"name", "sim pencil exploration, seed " + std::to_string(pencil_options.seed)},
        {"sensors",
         {{"gripper",
           {{"type", "tactile"},
            {"layout", {{"rows", 2}, {"cols", 4}, {"pitch_m", 0.01}}},
            {"units", "N"}}}}},
        {"frames", frames}};
    std::error_code ec;
    fs::create_directories(pencil_record, ec);
    if (ec) {
      err << "error: " << pencil_record << ": cannot create the folder: " << ec.message() << "\n";
      return kExitBadInput;
    }
    WriteFileAtomic(fs::path(pencil_record) / "dataset.json", dataset.dump(1) + "\n");
  }
  nlohmann::ordered_json trials = nlohmann::ordered_json::array();
  int kept = 0, within = 0;
  double rms = 0, min_force = 1e9, max_force = 0, max_abs_slope = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const sim::PencilResult& r = results[i];
    kept += r.contact_kept ? 1 : 0;
    within += r.within_limit ? 1 : 0;
    rms += r.force_rms_error_n / static_cast<double>(results.size());
    min_force = std::min(min_force, r.min_force_n);
    max_force = std::max(max_force, r.max_force_n);
    max_abs_slope = std::max(max_abs_slope, std::abs(r.slope_deg));
    trials.push_back({{"seed", pencil_options.seed + i},
                      {"slope_deg", r.slope_deg},
                      {"touched_sensors", r.touched_sensors},
                      {"explained_variance", r.explained},
                      {"fit_r2", r.fit_r2},
                      {"target_force_n", r.target_force_n},
                      {"min_force_n", r.min_force_n},
                      {"max_force_n", r.max_force_n},
                      {"force_rms_error_n", r.force_rms_error_n},
                      {"contact_kept", r.contact_kept},
                      {"within_limit", r.within_limit},
                      {"slip_flags", r.slip_flags}});
  }
  const int n = static_cast<int>(results.size());
  const bool pass = kept == n && within == n;
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "pencil";
  report["setup"] = {
      {"gripper", "two 2 x 2 force-sensor arrays, 8 mm sensors at 10 mm"},
      {"max_slope_deg", pencil_options.max_slope_deg},
      {"stroke_m", pencil_options.stroke_m},
      {"speed_m_per_s", pencil_options.speed},
      {"control_hz", pencil_options.control_hz},
      {"bump_height_m", pencil_options.bump_height_m},
      {"max_force_n", pencil_options.max_force_n},
      {"seed", pencil_options.seed},
      {"map",
       pencil_map.empty() ? std::string("learnt from each trial's exploration") : pencil_map}};
  report["metrics"] = {{"trials", n},
                       {"contact_kept_trials", kept},
                       {"within_limit_trials", within},
                       {"force_rms_error_mean_n", rms},
                       {"min_tip_force_n", min_force},
                       {"max_tip_force_n", max_force},
                       {"max_abs_slope_deg", max_abs_slope}};
  report["trials"] = trials;
  report["pass"] = pass;
  std::ostringstream csv;
  csv << "x_m,hand_z_m,surface_z_m,tip_force_n,state\n";
  for (const sim::PencilSample& t : results.front().trace)
    csv << t.x_m << "," << t.hand_z_m << "," << t.surface_z_m << "," << t.tip_force_n << ","
        << t.state << "\n";
  WriteFileAtomic(fs::path(out_dir) / "trace.csv", csv.str());
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "sim pencil: " << n << " placements, slopes up to " << max_abs_slope
      << " deg: contact kept in " << kept << ", force below the limit in " << within
      << "; tip force " << min_force << "-" << max_force << " N, rms error " << rms << " N"
      << (pass ? "" : "  [FAIL]") << "\n"
      << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

int SimCommands::State::RunEdge(std::ostream& out, std::ostream& err) const {
  if (edge_trials < 1 || edge_trials > 1000) {
    err << "error: --trials: must be in 1..1000\n";
    return kExitBadInput;
  }
  std::vector<sim::EdgeResult> results;
  try {
    for (int trial = 0; trial < edge_trials; ++trial) {
      sim::EdgeOptions o = edge_options;
      o.robots_dir = robots_dir;
      o.seed = edge_options.seed + static_cast<std::uint64_t>(trial);
      results.push_back(sim::RunEdge(o));
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  nlohmann::ordered_json trials = nlohmann::ordered_json::array();
  std::vector<double> mean, p95, worst, angle, travelled;
  int lost = 0, never = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const sim::EdgeResult& r = results[i];
    if (r.contact_time_s < 0 || r.trace.empty()) {
      ++never;
      continue;
    }
    mean.push_back(r.lateral_mean_m);
    p95.push_back(r.lateral_p95_m);
    worst.push_back(r.lateral_max_m);
    angle.push_back(r.angle_mean_deg);
    travelled.push_back(r.travelled_m);
    lost += r.contact_lost_cycles;
    trials.push_back({{"seed", edge_options.seed + i},
                      {"amplitude_m", r.amplitude_m},
                      {"wavelength_m", r.wavelength_m},
                      {"lateral_mean_m", r.lateral_mean_m},
                      {"lateral_p95_m", r.lateral_p95_m},
                      {"lateral_max_m", r.lateral_max_m},
                      {"angle_mean_deg", r.angle_mean_deg},
                      {"angle_max_deg", r.angle_max_deg},
                      {"pressure_error_rel", r.pressure_error_rel},
                      {"pressure_std_rel", r.pressure_std_rel},
                      {"travelled_m", r.travelled_m},
                      {"contact_lost_cycles", r.contact_lost_cycles}});
  }
  const auto& avg = MeanOrNan;
  const double expected =
      edge_options.guidance_speed * (edge_options.duration_s - edge_options.settle_s);
  const double worst_all =
      worst.empty() ? std::nan("") : *std::max_element(worst.begin(), worst.end());
  // Followed: every trial converged, the imprint never lost after settling, the array's centre
  // within 3 mm (0.6 tactel) of the cable in 95 % of the cycles (a curved imprint's centre of
  // pressure lies inside the curve, by about a third of its sagitta over the array: up to ~3 mm
  // on the tightest cables), and at least 80 % of the guided distance.
  const bool pass = never == 0 && lost == 0 && !p95.empty() &&
                    *std::max_element(p95.begin(), p95.end()) <= 0.003 &&
                    *std::min_element(travelled.begin(), travelled.end()) >= 0.8 * expected;
  nlohmann::ordered_json metrics = {{"trials", edge_trials},
                                    {"trials_without_contact", never},
                                    {"lateral_error_mean_m", avg(mean)},
                                    {"lateral_error_p95_m", avg(p95)},
                                    {"lateral_error_max_m", worst_all},
                                    {"angle_error_mean_deg", avg(angle)},
                                    {"travelled_mean_m", avg(travelled)},
                                    {"guided_m", expected},
                                    {"contact_lost_cycles", lost}};
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "edge";
  report["setup"] = {
      {"arm", "KUKA LWR 4+ (robots/kuka_lwr4.xml)"},
      {"cable", "4 mm thick, a sinusoid of amplitude 1-3 cm and wavelength 20-35 cm"},
      {"guidance_speed_m_per_s", edge_options.guidance_speed},
      {"duration_s", edge_options.duration_s},
      {"settle_s", edge_options.settle_s},
      {"seed", edge_options.seed},
      {"projector", "diag(1, 1, 1, 0, 0, 1)"}};
  report["metrics"] = metrics;
  report["trials"] = trials;
  report["pass"] = pass;
  const sim::EdgeResult& first = results.front();
  std::ostringstream csv, cable;
  csv << "time_s,sensor_x_m,sensor_y_m,lateral_error_m,angle_error_deg,pressure_kpa,along_m\n";
  for (const sim::EdgeSample& t : first.trace)
    csv << t.time_s << "," << t.sensor_xy.x() << "," << t.sensor_xy.y() << "," << t.lateral_error_m
        << "," << t.angle_error_deg << "," << t.pressure_kpa << "," << t.along_m << "\n";
  cable << "x_m,y_m\n";
  for (const Eigen::Vector2d& c : first.cable) cable << c.x() << "," << c.y() << "\n";
  WriteFileAtomic(fs::path(out_dir) / "trace.csv", csv.str());
  WriteFileAtomic(fs::path(out_dir) / "cable.csv", cable.str());
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "sim edge: " << edge_trials << " cables, lateral error mean " << 1000 * avg(mean)
      << " mm, p95 " << 1000 * avg(p95) << " mm, max " << 1000 * worst_all << " mm; angle "
      << avg(angle) << " deg; travelled " << avg(travelled) << " of " << expected << " m; " << lost
      << " cycles without contact" << (pass ? "" : "  [FAIL]") << "\n"
      << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

int SimCommands::State::RunFlip(std::ostream& out, std::ostream& err) const {
  if (flip_trials < 1 || flip_trials > 1000) {
    err << "error: --trials: must be in 1..1000\n";
    return kExitBadInput;
  }
  sim::FlipOptions base = flip_options;
  base.robots_dir = robots_dir;
  base.roll = flip_roll == "tactile" ? sim::FlipRoll::kTactile
              : flip_roll == "none"  ? sim::FlipRoll::kNone
                                     : sim::FlipRoll::kVision;
  base.centre_before = !flip_no_centring;
  std::vector<sim::FlipResult> results;
  try {
    for (int trial = 0; trial < flip_trials; ++trial) {
      sim::FlipOptions o = base;
      o.seed = base.seed + static_cast<std::uint64_t>(trial);
      results.push_back(sim::RunFlip(o));
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  // A trial passes (docs/tactile.md, set before the fresh runs): the contact made and never lost,
  // the flap turned to the goal, the contact within 2 mm of the pad's centre in 95 % of the
  // flip's cycles (a quarter of the fingertip's radius), the force below 3 N, the normal aligned
  // within 8 s (paper 3 Fig. 7) and then within 5 deg in 95 % of the cycles.
  auto passed = [](const sim::FlipResult& r) {
    return r.contact_made && r.reached_goal && r.lost_cycles == 0 && r.contact_p95_mm <= 2.0 &&
           r.force_max_n <= 3.0 && r.align_s >= 0 && r.align_s <= 8.0 && r.alignment_p95_deg <= 5.0;
  };
  nlohmann::ordered_json trials = nlohmann::ordered_json::array();
  int ok = 0, reached = 0, kept = 0;
  std::vector<double> contact_mean, contact_p95, align_mean, align_p95, align_s, blind, estimate,
      flip_s, hold, force_min, force_max;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const sim::FlipResult& r = results[i];
    ok += passed(r) ? 1 : 0;
    reached += r.reached_goal ? 1 : 0;
    kept += r.contact_made && r.lost_cycles == 0 ? 1 : 0;
    if (r.contact_made) hold.push_back(r.hold_force_error_n);
    if (r.reached_goal || r.flip_s > 0) {
      contact_mean.push_back(r.contact_mean_mm);
      contact_p95.push_back(r.contact_p95_mm);
      force_min.push_back(r.force_min_n);
      force_max.push_back(r.force_max_n);
      flip_s.push_back(r.flip_s);
      estimate.push_back(r.estimate_error_max_deg);
      if (r.blind_s > 0) blind.push_back(r.blind_alignment_max_deg);
      if (r.align_s >= 0) {
        align_mean.push_back(r.alignment_mean_deg);
        align_p95.push_back(r.alignment_p95_deg);
        align_s.push_back(r.align_s);
      }
    }
    trials.push_back({{"seed", base.seed + i},
                      {"radius_m", r.radius_m},
                      {"flap_length_m", r.length_m},
                      {"flap_width_m", r.width_m},
                      {"flap_mass_kg", r.mass_kg},
                      {"hinge_friction_nm", r.friction_nm},
                      {"start_misalignment_deg", r.start_misalignment_deg},
                      {"edge_on_at_deg", r.edge_on_at_deg},
                      {"contact_made", r.contact_made},
                      {"hold_force_error_n", r.hold_force_error_n},
                      {"reached_goal", r.reached_goal},
                      {"final_flap_deg", r.final_flap_deg},
                      {"flip_s", r.flip_s},
                      {"lost_cycles", r.lost_cycles},
                      {"contact_error_mean_mm", r.contact_mean_mm},
                      {"contact_error_p95_mm", r.contact_p95_mm},
                      {"contact_error_max_mm", r.contact_max_mm},
                      {"force_mean_n", r.force_mean_n},
                      {"force_min_n", r.force_min_n},
                      {"force_max_n", r.force_max_n},
                      {"alignment_start_deg", r.alignment_start_deg},
                      {"align_s", r.align_s},
                      {"alignment_mean_deg", r.alignment_mean_deg},
                      {"alignment_p95_deg", r.alignment_p95_deg},
                      {"alignment_max_deg", r.alignment_max_deg},
                      {"blind_s", r.blind_s},
                      {"blind_alignment_max_deg", r.blind_alignment_max_deg},
                      {"estimate_error_max_deg", r.estimate_error_max_deg},
                      {"pass", passed(r)}});
  }
  const auto& avg = MeanOrNan;
  auto most = [](const std::vector<double>& v) {
    return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
  };
  auto least = [](const std::vector<double>& v) {
    return v.empty() ? std::nan("") : *std::min_element(v.begin(), v.end());
  };
  const int n = static_cast<int>(results.size());
  const bool pass = ok == n;
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "flip";
  report["setup"] = {
      {"arm", "KUKA LWR 4+ (robots/kuka_lwr4.xml)"},
      {"fingertip", "12 taxels on a cylinder of radius 8 mm, 24 mm long, Winkler skin"},
      {"flap", "4-8 cm hinge to contact, 2-5 cm beyond, 4-8 cm wide, 20-60 g, stiff hinge"},
      {"roll", flip_roll},
      {"centre_before", base.centre_before},
      {"target_force_n", base.target_force_n},
      {"push_speed_m_per_s", base.push_speed},
      {"goal_deg", base.goal_deg},
      {"kp_vision", base.kp_vision},
      {"rate_feedforward", base.rate_feedforward},
      {"camera_hz", base.camera_hz},
      {"normal_noise_deg", base.normal_noise_deg},
      {"seed", base.seed},
      {"projector_tactile",
       base.roll == sim::FlipRoll::kTactile ? "diag(0, 1, 0, 1, 0, 1)" : "diag(0, 1, 0, 1, 0, 0)"},
      {"projector_visual", "diag(0, 0, 0, 0, 0, 1)"}};
  report["metrics"] = {{"trials", n},
                       {"passed_trials", ok},
                       {"reached_goal_trials", reached},
                       {"contact_kept_trials", kept},
                       {"hold_force_error_mean_n", avg(hold)},
                       {"contact_error_mean_mm", avg(contact_mean)},
                       {"contact_error_p95_max_mm", most(contact_p95)},
                       {"force_min_n", least(force_min)},
                       {"force_max_n", most(force_max)},
                       {"align_max_s", most(align_s)},
                       {"alignment_mean_deg", avg(align_mean)},
                       {"alignment_p95_max_deg", most(align_p95)},
                       {"blind_alignment_max_deg", most(blind)},
                       {"estimate_error_max_deg", most(estimate)},
                       {"flip_mean_s", avg(flip_s)}};
  report["trials"] = trials;
  report["pass"] = pass;
  std::ostringstream csv;
  csv << "time_s,phase,flap_deg,force_n,measured_force_n,contact_error_mm,alignment_deg,dot,"
         "estimate_error_deg,visible,active_taxels\n";
  for (const sim::FlipSample& t : results.front().trace)
    csv << t.time_s << "," << t.phase << "," << t.flap_deg << "," << t.force_n << ","
        << t.measured_n << "," << t.contact_mm << "," << t.alignment_deg << "," << t.dot << ","
        << t.estimate_error_deg << "," << (t.visible ? 1 : 0) << "," << t.active_taxels << "\n";
  WriteFileAtomic(fs::path(out_dir) / "trace.csv", csv.str());
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "sim flip (" << flip_roll << (base.centre_before ? "" : ", no centring") << "): " << n
      << " flaps, " << reached << " turned to " << base.goal_deg << " deg, contact kept in " << kept
      << ", passed " << ok << "; contact error mean " << avg(contact_mean) << " mm (p95 up to "
      << most(contact_p95) << "), force " << least(force_min) << "-" << most(force_max)
      << " N, alignment mean " << avg(align_mean) << " deg (p95 up to " << most(align_p95)
      << ", aligned within " << most(align_s) << " s)" << (pass ? "" : "  [FAIL]") << "\n"
      << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

int SimCommands::State::RunServo(std::ostream& out, std::ostream& err) const {
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  std::vector<std::pair<std::string, sim::ServoResult>> results;
  try {
    for (const bool visual : {true, false}) {
      sim::ServoOptions o = servo_options;
      o.robots_dir = robots_dir;
      o.visual = visual;
      results.emplace_back(visual ? "visual" : "feed-forward", sim::RunServo(o));
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  if (!MakeOutput(out_dir, err)) return kExitBadInput;
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "visual-servo";
  report["setup"] = {{"tool_error_m", servo_options.tool_error_m},
                     {"pixel_noise_px", servo_options.pixel_noise},
                     {"seed", servo_options.seed}};
  for (const auto& [name, r] : results) {
    nlohmann::ordered_json m = {{"final_image_error_px", r.final_image_error_px},
                                {"final_error_m", r.final_error_m},
                                {"final_lateral_error_m", r.final_lateral_error_m},
                                {"final_depth_error_m", r.final_depth_error_m}};
    runs.push_back({{"run", name}, {"metrics", m}});
    if (name == "visual") report["metrics"] = m;
    std::ostringstream csv;
    csv << "time_s,image_error_px,error_m\n";
    for (const sim::ServoSample& t : r.trace)
      csv << t.time_s << "," << t.image_error_px << "," << t.error_m << "\n";
    WriteFileAtomic(fs::path(out_dir) / ("trace-" + name + ".csv"), csv.str());
    out << "sim visual-servo " << name << ": image error " << r.final_image_error_px << " px, 3D "
        << r.final_error_m * 1000 << " mm (across the ray " << r.final_lateral_error_m * 1000
        << ", along " << r.final_depth_error_m * 1000 << ")\n";
  }
  report["runs"] = runs;
  // Converged in the image: within 3 px (twice the detection noise) and 3 mm across the ray.
  const sim::ServoResult& v = results[0].second;
  const bool pass = v.final_image_error_px < 3.0 && v.final_lateral_error_m < 0.003;
  report["pass"] = pass;
  WriteFileAtomic(fs::path(out_dir) / "report.json", report.dump(2) + "\n");
  out << "wrote " << (fs::path(out_dir) / "report.json").string() << "\n";
  return pass ? kExitOk : kExitFailed;
}

SimCommands::~SimCommands() = default;

bool SimCommands::parsed() const {
  return state_->reach->parsed() || state_->drill->parsed() || state_->servo->parsed() ||
         state_->contact->parsed() || state_->edge->parsed() || state_->pencil->parsed() ||
         state_->flip->parsed();
}

int SimCommands::Run(std::ostream& out, std::ostream& err) {
  const State& s = *state_;
  if (s.drill->parsed()) return s.RunDrill(out, err);
  if (s.servo->parsed()) return s.RunServo(out, err);
  if (s.contact->parsed()) return s.RunContact(out, err);
  if (s.edge->parsed()) return s.RunEdge(out, err);
  if (s.pencil->parsed()) return s.RunPencil(out, err);
  if (s.flip->parsed()) return s.RunFlip(out, err);
  if (!(s.duration_s > 0 && s.duration_s <= 600)) {
    err << "error: --duration-s: must be in (0, 600]\n";
    return kExitBadInput;
  }
  sim::ReachOptions base = sim::DefaultReach();
  base.robots_dir = s.robots_dir;
  base.duration_s = s.duration_s;
  // Paper 4 Fig. 1's three schemes as printed (no guard), then the product's: dynamic beta with
  // the clearance guard, the run the pass criteria apply to.
  const std::vector<struct Run> runs = {
      {"strict", sim::AvoidanceMode::kStrict, 0.0, false},
      {"relaxed-beta-0.5", sim::AvoidanceMode::kRelaxedFixed, 0.5, false},
      {"relaxed-beta-2", sim::AvoidanceMode::kRelaxedFixed, 2.0, false},
      {"dynamic", sim::AvoidanceMode::kRelaxedDynamic, 8.0, false},
      {"dynamic-guarded", sim::AvoidanceMode::kRelaxedDynamic, 8.0, true}};
  nlohmann::ordered_json report;
  report["format"] = "toolframe.sim-report/1";
  report["scenario"] = "reach";
  report["setup"] = {
      {"arm", "KUKA LWR 4+ (robots/kuka_lwr4.xml)"},
      {"target_m", {base.target.x(), base.target.y(), base.target.z()}},
      {"obstacle_centre_m",
       {base.obstacle_centre.x(), base.obstacle_centre.y(), base.obstacle_centre.z()}},
      {"obstacle_radius_m", base.obstacle_radius_m},
      {"activation_distance_m", base.activation_m},
      {"required_clearance_m", base.clearance_m},
      {"duration_s", base.duration_s}};
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  bool pass = false;
  try {
    for (const struct Run& run : runs) {
      sim::ReachOptions o = base;
      o.mode = run.mode;
      o.beta_max = run.beta_max;
      o.guard = run.guard;
      const sim::ReachResult r = sim::RunReach(o);
      // The model loaded: only now is there anything to write.
      if (all.empty() && !MakeOutput(s.out_dir, err)) return kExitBadInput;
      nlohmann::ordered_json j = {
          {"run", run.name}, {"beta_max", run.beta_max}, {"guard", run.guard}};
      j["metrics"] = Metrics(r);
      all.push_back(j);
      std::ostringstream csv;
      csv << "time_s,tip_error_m,clearance_m,beta,joint_limit_margin_rad,tool_axis_error_deg,tip_x_"
             "m,"
             "tip_y_m,tip_z_m\n";
      for (const sim::ReachSample& t : r.trace)
        csv << t.time_s << "," << t.tip_error_m << "," << t.clearance_m << "," << t.beta << ","
            << t.limit_margin_rad << "," << t.axis_error_deg << "," << t.tip.x() << "," << t.tip.y()
            << "," << t.tip.z() << "\n";
      WriteFileAtomic(fs::path(s.out_dir) / ("trace-" + run.name + ".csv"), csv.str());
      out << "sim reach " << run.name << ": final tip error " << r.final_tip_error_m * 1000
          << " mm, min clearance " << r.min_clearance_m * 1000 << " mm, joint-limit margin "
          << r.min_limit_margin_rad * 180 / 3.14159265358979 << " deg\n";
      if (run.guard) {
        report["metrics"] = Metrics(r);
        pass = r.final_tip_error_m < 0.005 && r.min_clearance_m >= base.clearance_m &&
               r.min_limit_margin_rad > 0;
      }
    }
  } catch (const std::exception& e) {
    return Refused(e, err);
  }
  report["runs"] = all;
  report["pass"] = pass;
  WriteFileAtomic(fs::path(s.out_dir) / "report.json", report.dump(2) + "\n");
  out << "wrote " << (fs::path(s.out_dir) / "report.json").string()
      << " (dynamic-guarded: " << (pass ? "reached, clear, within limits" : "FAILED a criterion")
      << ")\n";
  return pass ? kExitOk : kExitFailed;
}

}  // namespace toolframe::cli
