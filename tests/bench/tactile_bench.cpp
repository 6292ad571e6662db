// Issue 9's speed targets: features plus one servo step for a 16 x 16 image (<= 20 us), and a
// recorded dataset of 10^5 frames processed at >= 50 000 frames/s (read, learned map, eq. 10 per
// frame).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <random>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/tactile_map.h"
#include "toolframe/control/tactile_servo.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/tactile/array.h"
#include "toolframe/tactile/features.h"
#include "toolframe/tactile/recording.h"

namespace {

using namespace toolframe;

// A cable pressed across the array at 30 degrees, read through the noisy array and calibrated.
tactile::Image CableImage() {
  const tactile::ArrayGeometry g;
  const tactile::ArrayModel model(g, 21);
  std::mt19937 rng(6);
  const tactile::ArrayCalibration cal = tactile::CalibrateOnBench(model, 1.0, 11, 20, &rng);
  std::vector<tactile::PointLoad> loads;
  for (int k = 0; k <= 120; ++k)
    loads.push_back({Eigen::Vector2d(std::cos(0.52), std::sin(0.52)) * (-0.03 + 0.0005 * k) +
                         Eigen::Vector2d(0.004, -0.002),
                     3.0 / 121});
  return cal.Apply(model.Read(tactile::PressureFromLoads(g, loads, 0.002), &rng));
}

control::TactileServoOptions ServoOptions() {
  control::TactileServoOptions o;
  o.kp = Eigen::Vector4d(2.0, 2.0, 0.02, 1.0);
  o.ki = Eigen::Vector4d(0.0, 0.0, 0.01, 0.0);
  o.kd = Eigen::Vector4d(0.1, 0.1, 0.0, 0.0);
  o.projector << 1, 1, 1, 0, 0, 1;  // paper 4 sec. 4.4: position, force and the edge's angle
  return o;
}

// The features (binarisation, components, COP, force, Hough), the smoothing windows, and the
// servo's sensor twist in the base frame (PID, J^-1, P, V_ext, Ad).
void BM_FeaturesAndServoStep(benchmark::State& state) {
  const tactile::ArrayGeometry g;
  const tactile::Image image = CableImage();
  control::TactileServo servo(ServoOptions());
  tactile::MovingAverage force(10), angle(10, true);
  control::Pose base_from_sensor;
  base_from_sensor.rotation =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
  base_from_sensor.translation = Eigen::Vector3d(0.5, 0.1, 0.3);
  control::Twist ext = control::Twist::Zero();
  ext[1] = 0.01;
  for (auto _ : state) {
    const tactile::ArrayFeatures f = tactile::ExtractFeatures(image, g);
    const double p = force.Add(f.pressure_kpa);
    const double a = angle.Add(f.orientation_rad.value_or(0.0));
    const Eigen::Vector4d error(f.cop_m.x(), f.cop_m.y(), 0.5 - p,
                                control::WrapHalfPi(a - 1.5707963));
    const control::Twist v = servo.Step(error, ext, 0.004);
    const control::Twist world = control::Adjoint(base_from_sensor) * v;
    benchmark::DoNotOptimize(world);
  }
}
BENCHMARK(BM_FeaturesAndServoStep);

// The breakdown: the features alone, and without the orientation (no Hough).
void BM_Features(benchmark::State& state) {
  const tactile::ArrayGeometry g;
  const tactile::Image image = CableImage();
  tactile::FeatureOptions o;
  if (state.range(0) == 0) o.min_elongation = 1e9;
  for (auto _ : state) benchmark::DoNotOptimize(tactile::ExtractFeatures(image, g, o));
}
BENCHMARK(BM_Features)->ArgName("orientation")->Arg(1)->Arg(0);

// The same plus the sensor-twist task and the prioritised solve on the 7-DOF LWR (with a
// joint-limit task below it): one whole tactile control cycle.
void BM_FeaturesServoAndSolve(benchmark::State& state) {
  const tactile::ArrayGeometry g;
  const tactile::Image image = CableImage();
  control::TactileServo servo(ServoOptions());
  const control::SerialArm arm = control::KukaLwr4();
  Eigen::VectorXd q(7);
  q << 0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1;
  control::Pose hand_from_sensor;
  hand_from_sensor.translation = Eigen::Vector3d(0, 0, 0.05);
  for (auto _ : state) {
    const tactile::ArrayFeatures f = tactile::ExtractFeatures(image, g);
    const Eigen::Vector4d error(f.cop_m.x(), f.cop_m.y(), 0.5 - f.pressure_kpa,
                                control::WrapHalfPi(f.orientation_rad.value_or(0.0)));
    const control::Twist v = servo.Step(error, control::Twist::Zero(), 0.004);
    std::vector<control::Task> tasks;
    tasks.push_back(control::SensorTwistTask(arm, q, hand_from_sensor, v));
    tasks.push_back({"limits", Eigen::MatrixXd::Identity(7, 7), -0.1 * q});
    benchmark::DoNotOptimize(control::SolvePrioritized(tasks, 7));
  }
}
BENCHMARK(BM_FeaturesServoAndSolve);

// 10^5 frames of paper 1's gripper (two 2 x 2 force-sensor arrays, 8 values, and the hand height
// as the action), written once as a dataset; each iteration opens it (manifest parse and
// checks), reads the recording, learns the map and runs eq. (10) and the slip test on every
// frame. Items/s is frames/s.
std::filesystem::path RecordingDataset() {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "toolframe_tactile_bench";
  if (std::filesystem::exists(dir / "dataset.json")) return dir;
  std::filesystem::create_directories(dir);
  std::ofstream out(dir / "dataset.json");
  out << R"({"format": "toolframe.dataset/1", "name": "pencil-probe-1e5", )"
      << R"("sensors": {"gripper": {"type": "tactile", "layout": {"rows": 2, "cols": 4}, "units": "N"}}, "frames": [)";
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.01);
  const double share[8] = {0.5, 0.3, 0, 0, 0.15, 0.05, 0, 0};
  for (int t = 0; t < 100000; ++t) {
    const double z = 0.098 - 0.0015 * std::sin(2 * M_PI * t / 20.0);
    const double force = std::max(0.0, 800.0 * (0.1 - z));
    out << (t ? "," : "") << R"({"id": ")" << t << R"(", "timestamp_ns": )" << t * 4000000LL
        << R"(, "sensor": "gripper", "tactile": {"gripper": [)";
    for (int i = 0; i < 8; ++i) out << (i ? "," : "") << share[i] * force + 0.2 + n(rng);
    out << R"(]}, "action": [)" << z << "]}";
  }
  out << "]}\n";
  return dir;
}

void BM_RecordedDataset1e5(benchmark::State& state) {
  const std::filesystem::path dir = RecordingDataset();
  for (auto _ : state) {
    const dataset::Dataset data = dataset::Dataset::Open(dir);
    const tactile::Recording rec =
        tactile::ReadRecording(data.manifest(), "dataset.json", "", true);
    const control::TactileMap map = control::LearnTactileMap(rec.readings, rec.actions);
    double sum = 0;
    int slips = 0;
    for (Eigen::Index t = 0; t < rec.readings.rows(); ++t) {
      const Eigen::VectorXd s = rec.readings.row(t).transpose();
      sum += control::NextAction(map, rec.actions.row(t).transpose(), s)[0];
      slips += control::Slipping(map, s) ? 1 : 0;
    }
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(slips);
  }
  state.SetItemsProcessed(state.iterations() * 100000);
}
BENCHMARK(BM_RecordedDataset1e5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
