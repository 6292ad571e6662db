// Small numeric helpers shared by modules: fixed-point text (locale-independent), the median, and
// the angle between two directions.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace toolframe {

// `value` with exactly `decimals` digits after the point (std::to_chars, so independent of the
// locale); never "-0.000": a negative zero or a negative value that rounds to zero prints as
// zero. Precondition: finite, decimals in 0..60.
std::string FormatFixed(double value, int decimals);

// The median (the mean of the two middle values for an even count); 0 for an empty vector.
double Median(std::vector<double> values);
// The upper median: the value at rank n/2 after sorting (a sample value; the median for an odd
// count). 0 for an empty vector. For robust scales (MAD), where either middle value serves.
double UpperMedian(std::vector<double> values);

// The angle between two non-zero directions, radians in [0, pi] (atan2 of |a x b| and a . b:
// accurate also near 0 and pi, where acos of the dot product is not).
double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Summary of error values: count, mean, median, 95th percentile (the value at rank ceil(0.95 n)),
// maximum; all 0 for no values.
struct Stats {
  int n = 0;
  double mean = 0, median = 0, p95 = 0, max = 0;
};
Stats ComputeStats(std::vector<double> values);
// {"n", "mean", "median", "p95", "max"}, in that order (eval.json files).
nlohmann::ordered_json StatsToJson(const Stats& stats);

}  // namespace toolframe
