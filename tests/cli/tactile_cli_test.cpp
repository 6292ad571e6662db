// `toolframe tactile learn` and `toolframe tactile features` in-process: a probing recording of
// paper 1's gripper learns a map the runtime reads back; a missing action is exit 2 naming the
// frame, with nothing written; a 16 x 16 recording of a cable gives its orientation per frame.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "cli/run_cli.h"
#include "common/test_util.h"
#include "toolframe/control/tactile_map.h"
#include "toolframe/tactile/array.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using testing::RunArgs;

// Sixty samples of a sinusoidal probe (3 periods) on 8 sensors, 4 of them never touched.
nlohmann::json Probe() {
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 0.01);
  const double share[8] = {0.5, 0.3, 0, 0, 0.15, 0.05, 0, 0};
  nlohmann::json frames = nlohmann::json::array();
  for (int t = 0; t < 60; ++t) {
    const double z = 0.098 - 0.0015 * std::sin(2 * M_PI * 3 * t / 60.0);
    const double force = 800.0 * (0.1 - z);
    nlohmann::json r = nlohmann::json::array();
    for (double s : share) r.push_back(s * force + 0.2 + n(rng));
    frames.push_back({{"id", std::to_string(t)},
                      {"timestamp_ns", t * 500000000LL},
                      {"sensor", "gripper"},
                      {"tactile", {{"gripper", r}}},
                      {"action", {z}}});
  }
  return {{"format", "toolframe.dataset/1"},
          {"name", "probe"},
          {"sensors",
           {{"gripper",
             {{"type", "tactile"}, {"layout", {{"rows", 2}, {"cols", 4}}}, {"units", "N"}}}}},
          {"frames", frames}};
}

void Write(const fs::path& dir, const nlohmann::json& j) {
  fs::create_directories(dir);
  std::ofstream(dir / "dataset.json") << j.dump();
}

TEST(TactileCli, LearnWritesAMapTheRuntimeReads) {
  toolframe::testing::TempDir tmp;
  Write(tmp.path() / "d", Probe());
  const fs::path map = tmp.path() / "out" / "map.json";
  const auto r = RunArgs(
      {"tactile", "learn", "--dataset", (tmp.path() / "d").string(), "--out", map.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 component(s)"), std::string::npos) << r.out;
  const control::TactileMap m = control::ReadTactileMap(map);
  // J = -800 N/m x |share| (0.604): within 2 % (noise 0.01 N on a 2.4 N swing).
  EXPECT_NEAR(m.jacobian(0, 0), -800 * 0.6042, 0.02 * 483);
}

TEST(TactileCli, AMissingActionIsExit2AndNothingIsWritten) {
  toolframe::testing::TempDir tmp;
  nlohmann::json j = Probe();
  j["frames"][7].erase("action");
  Write(tmp.path() / "d", j);
  const fs::path map = tmp.path() / "map.json";
  const auto r = RunArgs(
      {"tactile", "learn", "--dataset", (tmp.path() / "d").string(), "--out", map.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/frames/7/action"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(map));
  // Actions that never vary cannot identify J: exit 2 with the reason.
  j = Probe();
  for (auto& f : j["frames"]) f["action"] = {0.1};
  Write(tmp.path() / "d", j);
  const auto still = RunArgs(
      {"tactile", "learn", "--dataset", (tmp.path() / "d").string(), "--out", map.string()});
  EXPECT_EQ(still.code, 2);
  EXPECT_NE(still.err.find("do not vary"), std::string::npos) << still.err;
}

TEST(TactileCli, FeaturesFollowACableOnTheArray) {
  // 20 frames of a cable turning from -40 to 55 degrees, calibrated pressures in kPa: every
  // frame in contact, its (unsmoothed) orientation within 1.5 degrees (the features test's
  // bound) of the truth.
  const tactile::ArrayGeometry g;
  nlohmann::json frames = nlohmann::json::array();
  std::vector<double> truth;
  for (int t = 0; t < 20; ++t) {
    const double a = (-40.0 + 5.0 * t) * M_PI / 180;
    truth.push_back(a);
    std::vector<tactile::PointLoad> loads;
    for (int k = 0; k <= 120; ++k)
      loads.push_back(
          {Eigen::Vector2d(std::cos(a), std::sin(a)) * (-0.03 + 0.0005 * k), 0.3 / 121});
    const tactile::Image p = tactile::PressureFromLoads(g, loads, 0.002);
    frames.push_back({{"id", std::to_string(t)},
                      {"timestamp_ns", t * 4000000LL},
                      {"sensor", "pad"},
                      {"tactile", {{"pad", std::vector<double>(p.data(), p.data() + p.size())}}}});
  }
  nlohmann::json j = {{"format", "toolframe.dataset/1"},
                      {"name", "cable"},
                      {"sensors",
                       {{"pad",
                         {{"type", "tactile"},
                          {"layout", {{"rows", 16}, {"cols", 16}, {"pitch_m", 0.005}}},
                          {"units", "kPa"}}}}},
                      {"frames", frames}};
  toolframe::testing::TempDir tmp;
  Write(tmp.path() / "d", j);
  const auto r = RunArgs({"tactile", "features", "--dataset", (tmp.path() / "d").string(), "--out",
                          (tmp.path() / "o").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(tmp.path() / "o" / "features.jsonl");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    const nlohmann::json f = nlohmann::json::parse(line);
    ASSERT_TRUE(f["contact"].get<bool>());
    ASSERT_TRUE(f.contains("orientation_rad")) << line;
    EXPECT_NEAR(f["orientation_rad"].get<double>(), truth[static_cast<std::size_t>(n)],
                1.5 * M_PI / 180)
        << n;
    ++n;
  }
  EXPECT_EQ(n, 20);
}

}  // namespace
}  // namespace toolframe::cli
