// Tactile features of a flat array image (paper 4 sec. 3.2 and 4): binarisation just above the
// noise, the largest connected region, total force and centre of pressure (eq. 11), pressure
// (eq. 12), an edge's orientation by the Hough transform modulo pi, and the ten-sample smoothing
// window of sec. 4. OpenCV stays in the .cpp (docs/tactile.md).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <optional>

#include "toolframe/tactile/array.h"

namespace toolframe::tactile {

struct FeatureOptions {
  // Tactels above this calibrated pressure are in contact: "just above the noise level". 0.1 kPa
  // is the bottom of the paper's range and ~4 noise standard deviations of our calibrated model
  // (docs/tactile.md).
  double threshold_kpa = 0.1;
  int connectivity = 8;  // 4 or 8
  // The orientation is measured only for a region at least this elongated (the ratio of its
  // second moments' principal values): a round blob has no edge.
  double min_elongation = 2.0;
  int min_line_tactels = 4;  // Hough: the fewest tactels on the line
  // 3 degrees: the refinement below resolves the angle, the Hough only picks the line; 1-degree
  // bins cost 16 us more per image (docs/tactile.md).
  double hough_theta_step_deg = 3.0;
  // The orientation: the vote-weighted circular mean of the Hough lines with at least this share
  // of the strongest line's votes (the thick line's neighbouring bins), for sub-bin resolution.
  double hough_vote_share = 0.8;
  // Refinement: the force-weighted principal axis of R's tactels within this distance of the
  // strongest Hough line (false: the Hough angle alone, 1-degree bins on a 16 x 16 grid).
  bool refine_orientation = true;
  double refine_band_tactels = 2.0;
};

struct ArrayFeatures {
  bool contact = false;  // a region above the threshold exists
  int area = 0;          // |R|, tactels
  double force_n = 0;    // f, eq. (11): the sum over R of pressure x tactel area
  Eigen::Vector2d cop_m = Eigen::Vector2d::Zero();       // c, eq. (11), sensor frame (m)
  Eigen::Vector2d cop_tactel = Eigen::Vector2d::Zero();  // c as (column, row), sub-tactel
  double pressure_kpa = 0;                               // p = f / |R| (eq. 12) per tactel area
  std::optional<double> orientation_rad;  // the edge's direction from the x axis, (-pi/2, pi/2]
  double elongation = 0;                  // principal second-moment ratio of R (force-weighted)
  int regions = 0;                        // connected regions above the threshold (R the largest)
};

// `pressure_kpa`: calibrated, rows x cols as `geometry`.
ArrayFeatures ExtractFeatures(const Image& pressure_kpa, const ArrayGeometry& geometry,
                              const FeatureOptions& options = {});

// The orientation of the same region from its force-weighted second moments (not the paper's
// method; the test compares the two).
std::optional<double> MomentOrientation(const Image& pressure_kpa,
                                        const FeatureOptions& options = {});

// The smoothing window of paper 4 sec. 4: the mean of the last `size` values (10: 40 ms at
// 250 Hz). Angles modulo pi are averaged as the direction of the mean of (cos 2a, sin 2a).
class MovingAverage {
 public:
  explicit MovingAverage(int size = 10, bool half_turn_angle = false);
  double Add(double value);  // the mean after adding `value`
  void Reset() { values_.clear(); }

 private:
  int size_;
  bool angle_;
  std::deque<double> values_;
};

}  // namespace toolframe::tactile
