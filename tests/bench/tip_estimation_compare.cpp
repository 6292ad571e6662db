// toolframe_tip_estimation_compare INPUT.json [REPETITIONS]: the maximum-likelihood tip (paper 2,
// eqs. 1-2) with fixed mixture parameters on the observations of INPUT.json, by Ceres (the default
// solver) and by toolframe's Nelder-Mead; prints one JSON object with each estimate, its objective
// (NegativeLogPosterior) and the median wall time of EstimateTip over REPETITIONS runs (default
// 50). Used by scripts/compare_tip_estimation.py against SciPy's Nelder-Mead.
//
// INPUT.json: {"camera": {"width", "height", "fx", "fy", "cx", "cy", "distortion": [...]},
//   "sigma_t_px", "sigma_f_px", "mixing",
//   "prior": {"max_distance_m", "wall_per_m", "spheres": [{"centre": [3], "radius"}],
//             "boxes": [{"min": [3], "max": [3]}]},
//   "observations": [{"detection": [u, v], "rotation": [[3], [3], [3]], "translation": [3]}]}
// with rotation and translation those of camera_from_hand (rotation row-major).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/tip_estimation/estimator.h"

namespace {

using nlohmann::json;
namespace te = toolframe::tip_estimation;

Eigen::Vector3d Vec3(const json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

json Run(const toolframe::camera::PinholeCamera& camera, const std::vector<te::Observation>& obs,
         const te::EstimateOptions& options, int repetitions) {
  std::vector<double> ms;
  te::Estimate e;
  for (int r = 0; r < repetitions; ++r) {
    const auto start = std::chrono::steady_clock::now();
    e = te::EstimateTip(camera, obs, options);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
  }
  std::sort(ms.begin(), ms.end());
  const double objective =
      te::NegativeLogPosterior(camera, obs, e.tip_in_hand_m, *options.sigma_t_px,
                               *options.sigma_f_px, *options.mixing, options.prior);
  return {{"tip_in_hand_m", {e.tip_in_hand_m.x(), e.tip_in_hand_m.y(), e.tip_in_hand_m.z()}},
          {"objective", objective},
          {"usable", e.usable},
          {"reason", e.reason},
          {"solver_iterations", e.solver_iterations},
          {"inliers", e.inliers},
          {"median_ms", ms[ms.size() / 2]},
          {"repetitions", repetitions}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s INPUT.json [REPETITIONS]\n", argv[0]);
    return 2;
  }
  try {
    std::ifstream in(argv[1]);
    if (!in) {
      std::fprintf(stderr, "error: cannot read %s\n", argv[1]);
      return 2;
    }
    const json j = json::parse(in);
    const int repetitions = argc > 2 ? std::max(1, std::stoi(argv[2])) : 50;
    toolframe::camera::PinholeCamera camera;
    const json& c = j.at("camera");
    camera.width_px = c.at("width").get<int>();
    camera.height_px = c.at("height").get<int>();
    camera.fx_px = c.at("fx").get<double>();
    camera.fy_px = c.at("fy").get<double>();
    camera.cx_px = c.at("cx").get<double>();
    camera.cy_px = c.at("cy").get<double>();
    camera.distortion = c.value("distortion", std::vector<double>{});
    te::EstimateOptions options;
    options.sigma_t_px = j.at("sigma_t_px").get<double>();
    options.sigma_f_px = j.at("sigma_f_px").get<double>();
    options.mixing = j.at("mixing").get<double>();
    if (j.contains("prior")) {
      const json& p = j.at("prior");
      options.prior.max_distance_m = p.value("max_distance_m", options.prior.max_distance_m);
      options.prior.wall_per_m = p.value("wall_per_m", options.prior.wall_per_m);
      for (const json& s : p.value("spheres", json::array())) {
        options.prior.body_spheres.push_back({Vec3(s.at("centre")), s.at("radius").get<double>()});
      }
      for (const json& b : p.value("boxes", json::array())) {
        options.prior.body_boxes.push_back({Vec3(b.at("min")), Vec3(b.at("max"))});
      }
    }
    std::vector<te::Observation> observations;
    for (const json& o : j.at("observations")) {
      Eigen::Matrix3d r;
      for (int row = 0; row < 3; ++row) r.row(row) = Vec3(o.at("rotation").at(row)).transpose();
      if (const auto problem = toolframe::CheckRotation(r)) {
        std::fprintf(stderr, "error: observation %zu: %s\n", observations.size(), problem->c_str());
        return 2;
      }
      te::Observation obs;
      obs.detection_px = {o.at("detection").at(0).get<double>(),
                          o.at("detection").at(1).get<double>()};
      obs.camera_from_hand = toolframe::Rigid3(r, Vec3(o.at("translation")));
      observations.push_back(obs);
    }
    json out;
    options.solver = te::Solver::kCeres;
    out["ceres"] = Run(camera, observations, options, repetitions);
    options.solver = te::Solver::kNelderMead;
    out["nelder_mead"] = Run(camera, observations, options, repetitions);
    std::printf("%s\n", out.dump(2).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
