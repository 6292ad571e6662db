// The flat tactile array of paper 4 (sec. 3.1, Fig. 4): 16 x 16 tactels at 5 mm, each with its own
// squashed, noisy characteristic, read as 12-bit counts and calibrated by inverting each tactel's
// characteristic in its linear range. Also the pressure image that contact forces make on it (the
// foam spreads a load over neighbouring tactels), for simulation. Eigen only in this header
// (docs/tactile.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

namespace toolframe::tactile {

// A tactile image, row-major like the dataset's readings: rows x cols, (r, c) at the sensor-frame
// position ((c - (cols - 1) / 2) pitch, (r - (rows - 1) / 2) pitch).
using Image = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ArrayGeometry {
  int rows = 16, cols = 16;
  double pitch_m = 0.005;
  double TactelArea() const { return pitch_m * pitch_m; }
  // The sensor-frame position (x, y) of tactel (r, c), metres.
  Eigen::Vector2d Position(double r, double c) const {
    return {(c - 0.5 * (cols - 1)) * pitch_m, (r - 0.5 * (rows - 1)) * pitch_m};
  }
};

// One point load on the surface: position in the sensor frame (m) and normal force (N, >= 0).
struct PointLoad {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double force_n = 0;
};

// Pressure (kPa) per tactel from point loads: each load spread by a Gaussian of `spread_m`
// standard deviation (the foam), integrated over each tactel's square (so a load centred on the
// array puts its whole force on it, and one near the border loses what falls outside).
Image PressureFromLoads(const ArrayGeometry& geometry, const std::vector<PointLoad>& loads,
                        double spread_m);

// The per-tactel characteristic: counts = offset + span (1 - exp(-p / p_sat)) + noise, rounded
// and clamped to 0..4095 (12 bits). p_sat several times the 1 kPa linear range keeps it within
// ~12 % of a line there and squashes it above, as in Fig. 4.
struct CharacteristicSpread {
  double offset_min = 40, offset_max = 160;  // counts at rest
  double span_min = 3000, span_max = 3900;   // counts
  double p_sat_min_kpa = 3.0, p_sat_max_kpa = 5.0;
  double noise_counts = 6.0;  // standard deviation per reading
};

class ArrayModel {
 public:
  // Every tactel's parameters drawn from `spread` with `seed` (one physical sensor).
  ArrayModel(const ArrayGeometry& geometry, std::uint32_t seed,
             const CharacteristicSpread& spread = {});
  const ArrayGeometry& geometry() const { return geometry_; }
  // Raw counts for a pressure image (kPa), with noise from `rng` (none when rng is null).
  Image Read(const Image& pressure_kpa, std::mt19937* rng) const;
  // The noise-free characteristic of one tactel.
  double Counts(int r, int c, double pressure_kpa) const;
  double noise_counts() const { return noise_; }

 private:
  ArrayGeometry geometry_;
  Image offset_, span_, p_sat_;
  double noise_ = 0;
};

// Each tactel's linear calibration, pressure = (counts - offset) / gain, as paper 4 does
// ("inverted in its linear range").
struct ArrayCalibration {
  Image offset, gain;  // counts, counts per kPa
  // Calibrated pressure, kPa; negative values (noise at rest) kept, the features threshold them.
  Image Apply(const Image& counts) const;
};

// Fits the calibration on a bench: `levels` uniform pressures from 0 to linear_max_kpa, each
// applied to the whole array and read `repeats` times (rng: the bench's noise), then a least
// squares line per tactel.
ArrayCalibration CalibrateOnBench(const ArrayModel& model, double linear_max_kpa, int levels,
                                  int repeats, std::mt19937* rng);

}  // namespace toolframe::tactile
