// The stages of paper 2's tip detector (sec. III-A), each a function of images or edge lists so
// that it can be tested alone. OpenCV types: include only in the detector and tests.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "toolframe/motion_tip/detector.h"

namespace toolframe::motion_tip {

// A frame's grey image (mono: "image", stereo: "left") checked against its calibration's size;
// throws InputError naming the file and field.
// With `colour`, the image is decoded in colour, returned there, and converted to grey.
cv::Mat1b LoadGrey(const dataset::Dataset& data, const dataset::Frame& frame,
                   cv::Mat3b* colour = nullptr);

// A frame ready for matching: the smoothed grey image, its Canny edges and Sobel gradients.
struct EdgeImage {
  cv::Mat1b smoothed;
  cv::Mat1b edges;  // 255 on edge pixels
  cv::Mat1s dx, dy;
};
// With `colour` (the same image in BGR) and options.colour, the gradients are per pixel those of
// the smoothed channel whose gradient is largest; the smoothed grey image is kept for matching.
EdgeImage PrepareEdges(const cv::Mat1b& grey, const EdgeOptions& options,
                       const cv::Mat3b* colour = nullptr);

// One edge pixel of the first frame and its motion to the second.
struct EdgeMotion {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();    // unit image gradient at px
  Eigen::Vector2d motion_px = Eigen::Vector2d::Zero();  // the best block match's displacement
  // The matching error's spread around the best match: the candidates' displacements weighted by
  // their likelihood exp(-(SSD - SSD_best) / (4 noise^2)), about the best one, plus 1/12 px^2 of
  // quantisation. Elongated along an edge (the aperture problem), tight at corners and ends.
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
  int ssd = 0;                   // the best match's SSD
  double residual_speed_px = 0;  // |motion - the global model's|, set by MotionWeights
};

// Block matching of the first frame's edge pixels (evenly thinned to `max_edges`) against the
// second frame: every edge pixel of the second frame within the search radius whose orientation
// (mod pi) agrees is a candidate; the SSD of the (2r+1)^2 blocks of the smoothed images scores it.
// The displacements within 1 px of zero are candidates too, edge or not: a faint texture edge that
// flickers between frames is matched where it was, not to the next similar edge.
// Edge pixels closer than the block's radius to the border, or without a candidate, are skipped.
// With the static gate (options.static_gate), an edge whose block matches at zero displacement in
// the second frame, or in `other_smoothed` (the smoothed frame on the other side, if given), is
// static: it keeps only the near-zero candidates and is not searched.
std::vector<EdgeMotion> MatchEdges(const EdgeImage& a, const EdgeImage& b,
                                   const MotionOptions& options, int max_edges,
                                   const cv::Mat1b* other_smoothed = nullptr);

// Pyramidal Lucas-Kanade (cv::calcOpticalFlowPyrLK) at the same evenly thinned edge pixels; the
// covariance 2 noise^2 G^-1 from the structure tensor G of the window (the aperture problem), plus
// 1/12 px^2. Points LK loses are skipped.
std::vector<EdgeMotion> TrackEdges(const EdgeImage& a, const EdgeImage& b,
                                   const MotionOptions& options, int max_edges);

// The global motion v = A (u, v, 1)^T fitted to all edge motions, each weighted by its inverse
// covariance, reweighted with Tukey's biweight on the Mahalanobis distance so that the moving
// tool does not drag it. Started from both "no motion" and the plain weighted fit, keeping the
// start that explains more edges.
struct GlobalMotion {
  Eigen::Matrix<double, 2, 3> affine = Eigen::Matrix<double, 2, 3>::Zero();
  int inliers = 0;  // edges within tukey_c of the model
};
GlobalMotion FitGlobalMotion(const std::vector<EdgeMotion>& edges, const MotionOptions& options);

// Edges that look moving are matched again at the global model's displacement (within 1 px):
// where that block matches as well as the best one did (within 2 units of the likelihood), the
// model explains the edge and its motion becomes the model's. Returns how many changed.
int RecheckAgainstModel(const EdgeImage& a, const EdgeImage& b, const GlobalMotion& global,
                        const MotionOptions& options, std::vector<EdgeMotion>* edges);

// Each edge's Mahalanobis distance between its motion and the global model's, capped at
// max_weight: the motion-weighted edge map.
std::vector<double> MotionWeights(const std::vector<EdgeMotion>& edges, const GlobalMotion& global,
                                  const MotionOptions& options);

// The multiscale interest operator (docs/motion-tip.md): at each scale r, every weighted edge pixel
// votes with weight max(0, w - 2) at the two points r away along its normal (the centres of the
// two circles of radius r it is tangent to); votes are splatted into bins of max(1, r/3) px,
// blurred by one bin, and divided by r, so that an end of any radius scores the same. Candidates
// are local maxima over position and scale, strongest first, none within the radius of a
// stronger one, at most `max_candidates`. With `admit`, a candidate it refuses (the robot's own
// hand) is dropped before that suppression, so it suppresses nothing. With `peaks`, every local
// maximum before the admission and the suppression, strongest first (for stage 6d).
std::vector<Candidate> InterestPoints(const std::vector<EdgeMotion>& edges,
                                      const std::vector<double>& weights, const cv::Size& size,
                                      const InterestOptions& options, int max_candidates,
                                      const std::function<bool(const Candidate&)>& admit = {},
                                      std::vector<Candidate>* peaks = nullptr);

// Stage 6d (toolframe's): the end a candidate is the corner of. A flat or broad end (a hammer's
// face seen edge-on, a screwdriver's blade) has a convex corner at each side, where the operator
// fires at a small scale, and the distal choice takes the corner farther from the hand; the end
// itself is a peak at a larger scale, the circle tangent to the end and both sides, whose apex is
// the end's middle. Of the `peaks` (InterestPoints' local maxima before suppression) at a larger
// scale than `chosen` and at least `min_ratio` times as strong, those that are one-sided (apex
// at least half a radius from the centre), have the chosen point on their end (0.4-1.4 radii
// beyond the centre along the apex direction, 0.25-`max_offset` radii to the side) and are
// tangent to moving edges (weight > 2) at the apex and at both sides, level with the centre
// and a quarter radius behind it: the smallest (then strongest); its candidate, or nothing. A
// thin pointed end has no such peak (its larger circles touch the sides only, and the end
// weighting removes them).
std::optional<Candidate> EndOfLargerScale(const std::vector<EdgeMotion>& edges,
                                          const std::vector<double>& weights,
                                          const std::vector<Candidate>& peaks,
                                          const Candidate& chosen, double min_ratio = 0.5,
                                          double max_offset = 1.2);

// Stage 6c (toolframe's): a candidate's point carried along the tool's axis to the last moving edge
// chained to it. The axis is the local orientation of the moving edges (weight > 2) within
// max(3 r, 10 px) of the point: the eigenvector of their normals' scatter with the smaller
// eigenvalue, which must be at least `min_anisotropy` times smaller (otherwise no axis: nothing),
// signed away from `hand_px` (the hand's origin in the image; the tip is the tool's far end). The
// chain is the moving edges within max(r, 2 px) of the axis line through the point, from 3 px
// behind it to `max_extend_px` ahead, with gaps of at most 3 px along the axis. Returns the point
// moved to the chain's farthest reach, or nothing when the chain does not go beyond it.
// With `ridge.image` and `ridge.next` (this frame's and the next frame's smoothed grey images), the
// point then goes on along the axis, 1 px at a time and up to `ridge.max_px`, while the image shows
// a thin ridge there that has moved: the centre differs from the mean of the two sides 3 px away by
// at least `ridge.min_grey`, with the sign it had where the chain ended, and the next frame differs
// at that pixel by at least `ridge.min_moved` times that contrast (background structure in line
// with the axis holds still). The ridge is followed within 1 px across at each step.
struct RidgeOptions {
  const cv::Mat1b* image = nullptr;
  const cv::Mat1b* next = nullptr;
  double min_grey = 6.0;
  double min_moved = 0.5;
  double max_px = 10.0;
};
std::optional<Eigen::Vector2d> EndAlongAxis(const std::vector<EdgeMotion>& edges,
                                            const std::vector<double>& weights,
                                            const Candidate& candidate,
                                            const Eigen::Vector2d& hand_px, double max_extend_px,
                                            double min_anisotropy, const RidgeOptions& ridge = {});

}  // namespace toolframe::motion_tip
