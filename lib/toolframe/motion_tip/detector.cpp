#include "toolframe/motion_tip/detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/parallel.h"
#include "toolframe/dataset/hand.h"
#include "toolframe/dataset/images.h"
#include "toolframe/motion_tip/stages.h"

namespace toolframe::motion_tip {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Each frame's grey image and edges, made by the first detection that needs them and shared with
// the others: a frame inside a sequence serves its own detection, the frame before's (as its
// partner) and the next one's (as the frame before), so each image is decoded and its edges found
// once per run. A slot is freed after its last use; a loading error is kept and rethrown to each
// detection that uses the frame.
class FrameImages {
 public:
  struct Images {
    cv::Mat1b grey;
    EdgeImage edges;
  };
  FrameImages(const dataset::Dataset& data, const std::vector<const dataset::Frame*>& frames,
              const EdgeOptions& options, const std::vector<int>& uses)
      : data_(data), frames_(frames), options_(options), slots_(frames.size()) {
    for (std::size_t i = 0; i < frames.size(); ++i) slots_[i].uses = uses[i];
  }
  // The frame's images. The time spent making them, if this call made them, is added to
  // `load_ms` (decoding) and `edges_ms` (smoothing, gradients, Canny).
  std::shared_ptr<const Images> Get(std::size_t i, double* load_ms, double* edges_ms) {
    Slot& s = slots_[i];
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (!s.images && !s.error) {
      try {
        const Clock::time_point t0 = Clock::now();
        auto images = std::make_shared<Images>();
        cv::Mat3b colour;
        images->grey = LoadGrey(data_, *frames_[i], options_.colour ? &colour : nullptr);
        const Clock::time_point t1 = Clock::now();
        images->edges = PrepareEdges(images->grey, options_, colour.empty() ? nullptr : &colour);
        *load_ms += Ms(t0, t1);
        *edges_ms += Ms(t1, Clock::now());
        s.images = std::move(images);
      } catch (...) {
        s.error = std::current_exception();
      }
    }
    if (s.error) std::rethrow_exception(s.error);
    return s.images;
  }
  // One use of the frame is over (whether or not it got the images).
  void Release(std::size_t i) {
    Slot& s = slots_[i];
    const std::lock_guard<std::mutex> lock(s.mutex);
    if (--s.uses <= 0) s.images.reset();
  }

 private:
  struct Slot {
    std::mutex mutex;
    std::shared_ptr<const Images> images;
    std::exception_ptr error;
    int uses = 0;
  };
  const dataset::Dataset& data_;
  const std::vector<const dataset::Frame*>& frames_;
  const EdgeOptions options_;
  std::vector<Slot> slots_;
};

// The detection of frames[self] paired with frames[partner] (the next frame, or the one before
// when `forward` is false), with frames[*before] for the static gate when given.
Detection DetectPair(const dataset::Dataset& data, const std::vector<const dataset::Frame*>& frames,
                     FrameImages& cache, std::size_t self_index, std::size_t partner_index,
                     bool forward, std::optional<std::size_t> before_index,
                     const DetectorOptions& o, const HandModel& hand) {
  const dataset::Frame& frame = *frames[self_index];
  const dataset::Frame& partner = *frames[partner_index];
  Detection d;
  d.frame_id = frame.id;
  d.grasp = frame.grasp;
  d.frame_index = frame.index;
  d.demonstration = frame.demonstration;
  d.paired_with = partner.id;
  const Clock::time_point start = Clock::now();
  try {
    // Each image is made once per run: `load` and `edges` time what this detection made first.
    const std::shared_ptr<const FrameImages::Images> self =
        cache.Get(self_index, &d.times.load, &d.times.edges);
    const std::shared_ptr<const FrameImages::Images> next =
        cache.Get(partner_index, &d.times.load, &d.times.edges);
    const std::shared_ptr<const FrameImages::Images> before =
        before_index ? cache.Get(*before_index, &d.times.load, &d.times.edges) : nullptr;
    const cv::Mat1b& a = self->grey;
    const EdgeImage &ea = self->edges, &eb = next->edges;
    const cv::Mat1b* other_smoothed =
        before && before->edges.smoothed.size() == a.size() ? &before->edges.smoothed : nullptr;
    const bool lk = o.motion.method == "lk";
    Clock::time_point t = Clock::now(), t2;
    std::vector<EdgeMotion> motions =
        lk ? TrackEdges(ea, eb, o.motion, o.edges.max_edges)
           : MatchEdges(ea, eb, o.motion, o.edges.max_edges, other_smoothed);
    // Paired with the frame before: the motion from it to this one, as if forward in time.
    if (!forward)
      for (EdgeMotion& m : motions) m.motion_px = -m.motion_px;
    t2 = Clock::now();
    d.times.motion = Ms(t, t2);
    t = t2;
    d.edges = static_cast<int>(motions.size());
    const GlobalMotion global = FitGlobalMotion(motions, o.motion);
    if (lk) {
      // Lucas-Kanade needs no recheck: it has no candidate set to pick a wrong edge from.
    } else if (forward) {
      RecheckAgainstModel(ea, eb, global, o.motion, &motions);
    } else {
      // The model is of the motion from the partner to this frame; matched the other way round.
      GlobalMotion back = global;
      back.affine = -global.affine;
      for (EdgeMotion& m : motions) m.motion_px = -m.motion_px;
      RecheckAgainstModel(ea, eb, back, o.motion, &motions);
      for (EdgeMotion& m : motions) m.motion_px = -m.motion_px;
    }
    // Row-major for the record.
    d.global_affine = {global.affine(0, 0), global.affine(0, 1), global.affine(0, 2),
                       global.affine(1, 0), global.affine(1, 1), global.affine(1, 2)};
    t2 = Clock::now();
    d.times.affine = Ms(t, t2);
    t = t2;
    const std::vector<double> weights = MotionWeights(motions, global, o.motion);
    if (!o.debug_dir.empty()) {
      // The motion-weighted edge map: grey image dimmed, each edge pixel coloured by its weight.
      cv::Mat canvas;
      cv::cvtColor(a / 3, canvas, cv::COLOR_GRAY2BGR);
      for (std::size_t i = 0; i < motions.size(); ++i) {
        const double v = std::min(1.0, weights[i] / 20.0);
        canvas.at<cv::Vec3b>(static_cast<int>(motions[i].px.y()),
                             static_cast<int>(motions[i].px.x())) =
            cv::Vec3b(static_cast<uchar>(255 * (1 - v)), static_cast<uchar>(80 + 100 * v),
                      static_cast<uchar>(255 * v));
      }
      std::filesystem::create_directories(o.debug_dir);
      std::string csv = "u,v,du,dv,weight,cxx,cxy,cyy\n";
      for (std::size_t i = 0; i < motions.size(); ++i) {
        const EdgeMotion& m = motions[i];
        csv += std::to_string(m.px.x()) + "," + std::to_string(m.px.y()) + "," +
               std::to_string(m.motion_px.x()) + "," + std::to_string(m.motion_px.y()) + "," +
               std::to_string(weights[i]) + "," + std::to_string(m.covariance(0, 0)) + "," +
               std::to_string(m.covariance(0, 1)) + "," + std::to_string(m.covariance(1, 1)) + "\n";
      }
      WriteFileAtomic(std::filesystem::path(o.debug_dir) / (frame.id + "_edges.csv"), csv);
      std::vector<std::uint8_t> png;
      cv::imencode(".png", canvas, png);
      WriteFileAtomic(std::filesystem::path(o.debug_dir) / (frame.id + "_weights.png"),
                      std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    }
    d.moving_edges = static_cast<int>(
        std::count_if(weights.begin(), weights.end(), [](double w) { return w > 3.0; }));
    t2 = Clock::now();
    d.times.weighting = Ms(t, t2);
    t = t2;
    const bool exclude = !frame.demonstration && frame.has_hand_pose && !hand.shapes.empty();
    const int keep = frame.demonstration ? o.demonstration_candidates : o.robot_candidates;
    // The distal choice assumes a still camera: the background then holds still, and distance
    // from the hand in the image stands for speed about it. With the global motion moving an
    // image corner by more than distal_max_global_px, the background moves too (and, with
    // parallax, votes), so the paper's strongest is kept.
    double global_px = 0.0;
    for (const double u : {0.0, static_cast<double>(a.cols)})
      for (const double v : {0.0, static_cast<double>(a.rows)})
        global_px = std::max(global_px, (global.affine * Eigen::Vector3d(u, v, 1)).norm());
    const bool distal = !frame.demonstration && frame.has_hand_pose && o.distal_fraction > 0 &&
                        global_px <= o.distal_max_global_px;
    // The robot's own hand (docs/motion-tip.md, stage 6): a candidate whose ray meets one of its
    // shapes is dropped before the candidates' mutual suppression, so a response on the hand
    // cannot hide a weaker one beside it (the tip of a short tool).
    int on_hand = 0;
    std::function<bool(const Candidate&)> admit;
    const camera::PinholeCamera& cam = CameraOf(data, frame);
    if (exclude) {
      admit = [&](const Candidate& k) {
        const std::optional<Eigen::Vector2d> n = cam.NormalizedFromPixel(k.px);
        if (!n) return false;
        if (RayMeetsHand(frame.camera_from_hand, Eigen::Vector3d(n->x(), n->y(), 1), hand)) {
          ++on_hand;
          return false;
        }
        return true;
      };
    }
    // With the distal choice the whole pool is kept here, cut to `keep` after it.
    std::vector<Candidate> peaks;
    const bool robot_pose =
        !frame.demonstration && frame.has_hand_pose && frame.camera_from_hand.translation.z() > 0;
    d.candidates =
        InterestPoints(motions, weights, a.size(), o.interest, distal ? keep + 200 : keep, admit,
                       robot_pose && o.end_min_ratio > 0 ? &peaks : nullptr);
    const bool any_before_exclusion = !d.candidates.empty() || on_hand > 0;
    if (distal && !d.candidates.empty()) {
      // toolframe's distal choice (docs/motion-tip.md): of the candidates at least
      // `distal_fraction` as strong as the strongest, the one farthest in the image from the
      // hand's origin goes first (the tip is the tool's point farthest from the hand's centre of
      // rotation, paper 2 sec. III-A).
      const Eigen::Vector3d hand_origin = frame.camera_from_hand.translation;
      if (hand_origin.z() > 0) {
        const Eigen::Vector2d hand_px = CameraOf(data, frame).Project(hand_origin);
        const double floor = o.distal_fraction * d.candidates.front().response;
        double farthest = 0.0;
        for (const Candidate& c : d.candidates)
          if (c.response >= floor) farthest = std::max(farthest, (c.px - hand_px).norm());
        // Within `distal_tie_px` of the farthest distance is a tie (positions are that
        // uncertain): the strongest of those (the list is strongest first).
        std::size_t best = 0;
        for (std::size_t i = 0; i < d.candidates.size(); ++i) {
          const Candidate& c = d.candidates[i];
          if (c.response >= floor && (c.px - hand_px).norm() >= farthest - o.distal_tie_px) {
            best = i;
            break;
          }
        }
        std::rotate(d.candidates.begin(), d.candidates.begin() + static_cast<std::ptrdiff_t>(best),
                    d.candidates.begin() + static_cast<std::ptrdiff_t>(best) + 1);
      }
    }
    if (static_cast<int>(d.candidates.size()) > keep)
      d.candidates.resize(static_cast<std::size_t>(keep));
    // Stage 6d: a corner of a broader end replaced by that end's middle (not by a peak on the
    // robot's hand).
    if (robot_pose && o.end_min_ratio > 0 && !d.candidates.empty()) {
      if (const std::optional<Candidate> end = EndOfLargerScale(
              motions, weights, peaks, d.candidates.front(), o.end_min_ratio, o.end_max_offset);
          end && (!admit || admit(*end)))
        d.candidates.front() = *end;
    }
    // Stage 6c: the chosen candidate's point carried along the tool's axis to its last edge.
    if (o.extend_along_axis && robot_pose && !d.candidates.empty()) {
      Candidate& first = d.candidates.front();
      // Then on along a moving image ridge (the point's last pixels), when asked for.
      RidgeOptions ridge;
      if (o.axis_ridge_grey > 0) {
        ridge.image = &ea.smoothed;
        ridge.next = &eb.smoothed;
        ridge.min_grey = o.axis_ridge_grey;
        ridge.max_px = o.axis_ridge_px;
      }
      if (const std::optional<Eigen::Vector2d> p =
              EndAlongAxis(motions, weights, first, cam.Project(frame.camera_from_hand.translation),
                           o.axis_extend_px, o.axis_min_anisotropy, ridge))
        first.px = *p;
    }
    t2 = Clock::now();
    d.times.interest = Ms(t, t2);
    if (d.candidates.empty()) {
      d.status = Status::kNotFound;
      d.reason = d.moving_edges == 0 ? "no edge moves apart from the image's global motion"
                 : any_before_exclusion
                     ? "every interest point lies on the robot's own hand (--hand-exclusion-m)"
                     : "no interest point above the response threshold";
    } else {
      d.status = Status::kFound;
    }
  } catch (const InputError& e) {
    d.status = Status::kFailed;
    d.reason = e.what();
  } catch (const cv::Exception& e) {
    d.status = Status::kFailed;
    d.reason = std::string("OpenCV: ") + e.what();
  }
  d.times.total = Ms(start, Clock::now());
  return d;
}

}  // namespace

HandModel HandModelFor(const dataset::Manifest& manifest, const DetectorOptions& options) {
  HandModel hand;
  if (options.use_dataset_hand_shapes && !manifest.hand_shapes.empty()) {
    hand.shapes = manifest.hand_shapes;
    hand.margin_m = options.hand_shape_margin_m;
  } else if (options.hand_exclusion_radius_m > 0) {
    dataset::HandShape capsule;
    capsule.a_m = options.hand_exclusion_from_m;
    capsule.b_m = options.hand_exclusion_to_m;
    capsule.radius_m = options.hand_exclusion_radius_m;
    hand.shapes.push_back(capsule);
  }
  return hand;
}

bool RayMeetsHand(const Rigid3& camera_from_hand, const Eigen::Vector3d& ray_in_camera,
                  const HandModel& hand) {
  return std::isfinite(
      dataset::RayToHandShapes(camera_from_hand, ray_in_camera, hand.shapes, hand.margin_m));
}

const camera::PinholeCamera& CameraOf(const dataset::Dataset& data, const dataset::Frame& frame) {
  return data.manifest().SensorOf(frame).type == dataset::SensorType::kStereo
             ? data.StereoCalibrationOf(frame.sensor).left
             : data.MonoCalibrationOf(frame.sensor);
}

cv::Mat1b LoadGrey(const dataset::Dataset& data, const dataset::Frame& frame, cv::Mat3b* colour) {
  const dataset::Sensor& sensor = data.manifest().SensorOf(frame);
  const char* role = sensor.type == dataset::SensorType::kStereo ? "left" : "image";
  const cv::Mat image =
      dataset::LoadImage(data, frame, role, colour ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
  const camera::PinholeCamera& cam = CameraOf(data, frame);
  dataset::CheckImageSize(data, frame, role, image, cam.width_px, cam.height_px);
  if (!colour) return image;
  *colour = image;
  cv::Mat1b grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

const char* StatusName(Status status) {
  switch (status) {
    case Status::kFound:
      return "found";
    case Status::kNotFound:
      return "not found";
    case Status::kFailed:
      break;
  }
  return "failed";
}

std::string DetectorOptions::Problem() const {
  if (!(edges.blur_sigma_px >= 0 && edges.blur_sigma_px <= 10))
    return "--blur-sigma-px: must be in [0, 10]";
  if (!(edges.canny_low > 0 && edges.canny_high >= edges.canny_low))
    return "--canny-low/--canny-high: need 0 < low <= high";
  if (edges.max_edges < 1) return "--max-edges: must be >= 1";
  if (motion.patch_radius_px < 1 || motion.patch_radius_px > 10)
    return "--patch-radius-px: must be in 1..10";
  if (motion.search_radius_px < 1 || motion.search_radius_px > 200)
    return "--search-radius-px: must be in 1..200";
  if (!(motion.noise_grey > 0)) return "--noise-grey: must be > 0";
  if (!(motion.orientation_tolerance_deg > 0 && motion.orientation_tolerance_deg <= 180))
    return "orientation_tolerance_deg: must be in (0, 180]";
  if (motion.method != "block" && motion.method != "lk") return "--motion: block or lk";
  if (motion.lk_window_px < 5 || motion.lk_levels < 0 || motion.lk_levels > 6)
    return "--lk-window-px >= 5, --lk-levels in 0..6";
  if (!(interest.min_radius_px >= 1)) return "--min-radius-px: must be >= 1";
  if (interest.scales < 1 || interest.scales > 20) return "--scales: must be in 1..20";
  if (robot_candidates < 1 || demonstration_candidates < 1) return "--candidates: must be >= 1";
  if (threads < 0) return "--threads: must be >= 0";
  if (!(distal_fraction >= 0 && distal_fraction <= 1)) return "--distal-fraction: must be in 0..1";
  if (!(distal_tie_px >= 0)) return "--distal-tie-px: must be >= 0";
  if (!(axis_extend_px >= 0)) return "--axis-extend-px: must be >= 0";
  if (!(axis_min_anisotropy >= 1)) return "--axis-min-anisotropy: must be >= 1";
  if (!(axis_ridge_grey >= 0)) return "--axis-ridge-grey: must be >= 0";
  if (!(axis_ridge_px >= 0)) return "--axis-ridge-px: must be >= 0";
  if (!(end_min_ratio >= 0)) return "--end-min-ratio: must be >= 0";
  if (!(end_max_offset > 0)) return "--end-max-offset: must be > 0";
  if (!(distal_max_global_px >= 0)) return "--distal-max-global-px: must be >= 0";
  if (!(hand_exclusion_radius_m >= 0) || !hand_exclusion_from_m.allFinite() ||
      !hand_exclusion_to_m.allFinite())
    return "--hand-exclusion-m: must be >= 0";
  if (!(hand_shape_margin_m >= 0)) return "--hand-shape-margin-m: must be >= 0";
  return "";
}

std::vector<Detection> DetectAll(const dataset::Dataset& data, const DetectorOptions& options) {
  // Frames of camera sensors with images, in manifest order; each paired with the next frame of the
  // same sensor and grasp.
  std::vector<const dataset::Frame*> frames;
  for (const dataset::Frame& f : data.frames()) {
    const dataset::SensorType type = data.manifest().SensorOf(f).type;
    if (type == dataset::SensorType::kMono || type == dataset::SensorType::kStereo)
      frames.push_back(&f);
  }
  std::map<std::pair<std::string, std::string>, std::vector<std::size_t>> sequences;
  for (std::size_t i = 0; i < frames.size(); ++i)
    sequences[{frames[i]->sensor, frames[i]->grasp}].push_back(i);
  std::vector<std::pair<std::size_t, bool>> partner(frames.size(), {0, true});
  // The frame on the other side (the one before, for a frame paired with the next): an edge that
  // matches at zero displacement in either neighbour is static (occluded in one of them by the
  // moving tool, not moving itself; docs/motion-tip.md, stage 2).
  std::vector<std::optional<std::size_t>> other(frames.size());
  std::vector<bool> alone(frames.size(), false);
  for (const auto& entry : sequences) {
    const std::vector<std::size_t>& s = entry.second;
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (s.size() < 2) {
        alone[s[k]] = true;
      } else if (k + 1 < s.size()) {
        partner[s[k]] = {s[k + 1], true};
        // (The gate is block matching's; Lucas-Kanade has none.)
        if (k > 0 && options.motion.method == "block" && options.motion.static_gate &&
            options.motion.static_either_neighbour)
          other[s[k]] = s[k - 1];
      } else {
        partner[s[k]] = {s[k - 1], false};
      }
    }
  }
  const HandModel hand = HandModelFor(data.manifest(), options);
  // Uses of each frame's images: its own detection, and each detection that pairs with it or
  // takes it as the frame before (a frame alone has no detection that uses it).
  std::vector<int> uses(frames.size(), 0);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (alone[i]) continue;
    ++uses[i];
    ++uses[partner[i].first];
    if (other[i]) ++uses[*other[i]];
  }
  FrameImages cache(data, frames, options.edges, uses);
  std::vector<Detection> out(frames.size());
  ParallelFor(frames.size(), options.threads, [&](std::size_t i) {
    if (alone[i]) {
      Detection& d = out[i];
      d.frame_id = frames[i]->id;
      d.grasp = frames[i]->grasp;
      d.frame_index = frames[i]->index;
      d.demonstration = frames[i]->demonstration;
      d.status = Status::kFailed;
      d.reason = "the only frame of its sensor and grasp: no motion to measure";
      return;
    }
    out[i] = DetectPair(data, frames, cache, i, partner[i].first, partner[i].second, other[i],
                        options, hand);
    cache.Release(i);
    cache.Release(partner[i].first);
    if (other[i]) cache.Release(*other[i]);
  });
  return out;
}

}  // namespace toolframe::motion_tip
