#include "toolframe/articulation/flap.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <unordered_map>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/parallel.h"

namespace toolframe::articulation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double Ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// The value of x + m pi (m integer) nearest to `near`.
double NearestModPi(double x, double near) { return x + kPi * std::round((near - x) / kPi); }

void WriteOverlay(const std::filesystem::path& path, const dataset::OrganizedCloud& cloud,
                  const std::vector<std::uint8_t>& mask,
                  const std::vector<std::vector<int>>& parts) {
  if (!cloud.organized()) return;
  cv::Mat image(cloud.height, cloud.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int i = 0; i < cloud.width * cloud.height; ++i) {
    const Eigen::Vector3f& p = cloud.points_in_camera[static_cast<std::size_t>(i)];
    if (!std::isfinite(p.z())) continue;
    const auto g = static_cast<std::uint8_t>(std::clamp(255.0 - 160.0 * p.z(), 30.0, 200.0));
    cv::Vec3b c(g, g, g);
    if (!cloud.rgb.empty()) {
      const auto& rgb = cloud.rgb[static_cast<std::size_t>(i)];
      c = cv::Vec3b(static_cast<std::uint8_t>(rgb[2] / 2), static_cast<std::uint8_t>(rgb[1] / 2),
                    static_cast<std::uint8_t>(rgb[0] / 2));
    }
    if (mask[static_cast<std::size_t>(i)]) c = cv::Vec3b(255, 255, 255);  // tool, no part
    image.at<cv::Vec3b>(i / cloud.width, i % cloud.width) = c;
  }
  const cv::Vec3b colours[] = {
      {200, 90, 30}, {30, 210, 240}, {60, 200, 60}, {200, 60, 200}, {40, 40, 230}};
  for (std::size_t k = 0; k < parts.size(); ++k) {
    for (int i : parts[k]) image.at<cv::Vec3b>(i / cloud.width, i % cloud.width) = colours[k % 5];
  }
  std::vector<std::uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// Velocity of the last `window` positions by a least-squares line in time.
std::optional<Eigen::Vector3d> Velocity(
    const std::vector<std::pair<double, Eigen::Vector3d>>& history, int window) {
  const int n = std::min<int>(window, static_cast<int>(history.size()));
  if (n < 2) return std::nullopt;
  double tm = 0;
  Eigen::Vector3d pm = Eigen::Vector3d::Zero();
  for (int i = static_cast<int>(history.size()) - n; i < static_cast<int>(history.size()); ++i) {
    tm += history[static_cast<std::size_t>(i)].first;
    pm += history[static_cast<std::size_t>(i)].second;
  }
  tm /= n, pm /= n;
  double stt = 0;
  Eigen::Vector3d stp = Eigen::Vector3d::Zero();
  for (int i = static_cast<int>(history.size()) - n; i < static_cast<int>(history.size()); ++i) {
    const double dt = history[static_cast<std::size_t>(i)].first - tm;
    stt += dt * dt;
    stp += dt * (history[static_cast<std::size_t>(i)].second - pm);
  }
  if (stt <= 0) return std::nullopt;
  return Eigen::Vector3d(stp / stt);
}

// The unit direction from the axis toward `point`, perpendicular to the axis; nullopt on it.
std::optional<Eigen::Vector3d> Outward(const Eigen::Vector3d& point, const HingeAxis& axis) {
  Eigen::Vector3d d = point - axis.point;
  d -= axis.direction * axis.direction.dot(d);
  if (d.norm() <= 1e-6) return std::nullopt;
  return Eigen::Vector3d(d.normalized());
}

// The points (camera frame) lying more than `margin` beyond the hinge in the direction `outward`
// (hand frame, perpendicular to k), within 1.2 cm + 0.3 x their distance of that ray.
std::vector<Eigen::Vector3f> BeyondHinge(const std::vector<Eigen::Vector3f>& points,
                                         const Rigid3& hand_from_camera, const Eigen::Vector3d& k,
                                         const Eigen::Vector3d& axis_point,
                                         const Eigen::Vector3d& outward, double margin) {
  std::vector<Eigen::Vector3f> out;
  for (const Eigen::Vector3f& pc : points) {
    const Eigen::Vector3d p = hand_from_camera * pc.cast<double>();
    Eigen::Vector3d d = p - axis_point;
    d -= k * k.dot(d);
    // Within a wedge about `outward` (the part's direction from the hinge), not just the half
    // space: past 90 degrees the handle's far end lies in the flap's half space too.
    const double along = d.dot(outward);
    const double across = (d - along * outward).norm();
    if (along > margin && across < 0.012 + 0.3 * along) out.push_back(pc);
  }
  return out;
}

// The largest 4-connected region of `points` on the cloud's grid (depth steps below max_jump_m).
std::vector<int> LargestRegion(const dataset::OrganizedCloud& cloud, const std::vector<int>& points,
                               double max_jump_m) {
  std::unordered_map<int, int> label;  // cloud index -> region (-1: not yet)
  label.reserve(points.size() * 2);
  for (int i : points) label[i] = -1;
  std::vector<int> best, current, stack;
  for (int start : points) {
    if (label[start] >= 0) continue;
    current.clear();
    stack.push_back(start);
    label[start] = 1;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      current.push_back(i);
      const int x = i % cloud.width, y = i / cloud.width;
      const float z = cloud.points_in_camera[static_cast<std::size_t>(i)].z();
      const int nx[4] = {x + 1, x - 1, x, x}, ny[4] = {y, y, y + 1, y - 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= cloud.width || ny[k] >= cloud.height) continue;
        const int j = ny[k] * cloud.width + nx[k];
        const auto it = label.find(j);
        if (it == label.end() || it->second >= 0) continue;
        if (std::abs(cloud.points_in_camera[static_cast<std::size_t>(j)].z() - z) > max_jump_m)
          continue;
        it->second = 1;
        stack.push_back(j);
      }
    }
    if (current.size() > best.size()) best.swap(current);
  }
  std::sort(best.begin(), best.end());
  return best;
}

}  // namespace

std::string FlapOptions::Problem() const {
  if (!(crop.roi.min_m.array() < crop.roi.max_m.array()).all())
    return "--roi-min/--roi-max: min must be below max";
  for (const HandBox& b : crop.self_boxes) {
    if (!(b.min_m.array() <= b.max_m.array()).all()) return "--self-box: min must not exceed max";
  }
  if (!(crop.self_padding_m >= 0) || !(crop.finger_radius_m >= 0))
    return "--self-padding-m/--finger-radius-m: must be >= 0";
  if (!(crop.max_depth_jump_m > 0)) return "--max-depth-jump-m: must be > 0";
  if (!(normals.smoothing_px >= 1 && normals.smoothing_px <= 100))
    return "--normal-smoothing-px: must be in [1, 100]";
  if (!(normals.max_depth_change_factor > 0)) return "--max-depth-change-factor: must be > 0";
  if (!(normals.kdtree_radius_m > 0)) return "--kdtree-radius-m: must be > 0";
  if (clusters.min_points < 3) return "--min-part-points: must be >= 3";
  if (clusters.max_parts < 1 || clusters.max_parts > 5) return "--max-parts: must be in 1..5";
  if (bins < 3 || bins > 101) return "--bins: must be in 3..101";
  if (!(clusters.merge_deg >= 0 && clusters.max_point_deg > 0 && clusters.max_point_deg < 90))
    return "--merge-deg >= 0, --max-point-deg in (0, 90)";
  if (!(axis.min_spread_deg > 0)) return "--min-spread-deg: must be > 0";
  if (axis_window < 0) return "--axis-window: must be >= 0";
  if (velocity_window < 2) return "--velocity-window: must be >= 2";
  if (!(filter.fixed_gain >= 0 && filter.fixed_gain <= 1))
    return "--kalman-gain: must be in [0, 1]";
  if (!(filter.process_sigma_rad_per_s > 0) || !(filter.gate_sigma > 0))
    return "--process-sigma-deg-per-s, --gate-sigma: must be > 0";
  if (!(min_turn_deg > 0)) return "--min-turn-deg: must be > 0";
  if (!(contact_patch_m >= 0)) return "--contact-patch-m: must be >= 0";
  if (!(patch_max_view_deg > 0 && patch_max_view_deg <= 90))
    return "--patch-max-view-deg: must be in (0, 90]";
  if (!(patch_min_deg >= 0) || !(patch_face_deg >= 0))
    return "--patch-min-deg, --patch-face-deg: must be >= 0";
  return "";
}

Perception PerceiveFrame(const dataset::Dataset& dataset, const dataset::Frame& frame,
                         const FlapOptions& options) {
  Perception out;
  const auto t0 = std::chrono::steady_clock::now();
  dataset::OrganizedCloud cloud;
  try {
    cloud = dataset::LoadCloud(dataset, frame);
  } catch (const InputError& e) {
    out.status = FrameStatus::kFailed;
    out.reason = e.what();
    return out;
  }
  const auto t1 = std::chrono::steady_clock::now();
  out.load_ms = Ms(t0, t1);
  const std::string where = dataset.manifest_path().string() + ": frame \"" + frame.id + "\"";
  if (cloud.valid_points() == 0) {
    out.status = FrameStatus::kFailed;
    out.reason = where + ": the cloud has no finite point (all NaN or no depth)";
    return out;
  }
  if (!cloud.organized() && options.normals.method != NormalMethod::kKdTree) {
    out.status = FrameStatus::kFailed;
    out.reason =
        where +
        ": the cloud is unorganized (height 1); the integral-image normals need an organized "
        "cloud (use --normals kdtree for unorganized clouds)";
    return out;
  }
  const std::vector<std::uint8_t> mask =
      ToolMask(cloud, frame.camera_from_hand, frame.contact_in_camera, frame.effector_in_camera,
               options.crop);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] && cloud.points_in_camera[i].allFinite())
      out.tool_xyz.push_back(cloud.points_in_camera[i]);
  }
  const auto t2 = std::chrono::steady_clock::now();
  out.crop_ms = Ms(t1, t2);
  out.tool_points = static_cast<int>(std::count(mask.begin(), mask.end(), std::uint8_t{1}));
  const std::vector<Eigen::Vector3f> normals = EstimateNormals(cloud, mask, options.normals);
  const auto t3 = std::chrono::steady_clock::now();
  out.normals_ms = Ms(t2, t3);
  out.histogram = BuildNormalHistogram(normals, mask, options.bins);
  out.normals = out.histogram.total;
  std::vector<Part> parts = SegmentParts(normals, mask, out.histogram, options.clusters);
  const auto t4 = std::chrono::steady_clock::now();
  out.histogram_ms = Ms(t3, t4);
  for (Part& p : parts) {
    // A part is a normal direction; parallel faces of other objects (clutter) share it. Keep its
    // largest connected region on the pixel grid.
    if (options.largest_region && cloud.organized())
      p.points = LargestRegion(cloud, p.points, options.crop.max_depth_jump_m);
    if (static_cast<int>(p.points.size()) < options.clusters.min_points) continue;
    const std::optional<Plane> plane = FitPlane(cloud, p.points);
    if (!plane) continue;
    out.parts.push_back(*plane);
    out.part_begin.push_back(out.part_xyz.size());
    for (int i : p.points)
      out.part_xyz.push_back(cloud.points_in_camera[static_cast<std::size_t>(i)]);
    out.part_points.push_back(std::move(p.points));
  }
  const auto t5 = std::chrono::steady_clock::now();
  out.planes_ms = Ms(t4, t5);
  if (!options.overlays.empty())
    WriteOverlay(options.overlays / (frame.id + ".png"), cloud, mask, out.part_points);
  // The parts' points stay (part_xyz) for the splits at the hinge in the sequential pass.
  return out;
}

namespace {

// The plane of the tool's points within contact_patch_m of the frame's contact, hand frame; none
// without a contact, with too few points, or with contact_patch_m = 0.
std::optional<Plane> ContactPatch(const Perception& p, const dataset::Frame& f,
                                  const FlapOptions& options) {
  if (!f.contact_in_camera || options.contact_patch_m <= 0) return std::nullopt;
  std::vector<Eigen::Vector3f> patch;
  const Eigen::Vector3f c = f.contact_in_camera->cast<float>();
  const float r2 = static_cast<float>(options.contact_patch_m * options.contact_patch_m);
  for (const Eigen::Vector3f& q : p.tool_xyz) {
    if ((q - c).squaredNorm() < r2) patch.push_back(q);
  }
  if (static_cast<int>(patch.size()) < options.clusters.min_points) return std::nullopt;
  const std::optional<Plane> fp = FitPlane(patch);
  // Not at grazing views: near edge-on the patch mixes the flap's sliver with whatever lies
  // around the contact, and a biased angle accepted there is carried through the hidden phase.
  if (!fp || std::abs(fp->normal.dot(fp->centroid.normalized())) <
                 std::cos(options.patch_max_view_deg * kDeg))
    return std::nullopt;
  return TransformPlane(f.camera_from_hand.Inverse(), *fp);
}

struct GraspState {
  bool have_handle = false;
  Eigen::Vector3d apart_sum = Eigen::Vector3d::Zero();  // handles seen apart from the flap
  int apart_inliers = 0, initial_inliers = 0;
  bool reference_from_patch = false;  // the reference is the flap's face at rest (final)
  Plane reference_plane;              // that patch's plane, hand frame
  Eigen::Vector3d handle_normal = Eigen::Vector3d::Zero();  // hand frame, weighted sum
  std::vector<Plane> handle_planes, flap_planes;            // hand frame
  bool sign_fixed = false;
  Eigen::Vector3d k_ref = Eigen::Vector3d::Zero();
  std::vector<std::pair<double, Eigen::Vector3d>> contacts;  // (time, hand frame)
  double max_turn = 0;
  std::vector<std::size_t> processed;  // record indices of the grasp's frames so far
  double refit_spread_deg = 0;         // the axis's spread at the last refit of the history
};

// The offline pass (FlapOptions::smooth): every frame's flap plane split at the final hinge,
// its angle about the final axis from the handle's normal, the Kalman filter forward with eq. (6)'s
// velocity and the Rauch-Tung-Striebel smoother backward. Writes theta_rad and theta_sigma_rad;
// the causal values stay in theta_causal_rad.
void SmoothAngles(const dataset::Dataset& dataset, const std::vector<Perception>& seen,
                  const std::vector<std::size_t>& order, const HingeAxis& a,
                  const Eigen::Vector3d& nh, const FlapOptions& options,
                  std::vector<FrameRecord>* records) {
  // `nh` is the causal pass's handle reference: the strip of handle between the hand and the hinge
  // is too narrow for a refit behind the final hinge.
  const std::size_t n = order.size();
  std::vector<double> xf(n), pf(n), xp(n), pp(n);
  FlapAngleFilter filter(options.filter);
  std::vector<std::pair<double, Eigen::Vector3d>> contacts;
  std::vector<double> rejected;
  double last_time = 0;
  for (std::size_t i = 0; i < n; ++i) {
    FrameRecord& r = (*records)[order[i]];
    r.theta_causal_rad = r.theta_rad;
    const dataset::Frame& f = dataset.frame(r.frame_index);
    const Rigid3 h_from_c = f.camera_from_hand.Inverse();
    std::optional<Eigen::Vector3d> contact;
    if (f.contact_in_camera) {
      contact = h_from_c * *f.contact_in_camera;
      contacts.emplace_back(r.time_s, *contact);
    }
    std::optional<double> measured;
    double variance = 0;
    // Only where the causal pass saw the flap (the part the finger touches), and only a plane that
    // agrees with that part's within 10 degrees: beyond the hinge in the edge-on phase there can be
    // other surfaces (the finger's side, clutter).
    if (contact && r.flap_visible && r.flap_plane && !seen[order[i]].part_xyz.empty()) {
      if (const std::optional<Eigen::Vector3d> outward = Outward(*contact, a)) {
        const std::vector<Eigen::Vector3f> pts =
            BeyondHinge(seen[order[i]].part_xyz, h_from_c, a.direction, a.point, *outward,
                        options.refine_margin_m);
        if (static_cast<int>(pts.size()) >= options.clusters.min_points) {
          if (const std::optional<Plane> fit = FitPlane(pts)) {
            const Plane ph = TransformPlane(h_from_c, *fit);
            if (LineAngle(ph.normal, h_from_c.rotation * r.flap_plane->normal) <= 10 * kDeg) {
              const double predicted = filter.initialised() ? filter.theta() : 0.0;
              measured = NearestModPi(SignedAngle(nh, ph.normal, a.direction), predicted);
              const double sf = std::max(ph.normal_sigma_rad, 0.25 * kDeg);
              variance = sf * sf + 0.25 * kDeg * 0.25 * kDeg;
            }
          }
        }
      }
    }
    double theta_dot = 0;
    if (contact) {
      if (const std::optional<Eigen::Vector3d> v = Velocity(contacts, options.velocity_window)) {
        theta_dot = AngularVelocity(*contact, *v, a.direction, a.point);
      }
    }
    if (!filter.initialised()) {
      if (measured)
        filter.Initialise(*measured, variance);
      else
        filter.Initialise(0.0, 1.0);  // nothing seen yet: a wide prior
    } else {
      filter.Predict(theta_dot, r.time_s - last_time);
      xp[i] = filter.theta(), pp[i] = filter.variance();
      if (measured) {
        if (filter.Update(*measured, variance)) {
          rejected.clear();
        } else {
          rejected.push_back(*measured);
          if (rejected.size() >= 3) {
            const auto [lo, hi] = std::minmax_element(rejected.end() - 3, rejected.end());
            if (*hi - *lo < 5 * kDeg) {
              filter.Initialise(*measured, variance);
              rejected.clear();
            }
          }
        }
      }
    }
    if (i == 0) xp[i] = filter.theta(), pp[i] = filter.variance();
    xf[i] = filter.theta(), pf[i] = filter.variance();
    last_time = r.time_s;
  }
  // Backward: x_s(i) = x_f(i) + C (x_s(i+1) - x_p(i+1)), C = P_f(i) / P_p(i+1).
  std::vector<double> xs = xf, ps = pf;
  for (std::size_t i = n - 1; i-- > 0;) {
    const double c = pp[i + 1] > 0 ? pf[i] / pp[i + 1] : 0.0;
    xs[i] = xf[i] + c * (xs[i + 1] - xp[i + 1]);
    ps[i] = pf[i] + c * c * (ps[i + 1] - pp[i + 1]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    FrameRecord& r = (*records)[order[i]];
    r.theta_rad = xs[i];
    r.theta_sigma_rad = std::sqrt(std::max(0.0, ps[i]));
    r.smoothed = true;
  }
}

}  // namespace

FlapRun RunFlap(const dataset::Dataset& dataset, const FlapOptions& options) {
  std::vector<std::size_t> rgbd;
  for (const dataset::Frame& f : dataset.frames()) {
    if (dataset.manifest().SensorOf(f).type == dataset::SensorType::kRgbd) rgbd.push_back(f.index);
  }
  if (rgbd.empty())
    throw InputError(dataset.manifest_path().string(), "/frames", "no frame of an rgbd sensor");
  if (!options.overlays.empty()) std::filesystem::create_directories(options.overlays);
  std::vector<Perception> seen(rgbd.size());
  ParallelFor(rgbd.size(), options.threads, [&](std::size_t i) {
    seen[i] = PerceiveFrame(dataset, dataset.frame(rgbd[i]), options);
  });
  FlapRun run;
  run.frames.resize(rgbd.size());
  std::vector<std::string> grasp_order;
  std::map<std::string, std::vector<std::size_t>> by_grasp;  // record indices, time order
  for (std::size_t i = 0; i < rgbd.size(); ++i) {
    const dataset::Frame& f = dataset.frame(rgbd[i]);
    FrameRecord& r = run.frames[i];
    r.frame_id = f.id;
    r.grasp = f.grasp;
    r.frame_index = f.index;
    r.time_s = static_cast<double>(f.timestamp_ns) * 1e-9;
    r.status = seen[i].status;
    r.reason = seen[i].reason;
    r.tool_points = seen[i].tool_points;
    r.parts = static_cast<int>(seen[i].parts.size());
    r.histogram = seen[i].histogram.counts;
    r.histogram_bins = seen[i].histogram.bins;
    r.timings_ms = {seen[i].load_ms + seen[i].crop_ms, seen[i].normals_ms, seen[i].histogram_ms,
                    seen[i].planes_ms, 0};
    if (!by_grasp.count(f.grasp)) grasp_order.push_back(f.grasp);
    by_grasp[f.grasp].push_back(i);
  }
  for (const std::string& grasp : grasp_order) {
    std::vector<std::size_t>& order = by_grasp[grasp];
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return run.frames[a].time_s < run.frames[b].time_s;
    });
    GraspState st;
    FlapAngleFilter filter(options.filter);
    GraspResult g;
    g.grasp = grasp;
    g.frames = static_cast<int>(order.size());
    std::vector<double> rejected;  // measurements gated out since the last accepted one
    double last_time = 0;
    bool any_contact = false;
    std::string first_failure;
    HingeAxis axis;  // the latest causal estimate (hand frame)
    // The axis from the planes so far (a window of them with axis_window), its sign kept.
    auto solve_axis = [&](const Eigen::Vector3d& near, const Eigen::Vector3d& nh) {
      if (st.flap_planes.size() < 2) return;
      std::vector<Plane> fw = st.flap_planes, hw = st.handle_planes;
      // The reference from the flap's face at rest is the arc's one precise end: the strips of
      // handle (narrow, with the hand's and the step's edges) only blur it.
      if (st.reference_from_patch) hw = {st.reference_plane};
      if (options.axis_window > 0) {
        if (static_cast<int>(fw.size()) > options.axis_window)
          fw.erase(fw.begin(), fw.end() - options.axis_window);
        if (static_cast<int>(hw.size()) > options.axis_window)
          hw.erase(hw.begin(), hw.end() - options.axis_window);
      }
      HingeAxis a = HingeFromPlanes(fw, hw, near, options.axis);
      if (!a.valid) return;
      if (!st.sign_fixed) {
        // Right-handed about k, the flap's first turn away from the handle is positive.
        const double raw =
            NearestModPi(SignedAngle(nh, st.flap_planes.back().normal, a.direction), 0.0);
        if (raw < 0) a.direction = -a.direction;
        st.sign_fixed = true;
      } else if (a.direction.dot(st.k_ref) < 0) {
        a.direction = -a.direction;
      }
      st.k_ref = a.direction;
      axis = a;
    };
    // Every processed frame's parts split at the current hinge: the points beyond it (toward that
    // frame's contact) give its flap plane, those behind it its handle plane.
    auto refit_history = [&]() {
      std::vector<Plane> flaps, handles;
      for (std::size_t hi : st.processed) {
        const dataset::Frame& hf = dataset.frame(run.frames[hi].frame_index);
        if (!hf.contact_in_camera || seen[hi].part_xyz.empty()) continue;
        const Rigid3 h_from_c = hf.camera_from_hand.Inverse();
        const std::optional<Eigen::Vector3d> outward =
            Outward(h_from_c * *hf.contact_in_camera, axis);
        if (!outward) continue;
        for (const double side : {1.0, -1.0}) {
          const std::vector<Eigen::Vector3f> pts =
              BeyondHinge(side > 0 ? seen[hi].tool_xyz : seen[hi].part_xyz, h_from_c,
                          axis.direction, axis.point, side * *outward, options.refine_margin_m);
          if (static_cast<int>(pts.size()) < options.clusters.min_points) continue;
          const std::optional<Plane> fit = FitPlane(pts);
          if (!fit) continue;
          const Plane ph = TransformPlane(h_from_c, *fit);
          if (side > 0) {
            flaps.push_back(ph);
          } else if (LineAngle(ph.normal, st.handle_normal) < options.split_deg * kDeg) {
            handles.push_back(ph);
          }
        }
      }
      if (flaps.size() >= 2) {
        st.flap_planes = flaps;
        if (!handles.empty()) st.handle_planes = handles;
      }
    };
    for (std::size_t oi : order) {
      const auto tt0 = std::chrono::steady_clock::now();
      FrameRecord& r = run.frames[oi];
      const dataset::Frame& f = dataset.frame(r.frame_index);
      const Perception& p = seen[oi];
      const Rigid3 hand_from_camera = f.camera_from_hand.Inverse();
      std::optional<Eigen::Vector3d> contact;
      if (f.contact_in_camera) {
        contact = hand_from_camera * *f.contact_in_camera;
        st.contacts.emplace_back(r.time_s, *contact);
        any_contact = true;
      }
      if (r.status == FrameStatus::kFailed) {
        ++g.frames_failed;
        if (first_failure.empty()) first_failure = r.reason;
      }
      // Which part is the handle (its normal is fixed in the hand frame) and which the flap.
      std::optional<Plane> handle, flap;  // hand frame
      bool from_patch = false;  // the flap from the contact's patch, not a part of its own
      std::vector<Plane> parts_h;
      for (const Plane& pl : p.parts) parts_h.push_back(TransformPlane(hand_from_camera, pl));
      // The handle's normal is fixed in the hand frame: once known (below), every part is the
      // handle when within split_deg of it, else the flap: the largest such that the finger
      // touches (a point within flap_contact_m of the contact), when the frame gives the contact.
      auto touched = [&](std::size_t k) {
        if (!f.contact_in_camera) return true;
        const std::size_t b = p.part_begin[k],
                          e = k + 1 < p.part_begin.size() ? p.part_begin[k + 1] : p.part_xyz.size();
        const Eigen::Vector3f c = f.contact_in_camera->cast<float>();
        const float r2 = static_cast<float>(options.flap_contact_m * options.flap_contact_m);
        for (std::size_t i = b; i < e; ++i) {
          if ((p.part_xyz[i] - c).squaredNorm() < r2) return true;
        }
        return false;
      };
      if (!parts_h.empty() && !st.have_handle) {
        // The sweep starts with the flap parallel to the handle (paper 3: one blob), so the first
        // reference is the part the finger touches; without a contact, or when no part is touched,
        // the large part nearest the hand.
        std::optional<std::size_t> hi;
        for (std::size_t k = 0; k < parts_h.size() && f.contact_in_camera; ++k) {
          if (touched(k) && parts_h[k].inliers >= 0.3 * parts_h[0].inliers) {
            hi = k;
            break;
          }
        }
        if (!hi) {
          hi = 0;
          for (std::size_t k = 1; k < parts_h.size(); ++k) {
            const bool large = parts_h[k].inliers >= 0.3 * parts_h[0].inliers;
            if (large && parts_h[k].centroid.norm() < parts_h[*hi].centroid.norm()) hi = k;
          }
        }
        st.handle_normal = parts_h[*hi].normal * parts_h[*hi].inliers;
        st.initial_inliers = parts_h[*hi].inliers;
        st.have_handle = true;
        // Better still, the flap's own face at rest: the patch around the contact holds only the
        // flap (a plane over handle and flap is tilted by the step between their faces, and the
        // strips of handle seen later are narrow), so it stays the reference.
        if (options.patch_reference && contact && touched(*hi)) {
          if (const std::optional<Plane> ph = ContactPatch(p, f, options)) {
            if (LineAngle(ph->normal, parts_h[*hi].normal) < options.split_deg * kDeg) {
              st.handle_normal = ph->normal.dot(parts_h[*hi].normal) < 0 ? -ph->normal : ph->normal;
              st.reference_from_patch = true;
              st.reference_plane = *ph;
            }
          }
        }
      }
      const double split = options.split_deg * kDeg;
      for (std::size_t k = 0; k < parts_h.size(); ++k) {
        const Plane& pl = parts_h[k];
        const bool is_handle = LineAngle(pl.normal, st.handle_normal) < split;
        if (is_handle && !handle) handle = pl;
        if (!is_handle && !flap && touched(k)) flap = pl;
      }
      if (handle && !flap && contact && options.contact_patch_m > 0) {
        // No separate flap part: the normals' split has not emerged (small angles, noisy normals on
        // a narrow flap). The flap is the surface the finger touches: the plane of the tool's
        // points within contact_patch_m of the contact, when it is tilted from the reference.
        if (const std::optional<Plane> ph = ContactPatch(p, f, options)) {
          if (LineAngle(ph->normal, st.handle_normal) > options.patch_min_deg * kDeg) {
            flap = ph;
            from_patch = true;  // `handle` is still the part over both
            // Once the axis is known, the whole face beyond the hinge (every tool point there, as
            // the flap's normals form no part) gives a wider, more precise plane than the patch.
            if (axis.valid && options.refine_flap && options.patch_face_deg > 0) {
              if (const std::optional<Eigen::Vector3d> outward = Outward(*contact, axis)) {
                const std::vector<Eigen::Vector3f> face =
                    BeyondHinge(p.tool_xyz, hand_from_camera, axis.direction, axis.point, *outward,
                                options.refine_margin_m);
                if (static_cast<int>(face.size()) >= options.clusters.min_points) {
                  // Not at grazing views (as the patch): there the face's far points are few and
                  // biased, and a wrong plane with many points misplaces the axis point.
                  const std::optional<Plane> fp = FitPlane(face);
                  if (fp && std::abs(fp->normal.dot(fp->centroid.normalized())) >=
                                std::cos(options.patch_max_view_deg * kDeg)) {
                    const Plane wide = TransformPlane(hand_from_camera, *fp);
                    if (LineAngle(wide.normal, ph->normal) < options.patch_face_deg * kDeg)
                      flap = wide;
                  }
                }
              }
            }
          }
        }
      }
      if (handle && !flap) {
        if (!axis.valid) {
          flap = handle;  // handle and flap still parallel: one plane
        } else {
          // The flap parallel to the handle (or hidden): its points lie beyond the hinge.
          if (const std::optional<Eigen::Vector3d> outward = Outward(
                  st.contacts.empty() ? handle->centroid : st.contacts.back().second, axis)) {
            const std::vector<Eigen::Vector3f> beyond =
                BeyondHinge(p.part_xyz, hand_from_camera, axis.direction, axis.point, *outward,
                            options.beyond_hinge_m);
            if (static_cast<int>(beyond.size()) >= options.clusters.min_points) {
              const std::optional<Plane> fp = FitPlane(beyond);
              // Parallel means parallel: anything else beyond the hinge is not the flap's face.
              if (fp &&
                  LineAngle(hand_from_camera.rotation * fp->normal, st.handle_normal) < split) {
                flap = TransformPlane(hand_from_camera, *fp);
                r.flap_parallel = true;
              }
            }
          }
        }
      }
      if (flap && handle && options.refine_flap && axis.valid && !r.flap_parallel && !from_patch &&
          !st.contacts.empty()) {
        if (const std::optional<Eigen::Vector3d> outward =
                Outward(st.contacts.back().second, axis)) {
          const std::vector<Eigen::Vector3f> beyond =
              BeyondHinge(p.part_xyz, hand_from_camera, axis.direction, axis.point, *outward,
                          options.refine_margin_m);
          if (static_cast<int>(beyond.size()) >= options.clusters.min_points) {
            const std::optional<Plane> fp = FitPlane(beyond);
            if (fp) {
              const Plane refined = TransformPlane(hand_from_camera, *fp);
              // Kept when it is the same surface, only purer: within 15 degrees of the part's.
              if (LineAngle(refined.normal, flap->normal) < 15 * kDeg) flap = refined;
            }
          }
          // The handle's side likewise (kept when it is the handle's orientation).
          const std::vector<Eigen::Vector3f> behind =
              BeyondHinge(p.part_xyz, hand_from_camera, axis.direction, axis.point, -*outward,
                          options.refine_margin_m);
          if (static_cast<int>(behind.size()) >= options.clusters.min_points) {
            const std::optional<Plane> hp = FitPlane(behind);
            if (hp) {
              const Plane refined = TransformPlane(hand_from_camera, *hp);
              if (LineAngle(refined.normal, st.handle_normal) < split) handle = refined;
            }
          }
        }
      }
      // `flap = handle` above (one plane over both): the same plane, so the same centroid.
      const bool combined = flap && handle && flap->centroid == handle->centroid;
      if (handle && flap && !combined && !r.flap_parallel && !from_patch) {
        // Only a handle seen apart from the flap refines the reference. Their weighted mean
        // replaces the first frame's plane (which spans handle and flap and is tilted by any step
        // between their faces) once they hold as many points as it: a few narrow strips of handle
        // between the hand and the hinge are less precise than one plane over both parts.
        const Eigen::Vector3d n =
            handle->normal.dot(st.handle_normal) < 0 ? -handle->normal : handle->normal;
        st.apart_sum += n * handle->inliers;
        st.apart_inliers += handle->inliers;
        if (!st.reference_from_patch && st.apart_inliers >= st.initial_inliers)
          st.handle_normal = st.apart_sum;
      }
      if (handle && !combined && !from_patch) {
        st.handle_planes.push_back(*handle);
        r.handle_plane = TransformPlane(f.camera_from_hand, *handle);
      }
      const Eigen::Vector3d nh = st.have_handle ? Eigen::Vector3d(st.handle_normal.normalized())
                                                : Eigen::Vector3d::UnitZ();
      if (flap && combined) {
        // Handle and flap as one plane: the direction only, its normal's sigma at least 1 degree
        // (a step between the two faces tilts it).
        Plane c = *flap;
        c.normal_sigma_rad = std::max(c.normal_sigma_rad, options.combined_sigma_deg * kDeg);
        st.handle_planes.push_back(c);
      } else if (flap) {
        st.flap_planes.push_back(*flap);
      }
      if (flap) {
        r.flap_plane = TransformPlane(f.camera_from_hand, *flap);
        r.flap_visible = true;
        st.max_turn = std::max(st.max_turn, LineAngle(flap->normal, nh));
      }
      // The causal axis; each time the planes' spread has grown by half since the last time (the
      // first time it is valid), the history's planes are refit with the spatial split at the
      // hinge (pure where the normals' split mixed handle and flap), then the axis again.
      st.processed.push_back(oi);
      const Eigen::Vector3d near = contact                  ? *contact
                                   : st.flap_planes.empty() ? Eigen::Vector3d::Zero()
                                                            : st.flap_planes.back().centroid;
      solve_axis(near, nh);
      if (axis.valid && options.refine_flap && axis.spread_deg >= 1.5 * st.refit_spread_deg) {
        refit_history();
        st.refit_spread_deg = std::max(axis.spread_deg, 1e-6);
        solve_axis(near, nh);
      }
      r.axis_valid = axis.valid;
      if (axis.valid) {
        r.axis_in_hand = axis.direction;
        r.axis_point_in_hand_m = axis.point;
        r.axis_spread_deg = axis.spread_deg;
      }
      // The measurement (eq. 5's theta_m) and its variance.
      std::optional<double> measured;
      double variance = 0;
      if (flap) {
        // The handle's reference normal averages many frames: its own error is small.
        const double sf = std::max(flap->normal_sigma_rad, 0.25 * kDeg), sh = 0.25 * kDeg;
        if (combined) {
          measured = 0.0;  // one plane: the split has not emerged yet
          variance = std::pow(options.clusters.merge_deg * kDeg + 2 * kDeg, 2);
        } else if (axis.valid) {
          const double predicted = filter.initialised() ? filter.theta() : 0.0;
          measured = NearestModPi(SignedAngle(nh, flap->normal, axis.direction), predicted);
          variance = sf * sf + sh * sh;
        } else {
          measured = LineAngle(nh, flap->normal);
          variance = sf * sf + sh * sh;
        }
      }
      // Eq. (6): the angular velocity from the contact's velocity.
      double theta_dot = 0;
      if (axis.valid && contact) {
        const std::optional<Eigen::Vector3d> v = Velocity(st.contacts, options.velocity_window);
        if (v) theta_dot = AngularVelocity(*contact, *v, axis.direction, axis.point);
      }
      if (!filter.initialised()) {
        if (measured) {
          filter.Initialise(*measured, variance);
          r.measurement_used = true;
        }
      } else {
        filter.Predict(theta_dot, r.time_s - last_time);
        if (measured) {
          r.measurement_used = filter.Update(*measured, variance);
          if (r.measurement_used) {
            rejected.clear();
          } else {
            rejected.push_back(*measured);
          }
          // Three rejected measurements in a row that agree with each other (within 5 degrees
          // after the prediction's drift): the prediction has lost the flap; restart on the camera.
          if (rejected.size() >= 3) {
            const auto [lo, hi] = std::minmax_element(rejected.end() - 3, rejected.end());
            if (*hi - *lo < 5 * kDeg + std::abs(theta_dot) * 3 * (r.time_s - last_time)) {
              filter.Initialise(*measured, variance);
              rejected.clear();
              r.measurement_used = true;
            }
          }
        }
      }
      last_time = r.time_s;
      r.theta_measured_rad = measured;
      r.theta_rad = filter.theta();
      r.theta_sigma_rad = std::sqrt(filter.variance());
      r.theta_dot_rad_per_s = theta_dot;
      // The flap's normal: measured, else predicted by Rodrigues' formula from the handle's.
      if (flap) {
        r.flap_normal_in_camera = f.camera_from_hand.rotation * flap->normal;
      } else if (axis.valid && filter.initialised()) {
        r.flap_normal_in_camera =
            f.camera_from_hand.rotation * RotateAbout(nh, axis.direction, filter.theta());
        r.flap_normal_predicted = true;
      }
      if (axis.valid && contact) {
        const Eigen::Vector3d foot =
            axis.point + axis.direction * axis.direction.dot(*contact - axis.point);
        r.l2_in_hand_m = Eigen::Vector3d(foot - *contact);
        r.l1_in_hand_m = foot;
      }
      r.timings_ms[4] = Ms(tt0, std::chrono::steady_clock::now());
      g.frames_flap_visible += r.flap_visible ? 1 : 0;
    }
    // The grasp's result: the axis from all its frames.
    if (g.frames_failed == g.frames) {
      g.reason = "no frame's cloud could be used: " + first_failure;
    } else if (!any_contact) {
      g.reason =
          "no frame gives contact_in_camera: L2 and the flap's angular velocity (eq. 6) need the "
          "finger's contact point";
    } else if (st.max_turn < options.min_turn_deg * kDeg) {
      g.reason = "the flap never turned more than " +
                 std::to_string(static_cast<int>(std::ceil(st.max_turn / kDeg))) +
                 " degrees from the handle (needs " + std::to_string(options.min_turn_deg) +
                 "): the hinge cannot be found from planes that do not move";
    } else {
      Eigen::Vector3d mean_contact = Eigen::Vector3d::Zero();
      for (const auto& c : st.contacts) mean_contact += c.second;
      mean_contact /= static_cast<double>(st.contacts.size());
      if (axis.valid && options.refine_flap) refit_history();  // pure planes for the final fit
      HingeAxis a = HingeFromPlanes(st.flap_planes, st.handle_planes, mean_contact, options.axis);
      if (st.sign_fixed && a.direction.dot(st.k_ref) < 0) a.direction = -a.direction;
      if (a.valid && options.smooth) {
        SmoothAngles(dataset, seen, order, a, st.handle_normal.normalized(), options, &run.frames);
      }
      if (!a.valid) {
        g.reason = "the flap's planes do not intersect in a line (spread " +
                   std::to_string(a.spread_deg) + " degrees)";
      } else {
        g.usable = true;
        g.axis_in_hand = a.direction;
        g.axis_spread_deg = a.spread_deg;
        g.axis_residual_m = a.residual_m;
        g.planes_used = a.planes_used;
        // The contact rotated back to theta = 0 (filtered angles), its robust mean (per-axis
        // median).
        std::vector<double> xs, ys, zs;
        for (std::size_t oi : order) {
          const dataset::Frame& f = dataset.frame(run.frames[oi].frame_index);
          if (!f.contact_in_camera) continue;
          const Eigen::Vector3d c = f.camera_from_hand.Inverse() * *f.contact_in_camera;
          const Eigen::Vector3d c0 =
              a.point + RotateAbout(c - a.point, a.direction, -run.frames[oi].theta_rad);
          xs.push_back(c0.x()), ys.push_back(c0.y()), zs.push_back(c0.z());
        }
        auto median = [](std::vector<double> v) {
          std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2),
                           v.end());
          return v[v.size() / 2];
        };
        g.contact0_in_hand_m = Eigen::Vector3d(median(xs), median(ys), median(zs));
        const Eigen::Vector3d foot =
            a.point + a.direction * a.direction.dot(g.contact0_in_hand_m - a.point);
        g.axis_point_in_hand_m = foot;
        g.l1_in_hand_m = foot;
        g.l2_in_hand_m = foot - g.contact0_in_hand_m;
      }
    }
    bool first = true;
    for (std::size_t oi : order) {
      const double th = run.frames[oi].theta_rad;
      g.theta_min_rad = first ? th : std::min(g.theta_min_rad, th);
      g.theta_max_rad = first ? th : std::max(g.theta_max_rad, th);
      g.theta_last_rad = th;
      first = false;
    }
    run.grasps.push_back(g);
  }
  return run;
}

}  // namespace toolframe::articulation
