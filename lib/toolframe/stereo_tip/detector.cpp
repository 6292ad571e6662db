#include "toolframe/stereo_tip/detector.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "toolframe/camera/stereo.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"
#include "toolframe/core/parallel.h"
#include "toolframe/dataset/images.h"
#include "toolframe/levelset/chan_vese.h"
#include "toolframe/stereo_tip/stages.h"

namespace toolframe::stereo_tip {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

cv::Mat1b Grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat1b grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

cv::Mat1b Dilate(const cv::Mat1b& mask, int px) {
  if (px <= 0) return mask.clone();
  cv::Mat1b out;
  cv::dilate(mask, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * px + 1, 2 * px + 1}));
  return out;
}

// The connected component of `mask` overlapping `reference` most.
cv::Mat1b BestOverlap(const cv::Mat1b& mask, const cv::Mat1b& reference) {
  cv::Mat1i labels;
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  std::vector<int> overlap(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if (labels(y, x) > 0 && reference(y, x)) ++overlap[static_cast<std::size_t>(labels(y, x))];
  cv::Mat1b out(mask.size(), uchar(0));
  if (n <= 1) return out;
  const int best =
      static_cast<int>(std::max_element(overlap.begin() + 1, overlap.end()) - overlap.begin());
  if (overlap[static_cast<std::size_t>(best)] == 0) return out;
  out.setTo(255, labels == best);
  return out;
}

cv::Mat1b LargestComponent(const cv::Mat1b& mask) {
  cv::Mat1i labels, stats;
  cv::Mat centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  cv::Mat1b out(mask.size(), uchar(0));
  if (n <= 1) return out;
  int best = 1;
  for (int i = 2; i < n; ++i)
    if (stats(i, cv::CC_STAT_AREA) > stats(best, cv::CC_STAT_AREA)) best = i;
  out.setTo(255, labels == best);
  return out;
}

cv::Rect Clamp(const cv::Rect& r, const cv::Size& size) { return r & cv::Rect({0, 0}, size); }

void Debug(const DetectorOptions& o, const std::string& id, const char* what,
           const cv::Mat& image) {
  if (o.debug_dir.empty()) return;
  cv::Mat out = image;
  if (image.type() == CV_32F) {
    cv::Mat finite = image.clone();
    cv::patchNaNs(finite, 0.0);
    double lo = 0, hi = 0;
    cv::minMaxLoc(finite, &lo, &hi);
    finite.convertTo(out, CV_8U, hi > 0 ? 255.0 / hi : 1.0);
  }
  std::filesystem::create_directories(o.debug_dir);
  cv::imwrite((std::filesystem::path(o.debug_dir) / (id + "_" + what + ".png")).string(), out);
}

struct Failure {
  Status status;
  std::string reason;
};

// One level set run in one image: the contour, shrunk from the dilated initial region.
// `target_px` and `radius_px` (> 0): the level set's domain is also limited to a disc of that
// radius around the region's point nearest the target (the bit's end), where "inside" is the bit
// and "outside" its local background; the rest of the region is kept as the depth found it.
cv::Mat1b Refine(const cv::Mat1b& grey, const cv::Mat1b& region, const DetectorOptions& o,
                 const Eigen::Vector2d& target_px, double radius_px) {
  if (!o.levelset) return region.clone();
  const cv::Mat1b initial = Dilate(region, o.expand_px);
  if (cv::countNonZero(initial) == static_cast<int>(initial.total())) return region.clone();
  levelset::ChanVeseOptions lo;
  lo.mu = o.mu;
  lo.lambda_inside = o.lambda_inside;
  lo.lambda_outside = o.lambda_outside;
  lo.max_iterations = o.levelset_max_iterations;
  lo.shrink_only = true;
  if (o.levelset_ring_px > 0) lo.domain = Dilate(initial, o.levelset_ring_px);
  cv::Mat1b disc;
  if (radius_px > 0) {
    const cv::Point end = NearestPixel(BoundaryPixels(region), target_px);
    disc = cv::Mat1b(region.size(), uchar(0));
    cv::circle(disc, end, static_cast<int>(std::lround(radius_px)), 255, cv::FILLED);
    if (lo.domain.empty()) lo.domain = cv::Mat1b(region.size(), uchar(255));
    lo.domain = lo.domain & disc;
    // Outside the disc the region stays as it is.
    cv::Mat1b keep = region & ~disc;
    lo.keep_inside = keep;
  }
  if (o.levelset_core_px > 0) {
    cv::Mat1b core;
    cv::erode(region, core,
              cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                        {2 * o.levelset_core_px + 1, 2 * o.levelset_core_px + 1}));
    lo.keep_inside = lo.keep_inside.empty() ? core : cv::Mat1b(core | lo.keep_inside);
  }
  const levelset::ChanVeseResult r = levelset::ChanVese(grey, initial, lo);
  if (!o.debug_dir.empty()) {
    std::fprintf(stderr,
                 "levelset: %d iterations, converged %d, c_in %.1f c_out %.1f, %d -> %d px\n",
                 r.iterations, r.converged ? 1 : 0, r.c_inside, r.c_outside,
                 cv::countNonZero(initial), cv::countNonZero(r.inside));
  }
  cv::Mat1b inside = r.inside;
  if (!disc.empty()) inside = (inside & disc) | (region & ~disc);
  return BestOverlap(inside, region);
}

void DrawOverlay(const cv::Mat& left, const cv::Rect& roi, const cv::Mat1b& contour_mask,
                 const Detection& d, const Eigen::Vector2d& tip, const Eigen::Vector2d& second,
                 const fs::path& path) {
  cv::Mat canvas = left.channels() == 1 ? cv::Mat() : left.clone();
  if (left.channels() == 1) cv::cvtColor(left, canvas, cv::COLOR_GRAY2BGR);
  if (!contour_mask.empty()) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(contour_mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE,
                     roi.tl());
    cv::drawContours(canvas, contours, -1, cv::Scalar(0, 220, 0), 1, cv::LINE_AA);
  }
  cv::rectangle(canvas, roi, cv::Scalar(160, 160, 160), 1);
  if (d.has_geometry) {
    const Eigen::Vector2d far = tip + (second - tip) * 1.6;
    cv::line(canvas, cv::Point2d(tip.x(), tip.y()), cv::Point2d(far.x(), far.y()),
             cv::Scalar(255, 60, 0), 2, cv::LINE_AA);
    cv::circle(canvas, cv::Point2d(second.x(), second.y()), 3, cv::Scalar(255, 200, 0), 1,
               cv::LINE_AA);
    cv::circle(canvas, cv::Point2d(tip.x(), tip.y()), 4, cv::Scalar(0, 0, 255), cv::FILLED,
               cv::LINE_AA);
  }
  std::string text = d.frame_id + " " + StatusName(d.status);
  if (d.has_geometry) text += "  aspect " + FormatFixed(d.aspect_ratio, 1);
  if (!d.reason.empty()) text += "  " + d.reason;
  cv::putText(canvas, text, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3,
              cv::LINE_AA);
  cv::putText(canvas, text, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", canvas, bytes);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// Steps 5, 5b and 5d on one image's contour: the second point (widths trimmed to `grey`'s
// edges, step 5e, when given), the axis refitted and walked on in place.
SecondPoint LocateSecondPoint(const cv::Mat1b& contour, const DetectorOptions& o,
                              const cv::Mat1b* grey, TipAndAxis* axis) {
  SecondPoint second = FindSecondPoint(contour, *axis, 6.0, grey);
  if (o.centre_line_axis)
    RefineAxis(contour, o.axis_walk_tolerance_px, o.axis_walk_min_row_angle_deg, axis, &second,
               grey);
  return second;
}

Detection DetectFrame(const dataset::StereoSource& source, const dataset::Frame& frame,
                      const std::vector<dataset::HandShape>& hand_shapes, const DetectorOptions& o,
                      const std::string& overlays_dir) {
  Detection d;
  d.frame_id = frame.id;
  d.grasp = frame.grasp;
  const Clock::time_point start = Clock::now();
  cv::Mat left_colour;
  cv::Rect roi;
  cv::Mat1b contour;
  Eigen::Vector2d tip_rect = Eigen::Vector2d::Zero(), second_rect = Eigen::Vector2d::Zero();
  try {
    const camera::RectifiedStereo& rs = source.rectified();
    const dataset::StereoSource::Pair pair = source.Load(frame);
    const cv::Size size(rs.left.width_px, rs.left.height_px);
    if (pair.left.size() != size || pair.right.size() != size) {
      throw Failure{Status::kFailed, "the images are not the calibration's " +
                                         std::to_string(size.width) + "x" +
                                         std::to_string(size.height)};
    }
    left_colour = pair.left;
    const cv::Mat1b left = Grey(pair.left), right = Grey(pair.right);
    Clock::time_point t = Clock::now();
    d.times.load = Ms(start, t);

    const Eigen::Matrix3d r1 = rs.rectified_left_from_left;
    const Eigen::Vector3d hand = r1 * frame.camera_from_hand.translation;
    if (!(hand.z() > 0.05)) {
      throw Failure{Status::kFailed,
                    "the hand pose is behind the camera (z = " + FormatFixed(hand.z(), 3) + " m)"};
    }
    if (!frame.target_in_camera) {
      throw Failure{Status::kFailed,
                    "no target_in_camera: the tip is the boundary point closest to the target"};
    }
    const Eigen::Vector3d target = r1 * *frame.target_in_camera;
    if (!(target.z() > 0.05)) throw Failure{Status::kFailed, "the target is behind the camera"};
    const double f = rs.focal_px, fb = rs.focal_px * rs.baseline_m;
    const Eigen::Vector2d target_px = rs.left.Project(target);
    const double bit_prior = frame.tool.tip_length_m ? *frame.tool.tip_length_m
                             : o.bit_length_m > 0    ? o.bit_length_m
                                                     : 0.1;
    const double half = std::max(40.0, o.window_bit_lengths * bit_prior * f / target.z());
    roi = Clamp(
        cv::Rect(static_cast<int>(std::floor(target_px.x() - half)),
                 static_cast<int>(std::floor(target_px.y() - half)),
                 static_cast<int>(std::ceil(2 * half)), static_cast<int>(std::ceil(2 * half))),
        size);
    if (roi.width < 16 || roi.height < 16) {
      throw Failure{Status::kNotFound, "the target projects outside the image"};
    }
    // The search: from infinity (disparity 0: the background gets its own small disparities and
    // stands apart from the tool by a depth jump) to the nearer of hand and target less the depth
    // margin (the tool lies between them; one reaching nearer to the camera is not handled).
    const double z_near = std::max(0.1, std::min(hand.z(), target.z()) - o.depth_margin_m);
    const double d_min = rs.disparity_offset_px;
    const double d_max = fb / z_near + rs.disparity_offset_px;
    const cv::Mat1f disparity = ComputeDisparity(left, right, roi, d_min, d_max, o.disparity);
    Clock::time_point t2 = Clock::now();
    d.times.disparity = Ms(t, t2);
    t = t2;

    Debug(o, frame.id, "disparity", disparity);
    // Only depths the tool can have take part: up to depth_margin_m behind the target, and no
    // nearer than the search went. The background, far behind, falls out here; what remains is cut
    // at depth jumps.
    cv::Mat1f gated = disparity.clone();
    {
      const double d_far = fb / (target.z() + o.depth_margin_m) + rs.disparity_offset_px;
      for (float& v : gated)
        if (!(v >= d_far && v <= d_max)) v = std::numeric_limits<float>::quiet_NaN();
    }
    // toolframe's: the robot's own hand is no tool (DropHandPixels; --keep-hand-pixels for off).
    if (o.drop_hand_pixels && !hand_shapes.empty())
      DropHandPixels(rs.Q, r1, roi.tl(), frame.camera_from_hand, hand_shapes, &gated);
    int count = 0;
    const cv::Mat1i labels = SegmentByDepth(gated, o.depth_jump_px, o.depth_gap_px, &count);
    if (!o.debug_dir.empty()) {
      cv::Mat1b scaled(labels.size());
      for (int y = 0; y < labels.rows; ++y)  // distinct hues per label: 37 l mod 256
        for (int x = 0; x < labels.cols; ++x)
          scaled(y, x) = static_cast<uchar>((labels(y, x) * 37) % 256);
      cv::Mat coloured;
      cv::applyColorMap(scaled, coloured, cv::COLORMAP_HSV);
      coloured.setTo(cv::Scalar::all(0), labels == 0);
      Debug(o, frame.id, "labels", coloured);
    }
    const cv::Mat1b region = PickToolRegion(labels, count, gated, roi.tl(), rs.Q, hand, target,
                                            o.hand_reach_m, o.target_radius_m, o.min_region_px);
    t2 = Clock::now();
    d.times.segmentation = Ms(t, t2);
    t = t2;
    if (cv::countNonZero(region) == 0) {
      throw Failure{Status::kNotFound, "no region of continuous depth reaching the hand"};
    }

    const cv::Mat1b grey_roi = left(roi);
    Debug(o, frame.id, "region", region);
    Debug(o, frame.id, "initial", Dilate(region, o.expand_px));
    if (!o.debug_dir.empty()) {
      WriteFileAtomic(fs::path(o.debug_dir) / (frame.id + "_roi.txt"),
                      std::to_string(roi.x) + " " + std::to_string(roi.y) + " " +
                          std::to_string(roi.width) + " " + std::to_string(roi.height) + "\n");
    }
    Debug(o, frame.id, "grey", grey_roi);
    const double bit_px = bit_prior * f / target.z();
    contour = Refine(grey_roi, region, o, target_px - Eigen::Vector2d(roi.x, roi.y),
                     o.levelset_disc_bit_lengths * bit_px);
    t2 = Clock::now();
    d.times.levelset = Ms(t, t2);
    t = t2;

    // Step 3b: the bit followed in both images beyond the region's end (SGBM loses thin bits).
    cv::Mat1f depth_map = disparity;
    if (o.extend_bit) {
      BitExtensionOptions eo = o.extension;
      eo.max_length_px = std::min(eo.max_length_px, 1.6 * bit_px + 10.0);
      const std::optional<BitExtension> extension = ExtendAlongBit(
          left, right, roi.tl(), contour, disparity, target_px - Eigen::Vector2d(roi.x, roi.y), eo);
      if (extension && !o.debug_dir.empty()) {
        std::fprintf(stderr,
                     "%s extension: (%.1f %.1f) -> (%.1f %.1f), %.1f px, %zu steps on, disparity "
                     "%.2f -> %.2f\n",
                     frame.id.c_str(), extension->start_px.x() + roi.x,
                     extension->start_px.y() + roi.y, extension->end_px.x() + roi.x,
                     extension->end_px.y() + roi.y, extension->length_px, extension->samples.size(),
                     extension->samples.empty() ? 0.0 : extension->samples.front().z(),
                     extension->samples.empty() ? 0.0 : extension->samples.back().z());
      }
      if (extension) {
        depth_map = disparity.clone();
        DrawExtension(*extension, 2 + std::max(0, o.contour_close_px), &contour, &depth_map);
      }
      d.times.extension = Ms(t, Clock::now());
      t = Clock::now();
    }
    if (o.contour_close_px > 0) {
      cv::morphologyEx(contour, contour, cv::MORPH_CLOSE,
                       cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * o.contour_close_px + 1,
                                                                     2 * o.contour_close_px + 1}));
    }
    Debug(o, frame.id, "contour", contour);

    const Eigen::Vector2d roi_origin(roi.x, roi.y);
    std::optional<TipAndAxis> axis = FindTipAndAxis(contour, target_px - roi_origin);
    if (!axis) throw Failure{Status::kNotFound, "no line from the tip inside the contour"};
    const cv::Mat1b left_window = left(roi);
    const cv::Mat1b* trim_grey = o.image_trimmed_width ? &left_window : nullptr;
    SecondPoint second = FindSecondPoint(contour, *axis, 6.0, trim_grey);
    // With the trimmed widths the frame's decision (the aspect ratio, the ROC) stays the depth
    // region's own, as the paper's: trimmed, a chuck or a handle looks elongated too.
    double region_ratio = -1.0;
    if (trim_grey) {
      TipAndAxis a = *axis;
      region_ratio = LocateSecondPoint(contour, o, nullptr, &a).aspect_ratio;
    }
    if (!o.debug_dir.empty())
      std::fprintf(stderr, "%s axis: %.1f px inside, second point %.1f px, ratio %.2f\n",
                   frame.id.c_str(), axis->length_px, second.distance_px, second.aspect_ratio);
    const double bit_length = frame.tool.tip_length_m ? *frame.tool.tip_length_m : o.bit_length_m;
    // The 3D distance from the tip to the axis point `distance_px` along it, through the
    // disparity along the bit (as step 6 computes it; < 0 without one), and the paper's check i.
    auto length_at = [&](double distance_px) {
      const std::optional<Eigen::Vector2d> l =
          DisparityAlongAxis(depth_map, contour, *axis, distance_px);
      if (!l) return -1.0;
      const Eigen::Vector2d a = axis->tip_px + roi_origin,
                            b = axis->tip_px + axis->direction * distance_px + roi_origin;
      const Eigen::Vector3d pa = rs.PointFromDisparity(a.x(), a.y(), (*l)(0));
      const Eigen::Vector3d pb =
          rs.PointFromDisparity(b.x(), b.y(), (*l)(0) + (*l)(1) * distance_px);
      return pa.allFinite() && pb.allFinite() ? (pa - pb).norm() : -1.0;
    };
    auto plausible = [&](double length) {
      return length >= o.min_length_fraction * bit_length &&
             length <= o.max_length_fraction * bit_length;
    };
    // toolframe's: of the ratio's local maxima, the largest whose 3D distance from the tip is a
    // plausible bit length (the paper's check i), when the largest overall is not.
    if (o.second_point_by_length && bit_length > 0 && !plausible(length_at(second.distance_px))) {
      const std::vector<SecondPoint> candidates = SecondPointCandidates(contour, *axis);
      for (std::size_t i = 1; i < candidates.size() && i < 8; ++i) {
        if (candidates[i].aspect_ratio < o.aspect_threshold) break;
        if (plausible(length_at(candidates[i].distance_px))) {
          second = candidates[i];
          break;
        }
      }
    }
    if (o.centre_line_axis) {
      // Step 5b, and 5d (toolframe's): the axis refitted through the centre line, walked on
      // along the contour and the second point sought again (RefineAxis).
      RefineAxis(contour, o.axis_walk_tolerance_px, o.axis_walk_min_row_angle_deg, &*axis, &second,
                 trim_grey);
    }
    // Step 5c, a second opinion where the depth region's location fails check i: the rectangle
    // of the grey image's cross-sections (the depth region fattens a thin bit near the chuck, or
    // runs on along the body). Taken when the image shows the more elongated bit (its ratio at
    // least the threshold and the depth region's) and its location passes check i; the decision
    // (the aspect ratio) stays the depth region's.
    if (o.second_point_from_image && bit_length > 0 && !plausible(length_at(second.distance_px))) {
      const std::optional<SecondPoint> image =
          BitEndFromImage(left(roi), *axis, 1.6 * bit_px + 10.0, o.bit_end);
      if (!o.debug_dir.empty() && image)
        std::fprintf(stderr,
                     "%s second point: %.1f px ratio %.2f (depth), %.1f px ratio %.2f (image)\n",
                     frame.id.c_str(), second.distance_px, second.aspect_ratio, image->distance_px,
                     image->aspect_ratio);
      if (image && image->aspect_ratio >= std::max(o.aspect_threshold, second.aspect_ratio) &&
          plausible(length_at(image->distance_px))) {
        second.distance_px = image->distance_px;
        second.px = axis->tip_px + axis->direction * second.distance_px;
      }
    }
    d.has_geometry = true;
    d.aspect_ratio = region_ratio >= 0.0 ? region_ratio : second.aspect_ratio;
    tip_rect = axis->tip_px + roi_origin;
    second_rect = second.px + roi_origin;

    // The right image: the region carried over by its disparities, dilated, shrunk again.
    const int shift_lo = static_cast<int>(std::floor(d_min)),
              shift_hi = static_cast<int>(std::ceil(d_max));
    const cv::Rect right_roi =
        Clamp(cv::Rect(roi.x - shift_hi, roi.y, roi.width + shift_hi - shift_lo, roi.height), size);
    std::optional<TipAndAxis> right_axis;
    if (right_roi.width >= 16) {
      cv::Mat1b carried(right_roi.size(), uchar(0));
      std::vector<float> values;
      for (int y = 0; y < contour.rows; ++y)
        for (int x = 0; x < contour.cols; ++x)
          if (contour(y, x) && !std::isnan(depth_map(y, x))) values.push_back(depth_map(y, x));
      if (!values.empty()) {
        std::nth_element(values.begin(),
                         values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2),
                         values.end());
        const float median = values[values.size() / 2];
        for (int y = 0; y < contour.rows; ++y) {
          for (int x = 0; x < contour.cols; ++x) {
            if (!contour(y, x)) continue;
            // A pixel without a disparity of its own (a hole, or added by the closing) takes the
            // nearest one's along the row, else the region's median.
            float dd = depth_map(y, x);
            for (int k = 1; std::isnan(dd) && k <= 6; ++k) {
              if (x - k >= 0 && contour(y, x - k) && !std::isnan(depth_map(y, x - k)))
                dd = depth_map(y, x - k);
              else if (x + k < contour.cols && contour(y, x + k) &&
                       !std::isnan(depth_map(y, x + k)))
                dd = depth_map(y, x + k);
            }
            if (std::isnan(dd)) dd = median;
            // u_right = u_left - d (a measured disparity already includes the rectified
            // cameras' principal-point offset).
            const int xr =
                static_cast<int>(std::lround(static_cast<double>(roi.x + x) - dd)) - right_roi.x;
            if (xr >= 0 && xr < carried.cols) carried(y, xr) = 255;
          }
        }
        cv::morphologyEx(carried, carried, cv::MORPH_CLOSE,
                         cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
        // Pixels carried by a stray disparity land apart from the tool: the largest component.
        carried = LargestComponent(carried);
        Debug(o, frame.id, "right_carried", carried);
        if (cv::countNonZero(carried) > 0) {
          const Eigen::Vector2d right_origin(right_roi.x, right_roi.y);
          const Eigen::Vector2d target_right_px =
              rs.right.Project(target - Eigen::Vector3d(rs.baseline_m, 0, 0)) - right_origin;
          const cv::Mat1b right_contour = Refine(right(right_roi), carried, o, target_right_px,
                                                 o.levelset_disc_bit_lengths * bit_px);
          right_axis = FindTipAndAxis(right_contour, target_right_px);
          // The same refinement as the left's, so that the two tips and axes compare.
          if (right_axis && o.centre_line_axis && o.refine_right_axis) {
            const cv::Mat1b right_window = right(right_roi);
            LocateSecondPoint(right_contour, o, o.image_trimmed_width ? &right_window : nullptr,
                              &*right_axis);
          }
          if (right_axis) right_axis->tip_px += Eigen::Vector2d(right_roi.x, right_roi.y);
        }
      }
    }
    t2 = Clock::now();
    d.times.right = Ms(t, t2);
    t = t2;

    // 3D in the rectified left frame.
    Eigen::Vector3d p_tip, p_second;
    bool have = false;
    const std::optional<Eigen::Vector2d> line =
        DisparityAlongAxis(depth_map, contour, *axis, second.distance_px);
    if (o.depth_from == "both-images" && right_axis) {
      const double d_tip = tip_rect.x() - right_axis->tip_px.x();
      p_tip = rs.PointFromDisparity(tip_rect.x(), tip_rect.y(), d_tip);
      // The second point: the right axis line at the second point's row, unless the axis is
      // nearly along the rows (then the disparity along the bit).
      if (std::abs(right_axis->direction.y()) > 0.25) {
        const double s = (second_rect.y() - right_axis->tip_px.y()) / right_axis->direction.y();
        const double u_right = right_axis->tip_px.x() + s * right_axis->direction.x();
        p_second =
            rs.PointFromDisparity(second_rect.x(), second_rect.y(), second_rect.x() - u_right);
        have = p_tip.allFinite() && p_second.allFinite();
      } else if (line) {
        p_second = rs.PointFromDisparity(second_rect.x(), second_rect.y(),
                                         (*line)(0) + (*line)(1) * second.distance_px);
        have = p_tip.allFinite() && p_second.allFinite();
      }
    }
    if (!have && line) {
      p_tip = rs.PointFromDisparity(tip_rect.x(), tip_rect.y(), (*line)(0));
      p_second = rs.PointFromDisparity(second_rect.x(), second_rect.y(),
                                       (*line)(0) + (*line)(1) * second.distance_px);
      have = p_tip.allFinite() && p_second.allFinite();
    }
    if (!have) throw Failure{Status::kRejected, "no depth along the bit"};
    d.has_3d = true;
    d.measured_length_m = (p_tip - p_second).norm();
    // The disparity along the bit is its near surface's, not its axis's: the reported points are
    // moved away along their rays by `surface_to_axis_radii` x the dataset's bit radius. The
    // checks below compare matched depths and pixels, so they keep the surface points.
    const double diameter = frame.tool.tip_diameter_m.value_or(0.0);  // 0: not given
    Eigen::Vector3d tip_axis = p_tip, second_axis = p_second;
    if (o.surface_to_axis_radii > 0 && diameter > 0) {
      const double offset = o.surface_to_axis_radii * 0.5 * diameter;
      tip_axis *= (p_tip.z() + offset) / p_tip.z();
      second_axis *= (p_second.z() + offset) / p_second.z();
    }
    const Eigen::Vector3d axis_rect = (tip_axis - second_axis).normalized();
    d.tip_in_camera = r1.transpose() * tip_axis;
    d.axis_in_camera = r1.transpose() * axis_rect;

    // toolframe's: a bit whose visible part ends at the robot's own hand is checked against a
    // lower bound of its own (BitEndsAtHand; the rays through the pixel 4 px beyond the second
    // point and through the tip, in the raw camera frame).
    if (o.min_length_fraction_at_hand > 0 && !hand_shapes.empty() && line) {
      const Eigen::Vector2d beyond =
          axis->tip_px + axis->direction * (second.distance_px + 4.0) + roi_origin;
      const Eigen::Vector3d ray = rs.PointFromDisparity(
          beyond.x(), beyond.y(), (*line)(0) + (*line)(1) * second.distance_px);
      const double row_angle_deg =
          std::atan2(std::abs(axis->direction.y()), std::abs(axis->direction.x())) * 180.0 / M_PI;
      d.bit_ends_at_hand = ray.allFinite() && ray.z() > 0 &&
                           BitEndsAtHand(frame.camera_from_hand, hand_shapes, r1.transpose() * ray,
                                         p_second.norm(), r1.transpose() * p_tip, row_angle_deg);
    }
    // Sanity checks (sec. 4.1).
    d.checks_passed = true;
    const double min_fraction = d.bit_ends_at_hand
                                    ? std::min(o.min_length_fraction, o.min_length_fraction_at_hand)
                                    : o.min_length_fraction;
    if (bit_length > 0 && !(d.measured_length_m >= min_fraction * bit_length &&
                            d.measured_length_m <= o.max_length_fraction * bit_length)) {
      d.checks_passed = false;
      d.check_reason = "the two points are " + FormatFixed(d.measured_length_m * 1000, 1) +
                       " mm apart, not within " + FormatFixed(min_fraction, 2) + ".." +
                       FormatFixed(o.max_length_fraction, 2) + " of the " +
                       FormatFixed(bit_length * 1000, 1) + " mm bit" +
                       (d.bit_ends_at_hand ? " (its visible part ends at the hand)" : "");
    }
    // (iv, toolframe's) The bit is thin: the rectangle's width at the tip's depth at most
    // max_width_diameters times the dataset's tip_diameter_m (a drill without a bit has a chuck
    // several times as wide; the matched mask fattens a bit by a few millimetres).
    if (d.checks_passed && o.max_width_diameters > 0 && diameter > 0) {
      const double width_m = second.width_px * p_tip.z() / f;
      if (width_m > o.max_width_diameters * diameter) {
        d.checks_passed = false;
        d.check_reason = "the bit is " + FormatFixed(width_m * 1000, 1) + " mm wide, over " +
                         FormatFixed(o.max_width_diameters, 1) + " times its " +
                         FormatFixed(diameter * 1000, 1) + " mm diameter";
      }
    }
    // (iii, toolframe's) The tip must not be an occlusion boundary: just beyond it along the
    // axis nothing may be nearer to the camera by more than occlusion_margin_m (a plate, the
    // target or the hand hiding the real tip would make the visible end look like one).
    if (d.checks_passed && o.occlusion_margin_m > 0) {
      double nearest = p_tip.z();
      const Eigen::Vector2d tip_roi = tip_rect - roi_origin;
      const Eigen::Vector2d n(-axis->direction.y(), axis->direction.x());
      for (int step = 2; step <= 8; ++step) {
        for (int k = -2; k <= 2; ++k) {
          const Eigen::Vector2d q = tip_roi - axis->direction * step + n * k;
          const int x = static_cast<int>(std::lround(q.x())),
                    y = static_cast<int>(std::lround(q.y()));
          if (x < 0 || y < 0 || x >= depth_map.cols || y >= depth_map.rows) continue;
          const float dd = depth_map(y, x);
          if (std::isnan(dd)) continue;
          const double z = fb / (dd - rs.disparity_offset_px);
          if (z > 0) nearest = std::min(nearest, z);
        }
      }
      if (p_tip.z() - nearest > o.occlusion_margin_m) {
        d.checks_passed = false;
        d.check_reason = "the tip ends at something " +
                         FormatFixed((p_tip.z() - nearest) * 1000, 0) +
                         " mm nearer to the camera: occluded";
      }
    }
    // (v, toolframe's) A tip on the image's edge is where the image ends, not the bit: the
    // bit may go on out of view (in either image).
    if (d.checks_passed && o.border_margin_px > 0) {
      auto margin = [&](const Eigen::Vector2d& p) {
        return std::min(std::min(p.x(), size.width - 1.0 - p.x()),
                        std::min(p.y(), size.height - 1.0 - p.y()));
      };
      double edge = margin(tip_rect);
      if (right_axis) edge = std::min(edge, margin(right_axis->tip_px));
      if (edge < o.border_margin_px) {
        d.checks_passed = false;
        d.check_reason = "the tip is " + FormatFixed(std::max(0.0, edge), 1) +
                         " px from the image's edge: the bit may go on out of view";
      }
    }
    if (d.checks_passed && !right_axis) {
      d.checks_passed = false;
      d.check_reason = "the bit was not found in the right image";
    }
    if (right_axis) {
      d.has_right = true;
      const Eigen::Vector2d tip_r = rs.right.Project(p_tip - Eigen::Vector3d(rs.baseline_m, 0, 0));
      const Eigen::Vector2d second_r =
          rs.right.Project(p_second - Eigen::Vector3d(rs.baseline_m, 0, 0));
      d.tip_px_right = rs.RawRightPoint(right_axis->tip_px).value_or(right_axis->tip_px);
      d.second_px_right = rs.RawRightPoint(second_r).value_or(second_r);
      if (d.checks_passed) {
        const double off = (tip_r - right_axis->tip_px).norm();
        const Eigen::Vector2d dir = (second_r - tip_r).normalized();
        const double angle =
            std::acos(std::clamp(dir.dot(right_axis->direction), -1.0, 1.0)) * 180.0 / M_PI;
        if (off > o.reprojection_tolerance_px) {
          d.checks_passed = false;
          d.check_reason = "the tip reprojects " + FormatFixed(off, 1) +
                           " px from the tip found in the right image";
        } else if (angle > o.axis_tolerance_deg) {
          d.checks_passed = false;
          d.check_reason = "the axis reprojects " + FormatFixed(angle, 1) +
                           " deg off the axis found in the right image";
        }
      }
    }
    // hand_from_tip: z out of the tip; x the hand's x made orthogonal to it (the roll about a
    // bit is not observable; docs/stereo-tip.md).
    const Eigen::Matrix3d hand_r = frame.camera_from_hand.RotationMatrix();
    const Eigen::Vector3d z = d.axis_in_camera;
    Eigen::Vector3d x = hand_r.col(0) - hand_r.col(0).dot(z) * z;
    if (x.norm() < 0.2) x = hand_r.col(1) - hand_r.col(1).dot(z) * z;
    x.normalize();
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    d.hand_from_tip = frame.camera_from_hand.Inverse() * Rigid3(r, d.tip_in_camera);
    d.times.geometry = Ms(t, Clock::now());

    if (d.aspect_ratio < o.aspect_threshold) {
      d.status = Status::kNotFound;
      d.reason = "aspect ratio " + FormatFixed(d.aspect_ratio, 2) + " below the threshold " +
                 FormatFixed(o.aspect_threshold, 2);
    } else if (!d.checks_passed) {
      d.status = Status::kRejected;
      d.reason = d.check_reason;
    } else {
      d.status = Status::kFound;
    }
  } catch (const Failure& failure) {
    d.status = failure.status;
    d.reason = failure.reason;
  } catch (const InputError& e) {
    d.status = Status::kFailed;
    d.reason = e.what();
  } catch (const cv::Exception& e) {
    d.status = Status::kFailed;
    d.reason = std::string("OpenCV: ") + e.what();
  } catch (const std::exception& e) {
    d.status = Status::kFailed;
    d.reason = e.what();
  }
  const camera::RectifiedStereo& rs = source.rectified();
  if (d.has_geometry) {
    d.tip_px_left = rs.RawLeftPoint(tip_rect).value_or(tip_rect);
    d.second_px_left = rs.RawLeftPoint(second_rect).value_or(second_rect);
  }
  d.times.total = Ms(start, Clock::now());
  if (!overlays_dir.empty() && !left_colour.empty()) {
    DrawOverlay(left_colour, roi, contour, d, tip_rect, second_rect,
                fs::path(overlays_dir) / (frame.id + ".png"));
  }
  return d;
}

}  // namespace

const char* StatusName(Status status) {
  switch (status) {
    case Status::kFound:
      return "found";
    case Status::kNotFound:
      return "not found";
    case Status::kRejected:
      return "rejected";
    case Status::kFailed:
      return "failed";
  }
  return "failed";
}

std::string DetectorOptions::Problem() const {
  if (disparity.block_size < 3 || disparity.block_size > 11 || disparity.block_size % 2 == 0)
    return "--sgbm-block-size: an odd number in 3..11";
  if (disparity.downsample != 1 && disparity.downsample != 2) return "--sgbm-downsample: 1 or 2";
  if (!(disparity.p1_per_channel_px > 0 &&
        disparity.p2_per_channel_px > disparity.p1_per_channel_px))
    return "--sgbm-p2: must be greater than --sgbm-p1 (> 0)";
  if (!(window_bit_lengths > 0.5 && window_bit_lengths < 20))
    return "--window-bit-lengths: in (0.5, 20)";
  if (!(hand_reach_m > 0)) return "--hand-reach-m: must be > 0";
  if (!(surface_to_axis_radii >= 0 && surface_to_axis_radii <= 2))
    return "--surface-to-axis-radii: in 0..2";
  if (!(depth_margin_m > 0 && depth_margin_m < 2)) return "--depth-margin-m: in (0, 2)";
  if (!(depth_jump_px > 0)) return "--depth-jump-px: must be > 0";
  if (expand_px < 0 || expand_px > 50) return "--expand-px: in 0..50";
  if (!(aspect_threshold > 0)) return "--aspect-threshold: must be > 0";
  if (!(min_length_fraction > 0 && min_length_fraction < 1))
    return "--min-length-fraction: in (0, 1)";
  if (!(max_length_fraction > 1 && max_length_fraction < 10))
    return "--max-length-fraction: in (1, 10)";
  if (depth_from != "disparity" && depth_from != "both-images")
    return "--depth-from: disparity or both-images";
  if (threads < 1 || threads > 256) return "--threads: in 1..256";
  if (levelset_max_iterations < 1) return "--levelset-max-iterations: must be >= 1";
  if (!(min_length_fraction_at_hand < 1))
    return "--min-length-fraction-at-hand: must be below 1 (<= 0: off)";
  return "";
}

std::vector<Detection> DetectAll(const dataset::Dataset& dataset, const DetectorOptions& options,
                                 const std::string& overlays_dir) {
  std::map<std::string, dataset::StereoSource> sources;
  std::vector<const dataset::Frame*> frames;
  for (const dataset::Frame& frame : dataset.frames()) {
    if (dataset.manifest().SensorOf(frame).type != dataset::SensorType::kStereo) continue;
    if (!sources.count(frame.sensor))
      sources.emplace(frame.sensor, dataset::StereoSource(dataset, frame.sensor));
    frames.push_back(&frame);
  }
  if (!overlays_dir.empty()) fs::create_directories(overlays_dir);
  std::vector<Detection> out(frames.size());
  // threads: at least 1 (0 means 1 here, as before; the option's documented default is 1).
  ParallelFor(frames.size(), std::max(1, options.threads), [&](std::size_t i) {
    out[i] = DetectFrame(sources.at(frames[i]->sensor), *frames[i], dataset.manifest().hand_shapes,
                         options, overlays_dir);
  });
  return out;
}

}  // namespace toolframe::stereo_tip
