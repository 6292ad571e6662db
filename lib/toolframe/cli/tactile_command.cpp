#include "toolframe/cli/tactile_command.h"

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "toolframe/cli/app.h"
#include "toolframe/control/tactile_map.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/manifest.h"
#include "toolframe/tactile/features.h"
#include "toolframe/tactile/recording.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;

}  // namespace

struct TactileCommands::State {
  CLI::App* learn = nullptr;
  CLI::App* features = nullptr;
  std::string dataset_dir, sensor, out;
  control::TactileMapOptions map_options;
  tactile::FeatureOptions feature_options;
  int window = 10;
  bool json = false;

  int RunLearn(std::ostream& out, std::ostream& err);
  int RunFeatures(std::ostream& out, std::ostream& err);
};

TactileCommands::TactileCommands(CLI::App& app) : state_(std::make_unique<State>()) {
  State& s = *state_;
  CLI::App* t =
      app.add_subcommand("tactile", "Tactile recordings: learn a tool-in-hand map, features");
  t->require_subcommand(1);
  s.learn = t->add_subcommand(
      "learn",
      "Paper 1 sec. 5: PCA of the readings while probing, OLS to the actions: a map file the "
      "control runtime loads (toolframe.tactile-map/1)");
  s.learn->add_option("--dataset", s.dataset_dir, "Dataset with a tactile sensor and actions")
      ->required();
  s.learn->add_option("--sensor", s.sensor, "The tactile sensor (default: the only one)");
  s.learn->add_option("--out", s.out, "The map file to write (JSON)")->required();
  s.learn
      ->add_option("--components", s.map_options.components,
                   "Principal components kept (the task's constrained dimensions)")
      ->capture_default_str();
  s.learn
      ->add_option("--slip-factor", s.map_options.slip_factor,
                   "Slip above this x the exploration's largest off-subspace residual")
      ->capture_default_str();
  s.learn->add_flag("--json", s.json, "Print the summary as JSON");
  s.features = t->add_subcommand(
      "features",
      "Paper 4 sec. 3.2: per frame of a grid sensor with pressure readings (kPa), contact, force, "
      "centre of pressure, pressure, edge orientation (smoothed) -> OUT/features.jsonl");
  s.features->add_option("--dataset", s.dataset_dir, "Dataset with a tactile grid sensor")
      ->required();
  s.features->add_option("--sensor", s.sensor, "The tactile sensor (default: the only one)");
  s.features->add_option("--out", s.out, "Output folder")->required();
  s.features
      ->add_option("--threshold-kpa", s.feature_options.threshold_kpa,
                   "Contact threshold, just above the noise")
      ->capture_default_str();
  s.features->add_option("--window", s.window, "Smoothing window for pressure and orientation")
      ->capture_default_str();
}

TactileCommands::~TactileCommands() = default;

bool TactileCommands::parsed() const {
  return state_->learn->parsed() || state_->features->parsed();
}

int TactileCommands::Run(std::ostream& out, std::ostream& err) {
  return state_->learn->parsed() ? state_->RunLearn(out, err) : state_->RunFeatures(out, err);
}

int TactileCommands::State::RunLearn(std::ostream& out_stream, std::ostream& err) {
  const std::string manifest_file = (fs::path(dataset_dir) / "dataset.json").string();
  control::TactileMap map;
  tactile::Recording rec;
  try {
    const dataset::Manifest m = dataset::ReadManifest(dataset_dir);
    rec = tactile::ReadRecording(m, manifest_file, sensor, true);
    map = control::LearnTactileMap(rec.readings, rec.actions, map_options);
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    err << "error: " << manifest_file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());
    control::WriteTactileMap(map, out);
  } catch (const std::exception& e) {
    err << "error: " << out << ": cannot write: " << e.what() << "\n";
    return kExitBadInput;
  }
  const double total = map.eigenvalues.sum();
  const double kept = map.eigenvalues.head(map.projection.rows()).sum();
  if (json) {
    nlohmann::json j = {{"sensor", rec.sensor},
                        {"samples", map.samples},
                        {"sensors", map.sensor_mean.size()},
                        {"components", map.projection.rows()},
                        {"explained_variance", total > 0 ? kept / total : 0.0},
                        {"fit_r2", map.fit_r2},
                        {"slip_threshold", map.slip_threshold},
                        {"map", out}};
    out_stream << j.dump(2) << "\n";
  } else {
    out_stream << "tactile map of \"" << rec.sensor << "\": " << map.samples << " samples, "
               << map.sensor_mean.size() << " sensors -> " << map.projection.rows()
               << " component(s) explaining " << std::fixed << std::setprecision(1)
               << (total > 0 ? 100 * kept / total : 0.0) << " % of the variance\n"
               << "  regression R^2 " << std::setprecision(4) << map.fit_r2 << ", J =";
    for (Eigen::Index c = 0; c < map.jacobian.cols(); ++c) out_stream << " " << map.jacobian(0, c);
    out_stream << " (state per action unit, first component)\n  written " << out << "\n";
  }
  return kExitOk;
}

int TactileCommands::State::RunFeatures(std::ostream& out_stream, std::ostream& err) {
  const std::string manifest_file = (fs::path(dataset_dir) / "dataset.json").string();
  std::ostringstream lines;
  int frames = 0, contacts = 0;
  try {
    const dataset::Manifest m = dataset::ReadManifest(dataset_dir);
    const tactile::Recording rec = tactile::ReadRecording(m, manifest_file, sensor, false);
    const dataset::Sensor& s = m.sensors.at(rec.sensor);
    const std::string pointer = "/sensors/" + rec.sensor;
    if (s.layout.rows == 0)
      throw InputError(manifest_file, pointer + "/layout",
                       "features need a grid (rows, cols): this sensor has free taxels");
    if (s.units != "kPa")
      throw InputError(manifest_file, pointer + "/units",
                       "features need calibrated pressure in \"kPa\", not \"" + s.units + "\"");
    if (window < 1) throw InputError("--window", "", "must be >= 1");
    tactile::ArrayGeometry g;
    g.rows = s.layout.rows;
    g.cols = s.layout.cols;
    g.pitch_m = s.layout.pitch_m > 0 ? s.layout.pitch_m : g.pitch_m;
    tactile::MovingAverage pressure(window), angle(window, true);
    for (Eigen::Index t = 0; t < rec.readings.rows(); ++t) {
      const tactile::Image image =
          Eigen::Map<const tactile::Image>(rec.readings.row(t).eval().data(), g.rows, g.cols);
      const tactile::ArrayFeatures f = tactile::ExtractFeatures(image, g, feature_options);
      nlohmann::ordered_json j;
      j["frame_id"] = rec.frame_ids[static_cast<std::size_t>(t)];
      j["contact"] = f.contact;
      if (f.contact) {
        ++contacts;
        j["area_tactels"] = f.area;
        j["force_n"] = f.force_n;
        j["cop_m"] = {f.cop_m.x(), f.cop_m.y()};
        j["pressure_kpa"] = f.pressure_kpa;
        j["pressure_smoothed_kpa"] = pressure.Add(f.pressure_kpa);
        j["regions"] = f.regions;
        if (f.orientation_rad) {
          j["orientation_rad"] = *f.orientation_rad;
          j["orientation_smoothed_rad"] = angle.Add(*f.orientation_rad);
        }
      } else {
        pressure.Reset();
        angle.Reset();
      }
      lines << j.dump() << "\n";
      ++frames;
    }
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    fs::create_directories(out);
    WriteFileAtomic(fs::path(out) / "features.jsonl", lines.str());
  } catch (const std::exception& e) {
    err << "error: " << out << ": cannot write: " << e.what() << "\n";
    return kExitBadInput;
  }
  out_stream << frames << " frames, " << contacts
             << " in contact: " << (fs::path(out) / "features.jsonl").string() << "\n";
  return kExitOk;
}

}  // namespace toolframe::cli
