// toolframe_articulation_normals_compare DATASET...: the accuracy and the cost of the flap
// tracker's normal methods (articulation::EstimateNormals) on datasets written by `toolframe synth
// flap-depth`. Per frame with the flap visible: the tool's mask (ToolMask, the synthetic hand's
// self-box, the frame's contact and effector for the finger), the flap's pixels (label 2 of the
// frame's "color" label PNG) inside it, and per method and size the angle between each of those
// pixels' normals and the true flap normal (|dot|: normals are lines). Prints a markdown table:
// the median and the 95th percentile of the pooled pixel errors, the median of the per-frame
// medians, the fraction of the flap's pixels with a normal, and the mean EstimateNormals time per
// frame (this thread only). Downstream, with the default histogram and clusters (SegmentParts):
// the part with the most flap pixels (an oracle assignment, not the tracker's), the angle between
// its mean normal and the true one, and whether flap pixels are most of its points. Also what the
// tool's mask holds by label (tool 1-2, hand and finger 3-4, background 0 and 5+).
// Also the window cap of the integral-image methods on the flap's pixels: PCL 1.13's distance map
// (integral_image_normal.hpp, reproduced below), as PCL uses min(distance, smoothing) as the window
// and gives no normal where that is <= 2 px. docs/flap-normals.md has a run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/articulation/stages.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"

namespace {

using namespace toolframe;  // NOLINT(google-build-using-namespace): a comparison tool

constexpr double kPi = 3.14159265358979323846;

struct Config {
  std::string label;  // method name
  std::string size;   // "20 px", "15 mm"
  articulation::NormalOptions options;
  std::vector<float> errors_deg;        // pooled over every flap pixel with a normal
  std::vector<double> part_errors_deg;  // per frame with a flap part: its mean normal's error
  int mostly_flap = 0;                  // frames whose flap part is mostly flap pixels
  std::vector<double> frame_median;     // per frame
  std::size_t flap_pixels = 0, with_normal = 0;
  double total_ms = 0;
  int frames = 0;
};

std::vector<Config> Configs() {
  using articulation::NormalMethod;
  std::vector<Config> out;
  for (NormalMethod m :
       {NormalMethod::kIntegralAverage3dGradient, NormalMethod::kIntegralCovariance,
        NormalMethod::kIntegralAverageDepthChange}) {
    for (double px : {10.0, 20.0, 30.0}) {
      Config c;
      c.label = articulation::NormalMethodName(m);
      c.size = std::to_string(static_cast<int>(px)) + " px";
      c.options.method = m;
      c.options.smoothing_px = px;
      c.options.max_depth_change_factor = 0.02;
      out.push_back(c);
    }
  }
  for (double mm : {10.0, 15.0, 25.0}) {
    Config c;
    c.label = articulation::NormalMethodName(NormalMethod::kKdTree);
    c.size = std::to_string(static_cast<int>(mm)) + " mm";
    c.options.method = NormalMethod::kKdTree;
    c.options.kdtree_radius_m = mm / 1000.0;
    out.push_back(c);
  }
  return out;
}

// PCL 1.13's distance map of IntegralImageNormalEstimation (computeFeature), on the masked cloud
// the stage gives PCL (non-tool points NaN): 0 at NaN points and at depth changes over
// factor * (|z| + 1) * 2 between 4-neighbours, else a chamfer distance (1, 1.4) to them. The flat
// indexing reproduces PCL's, row ends included.
std::vector<float> PclDistanceMap(const dataset::OrganizedCloud& cloud,
                                  const std::vector<std::uint8_t>& mask, double factor) {
  const auto w = static_cast<std::size_t>(cloud.width), h = static_cast<std::size_t>(cloud.height);
  auto z = [&](std::size_t i) {
    return mask[i] && cloud.points_in_camera[i].allFinite() ? cloud.points_in_camera[i].z()
                                                            : std::nanf("");
  };
  std::vector<std::uint8_t> change(w * h, 255);
  for (std::size_t r = 0; r + 1 < h; ++r) {
    for (std::size_t c = 0; c + 1 < w; ++c) {
      const std::size_t i = r * w + c;
      const float d = z(i), dr = z(i + 1), dd = z(i + w);
      const float limit = static_cast<float>(factor) * (std::abs(d) + 1.0f) * 2.0f;
      if (std::abs(d - dr) > limit || !std::isfinite(d) || !std::isfinite(dr))
        change[i] = change[i + 1] = 0;
      if (std::abs(d - dd) > limit || !std::isfinite(d) || !std::isfinite(dd))
        change[i] = change[i + w] = 0;
    }
  }
  std::vector<float> dist(w * h);
  for (std::size_t i = 0; i < w * h; ++i)
    dist[i] = change[i] == 0 ? 0.0f : static_cast<float>(w + h);
  for (std::size_t r = 1; r < h; ++r) {
    for (std::size_t c = 1; c < w; ++c) {
      const std::size_t i = r * w + c;
      const float m = std::min(std::min(dist[i - w - 1] + 1.4f, dist[i - w] + 1.0f),
                               std::min(dist[i - 1] + 1.0f, dist[i - w + 1] + 1.4f));
      dist[i] = std::min(dist[i], m);
    }
  }
  for (std::size_t r = h - 1; r-- > 0;) {
    for (std::size_t c = w - 1; c-- > 0;) {
      const std::size_t i = r * w + c;
      const float m = std::min(std::min(dist[i + w - 1] + 1.4f, dist[i + w] + 1.0f),
                               std::min(dist[i + 1] + 1.0f, dist[i + w + 1] + 1.4f));
      dist[i] = std::min(dist[i], m);
    }
  }
  return dist;
}

// Linear interpolation between order statistics; NaN for no values.
template <typename T>
double Quantile(std::vector<T> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  const double t = pos - static_cast<double>(lo);
  return (1 - t) * static_cast<double>(v[lo]) + t * static_cast<double>(v[hi]);
}

double Fraction(const std::vector<float>& v, float above) {
  if (v.empty()) return 0.0;
  const auto n = std::count_if(v.begin(), v.end(), [&](float x) { return x > above; });
  return 100.0 * static_cast<double>(n) / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DATASET... (folders written by toolframe synth flap-depth)\n",
                 argv[0]);
    return 2;
  }
  std::vector<Config> configs = Configs();
  articulation::CropOptions crop;
  crop.self_boxes = {{Eigen::Vector3d(-0.05, -0.05, -0.2), Eigen::Vector3d(0.05, 0.05, 0.095)}};
  int frames_used = 0, frames_skipped = 0;
  std::size_t label_flap_with_depth = 0, masked_flap = 0;
  std::vector<float> window_cap;             // PCL's distance map on the flap's pixels in the mask
  std::size_t mask_by_label[3] = {0, 0, 0};  // tool (1, 2), hand and finger (3, 4), other
  int frames_background = 0;                 // frames whose mask is over 10 % background
  try {
    for (int a = 1; a < argc; ++a) {
      const dataset::Dataset data = dataset::Dataset::Open(argv[a]);
      const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
      for (const dataset::Frame& frame : data.frames()) {
        const dataset::TruthFrame* t = truth.FindFrame(frame.id);
        if (t == nullptr || !t->flap_visible.value_or(false) || !t->flap_normal_in_camera ||
            t->label_files.count("color") == 0) {
          ++frames_skipped;
          continue;
        }
        const dataset::OrganizedCloud cloud = dataset::LoadCloud(data, frame);
        const std::filesystem::path label_path =
            data.Resolve(t->label_files.at("color"), "/frames/" + frame.id + "/label_files/color");
        const cv::Mat labels = cv::imread(label_path.string(), cv::IMREAD_UNCHANGED);
        if (labels.type() != CV_16UC1 || labels.cols != cloud.width ||
            labels.rows != cloud.height) {
          std::fprintf(stderr, "error: %s: not a 16-bit label image of the cloud's size\n",
                       label_path.string().c_str());
          return 1;
        }
        const std::vector<std::uint8_t> mask = articulation::ToolMask(
            cloud, frame.camera_from_hand, frame.contact_in_camera, frame.effector_in_camera, crop);
        std::vector<std::size_t> flap;
        std::size_t frame_mask = 0, frame_background = 0;
        for (int y = 0; y < cloud.height; ++y) {
          for (int x = 0; x < cloud.width; ++x) {
            const auto i = static_cast<std::size_t>(y * cloud.width + x);
            const std::uint16_t label = labels.at<std::uint16_t>(y, x);
            if (mask[i]) {
              ++frame_mask;
              ++mask_by_label[label == 1 || label == 2 ? 0 : label == 3 || label == 4 ? 1 : 2];
              frame_background += label == 0 || label >= 5 ? 1 : 0;
            }
            if (label != 2 || !cloud.points_in_camera[i].allFinite()) continue;
            ++label_flap_with_depth;
            if (mask[i]) flap.push_back(i);
          }
        }
        if (flap.empty()) {
          ++frames_skipped;
          continue;
        }
        ++frames_used;
        frames_background += 10 * frame_background > frame_mask ? 1 : 0;
        masked_flap += flap.size();
        const Eigen::Vector3f truth_n = t->flap_normal_in_camera->normalized().cast<float>();
        const std::vector<float> dist = PclDistanceMap(cloud, mask, 0.02);
        for (std::size_t i : flap) window_cap.push_back(dist[i]);
        std::vector<std::uint8_t> is_flap(mask.size(), 0);
        for (std::size_t i : flap) is_flap[i] = 1;
        for (Config& c : configs) {
          const auto t0 = std::chrono::steady_clock::now();
          const std::vector<Eigen::Vector3f> normals =
              articulation::EstimateNormals(cloud, mask, c.options);
          c.total_ms +=
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                  .count();
          ++c.frames;
          std::vector<float> frame_errors;
          for (std::size_t i : flap) {
            ++c.flap_pixels;
            if (!normals[i].allFinite()) continue;
            ++c.with_normal;
            const float d = std::min(1.0f, std::abs(normals[i].dot(truth_n)));
            frame_errors.push_back(static_cast<float>(std::acos(d) * 180.0 / kPi));
          }
          if (!frame_errors.empty()) c.frame_median.push_back(Quantile(frame_errors, 0.5));
          c.errors_deg.insert(c.errors_deg.end(), frame_errors.begin(), frame_errors.end());
          // Downstream: the part with the most flap pixels.
          const articulation::NormalHistogram histogram =
              articulation::BuildNormalHistogram(normals, mask);
          const std::vector<articulation::Part> parts =
              articulation::SegmentParts(normals, mask, histogram, articulation::ClusterOptions{});
          const articulation::Part* best = nullptr;
          std::size_t best_flap = 0;
          for (const articulation::Part& p : parts) {
            std::size_t on_flap = 0;
            for (int i : p.points) on_flap += is_flap[static_cast<std::size_t>(i)];
            if (on_flap > best_flap) best = &p, best_flap = on_flap;
          }
          if (best != nullptr) {
            const double d = std::min(1.0, std::abs(best->mean_normal.dot(truth_n.cast<double>())));
            c.part_errors_deg.push_back(std::acos(d) * 180.0 / kPi);
            c.mostly_flap += 2 * best_flap > best->points.size() ? 1 : 0;
          }
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::printf(
      "%d frames with the flap visible and in the tool's mask (%d skipped), %zu flap pixels in "
      "the mask (%.1f %% of the flap's pixels with depth)\n\n",
      frames_used, frames_skipped, masked_flap,
      label_flap_with_depth > 0
          ? 100.0 * static_cast<double>(masked_flap) / static_cast<double>(label_flap_with_depth)
          : 0.0);
  const double in_mask =
      static_cast<double>(mask_by_label[0] + mask_by_label[1] + mask_by_label[2]);
  std::printf(
      "the tool's mask in those frames: %.1f %% tool (labels 1, 2), %.1f %% hand and finger (3, "
      "4), %.1f %% background (0, 5+); %d frames with over 10 %% background\n\n",
      in_mask > 0 ? 100.0 * static_cast<double>(mask_by_label[0]) / in_mask : 0.0,
      in_mask > 0 ? 100.0 * static_cast<double>(mask_by_label[1]) / in_mask : 0.0,
      in_mask > 0 ? 100.0 * static_cast<double>(mask_by_label[2]) / in_mask : 0.0,
      frames_background);
  std::printf(
      "integral-image window cap on those pixels (PCL's distance map, factor 0.02): 10th "
      "percentile %.1f px, median %.1f px, 90th percentile %.1f px; %.1f %% above 2 px, %.1f %% "
      "above 10 px, %.1f %% above 20 px\n\n",
      Quantile(window_cap, 0.1), Quantile(window_cap, 0.5), Quantile(window_cap, 0.9),
      Fraction(window_cap, 2.0f), Fraction(window_cap, 10.0f), Fraction(window_cap, 20.0f));
  std::printf(
      "| method | window / radius | median error (deg) | 95th percentile (deg) | median of "
      "per-frame medians (deg) | flap pixels with a normal | mean time per frame (ms) | flap "
      "part's "
      "mean normal error, median / 95th percentile (deg) | frames whose flap part is mostly flap "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Config& c : configs) {
    const double per_frame = c.frames > 0 ? 1.0 / c.frames : 0.0;
    std::printf("| %s | %s | %.2f | %.2f | %.2f | %.1f %% | %.2f | %.2f / %.2f | %.1f %% |\n",
                c.label.c_str(), c.size.c_str(), Quantile(c.errors_deg, 0.5),
                Quantile(c.errors_deg, 0.95), Quantile(c.frame_median, 0.5),
                c.flap_pixels > 0 ? 100.0 * static_cast<double>(c.with_normal) /
                                        static_cast<double>(c.flap_pixels)
                                  : 0.0,
                c.total_ms * per_frame, Quantile(c.part_errors_deg, 0.5),
                Quantile(c.part_errors_deg, 0.95), 100.0 * c.mostly_flap * per_frame);
  }
  return 0;
}
