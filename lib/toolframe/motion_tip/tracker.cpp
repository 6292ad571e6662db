#include "toolframe/motion_tip/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "toolframe/core/error.h"
#include "toolframe/motion_tip/stages.h"

namespace toolframe::motion_tip {
namespace {

double Bilinear(const TrackFrame& f, double x, double y) {
  if (!(x >= 0 && y >= 0 && x <= f.width - 1 && y <= f.height - 1)) return -1;  // outside
  const int x0 = std::min(f.width - 2, static_cast<int>(x)),
            y0 = std::min(f.height - 2, static_cast<int>(y));
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int xx, int yy) {
    return static_cast<double>(
        f.grey[static_cast<std::size_t>(yy) * static_cast<std::size_t>(f.width) +
               static_cast<std::size_t>(xx)]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

}  // namespace

TipTracker::TipTracker(camera::PinholeCamera camera, const Eigen::Vector3d& tip_in_hand_m,
                       double scale_px_at_1m, TrackerOptions options)
    : camera_(std::move(camera)),
      tip_in_hand_m_(tip_in_hand_m),
      scale_px_at_1m_(scale_px_at_1m),
      options_(options) {}

bool TipTracker::Predict(const TrackFrame& frame, Eigen::Vector2d* px, double* angle,
                         double* scale) const {
  const Eigen::Vector3d c = frame.camera_from_hand * tip_in_hand_m_;
  const Eigen::Vector3d h = frame.camera_from_hand.translation;
  if (!(c.z() > 0.01) || !(h.z() > 0.01)) return false;
  *px = camera_.Project(c);
  if (!px->allFinite() || px->x() < 0 || px->y() < 0 || px->x() > frame.width - 1 ||
      px->y() > frame.height - 1)
    return false;
  const Eigen::Vector2d hand = camera_.Project(h);
  const Eigen::Vector2d d = *px - hand;
  *angle = d.allFinite() && d.norm() > 1e-6 ? std::atan2(d.y(), d.x()) : 0.0;
  *scale = std::max(1.0, scale_px_at_1m_ / c.z());
  return true;
}

std::vector<float> TipTracker::Descriptor(const TrackFrame& frame, const Eigen::Vector2d& at,
                                          double angle, double scale_px) const {
  // The patch: its +x along the hand-to-tip direction, spanning patch_scales tip radii.
  const int n = options_.patch_px;
  const double step = options_.patch_scales * scale_px / n;
  const double c = std::cos(angle), s = std::sin(angle);
  std::vector<float> d(static_cast<std::size_t>(n * n));
  double sum = 0, sum2 = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double u = (i - n / 2.0 + 0.5) * step, v = (j - n / 2.0 + 0.5) * step;
      double g = Bilinear(frame, at.x() + c * u - s * v, at.y() + s * u + c * v);
      if (g < 0) g = 0;
      d[static_cast<std::size_t>(j * n + i)] = static_cast<float>(g);
      sum += g;
      sum2 += g * g;
    }
  }
  // Zero mean, unit spread: lighting changes do not count.
  const double mean = sum / (n * n), sd = std::sqrt(std::max(0.0, sum2 / (n * n) - mean * mean));
  for (float& x : d) x = static_cast<float>((x - mean) / std::max(sd, 1e-3));
  return d;
}

bool TipTracker::AddModelFrame(const TrackFrame& frame, const Candidate* detection) {
  Eigen::Vector2d p;
  double angle = 0, scale = 0;
  if (!Predict(frame, &p, &angle, &scale)) return false;
  if (detection && (detection->px - p).norm() <= options_.model_radius_px) p = detection->px;
  patches_.push_back(Descriptor(frame, p, angle, scale));
  return true;
}

void TipTracker::FinishModel() {
  const std::size_t m = patches_.empty() ? 0 : patches_.front().size();
  mean_.assign(m, 0.0f);
  inverse_variance_.assign(m, 1.0f);
  if (patches_.size() < 2) return;
  for (const auto& p : patches_)
    for (std::size_t k = 0; k < m; ++k) mean_[k] += p[k];
  for (float& x : mean_) x /= static_cast<float>(patches_.size());
  std::vector<double> var(m, 0.0);
  for (const auto& p : patches_)
    for (std::size_t k = 0; k < m; ++k) var[k] += (p[k] - mean_[k]) * (p[k] - mean_[k]);
  for (std::size_t k = 0; k < m; ++k)
    inverse_variance_[k] = static_cast<float>(
        1.0 / std::max(options_.min_variance, var[k] / static_cast<double>(patches_.size() - 1)));
}

TrackResult TipTracker::Track(const TrackFrame& frame) {
  TrackResult r;
  r.frame_id = frame.frame_id;
  double angle = 0, scale = 0;
  if (!Predict(frame, &r.predicted_px, &angle, &scale) || mean_.empty()) return r;
  // The error vector (tracked - predicted) changes smoothly: extrapolated from the last two.
  Eigen::Vector2d extrapolated = Eigen::Vector2d::Zero();
  if (errors_.size() == 1) extrapolated = errors_[0];
  if (errors_.size() >= 2)
    extrapolated = 2 * errors_[errors_.size() - 1] - errors_[errors_.size() - 2];
  const double sp = options_.prediction_sigma_px, se = options_.extrapolation_sigma_px;
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_px = r.predicted_px;
  const double radius = options_.search_radius_px;
  for (double dy = -radius; dy <= radius; dy += options_.step_px) {
    for (double dx = -radius; dx <= radius; dx += options_.step_px) {
      const Eigen::Vector2d off(dx, dy);
      if (off.norm() > radius) continue;
      const std::vector<float> d = Descriptor(frame, r.predicted_px + off, angle, scale);
      double ll = 0;
      for (std::size_t k = 0; k < d.size(); ++k) {
        const double e = d[k] - mean_[k];
        ll -= 0.5 * e * e * inverse_variance_[k];
      }
      const double score = ll - off.squaredNorm() / (2 * sp * sp) -
                           (off - extrapolated).squaredNorm() / (2 * se * se);
      if (score > best) {
        best = score;
        best_px = r.predicted_px + off;
      }
    }
  }
  r.tracked = true;
  r.tracked_px = best_px;
  r.score = best;
  errors_.push_back(best_px - r.predicted_px);
  if (errors_.size() > 2) errors_.erase(errors_.begin());
  // The visual re-estimate: the point on the tracked pixel's ray nearest the current estimate.
  r.tip_visual_in_hand_m = tip_in_hand_m_;
  if (const auto n = camera_.NormalizedFromPixel(best_px)) {
    const Rigid3 hand_from_camera = frame.camera_from_hand.Inverse();
    const Eigen::Vector3d o = hand_from_camera.translation;
    const Eigen::Vector3d dir =
        (hand_from_camera.rotation * Eigen::Vector3d(n->x(), n->y(), 1)).normalized();
    r.tip_visual_in_hand_m = o + std::max(0.0, (tip_in_hand_m_ - o).dot(dir)) * dir;
  }
  return r;
}

std::vector<TrackResult> TrackGrasp(const dataset::Dataset& data,
                                    const std::vector<const Detection*>& detections,
                                    const Eigen::Vector3d& tip_in_hand_m,
                                    const TrackerOptions& options) {
  std::vector<TrackResult> out;
  if (detections.empty()) return out;
  const camera::PinholeCamera& cam = CameraOf(data, data.frame(detections.front()->frame_index));
  std::vector<double> scales;
  for (const Detection* d : detections) {
    const dataset::Frame& f = data.frame(d->frame_index);
    const double z = (f.camera_from_hand * tip_in_hand_m).z();
    if (d->status == Status::kFound && !d->candidates.empty() && z > 0)
      scales.push_back(d->candidates.front().scale_px * z);
  }
  double scale_at_1m = 0.008 * cam.fx_px;
  if (!scales.empty()) {
    std::nth_element(scales.begin(),
                     scales.begin() + static_cast<std::ptrdiff_t>(scales.size() / 2), scales.end());
    scale_at_1m = scales[scales.size() / 2];
  }
  TipTracker tracker(cam, tip_in_hand_m, scale_at_1m, options);
  auto load = [&](const Detection* d, TrackFrame* t) {
    const dataset::Frame& f = data.frame(d->frame_index);
    try {
      const cv::Mat1b g = LoadGrey(data, f);
      t->frame_id = f.id;
      t->width = g.cols;
      t->height = g.rows;
      t->grey.assign(g.begin(), g.end());
      t->camera_from_hand = f.camera_from_hand;
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  TrackFrame t;
  for (const Detection* d : detections)
    if (load(d, &t))
      tracker.AddModelFrame(t, d->status == Status::kFound && !d->candidates.empty()
                                   ? &d->candidates.front()
                                   : nullptr);
  if (tracker.model_size() < 2) return out;
  tracker.FinishModel();
  for (const Detection* d : detections) {
    if (load(d, &t)) {
      out.push_back(tracker.Track(t));
    } else {
      TrackResult r;
      r.frame_id = d->frame_id;
      out.push_back(r);
    }
  }
  return out;
}

}  // namespace toolframe::motion_tip
