#include "toolframe/tactile/array.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toolframe::tactile {
namespace {

// The share of a 1-D Gaussian (mean mu, sd s) inside [a, b].
double Share(double a, double b, double mu, double s) {
  const double k = 1.0 / (s * std::sqrt(2.0));
  return 0.5 * (std::erf((b - mu) * k) - std::erf((a - mu) * k));
}

}  // namespace

Image PressureFromLoads(const ArrayGeometry& g, const std::vector<PointLoad>& loads,
                        double spread_m) {
  if (!(spread_m > 0)) throw std::invalid_argument("PressureFromLoads: spread_m must be > 0");
  Image p = Image::Zero(g.rows, g.cols);
  std::vector<double> sx(static_cast<std::size_t>(g.cols)), sy(static_cast<std::size_t>(g.rows));
  for (const PointLoad& load : loads) {
    if (!(load.force_n > 0)) continue;
    for (int c = 0; c < g.cols; ++c) {
      const double x = g.Position(0, c).x();
      sx[static_cast<std::size_t>(c)] =
          Share(x - 0.5 * g.pitch_m, x + 0.5 * g.pitch_m, load.position_m.x(), spread_m);
    }
    for (int r = 0; r < g.rows; ++r) {
      const double y = g.Position(r, 0).y();
      sy[static_cast<std::size_t>(r)] =
          Share(y - 0.5 * g.pitch_m, y + 0.5 * g.pitch_m, load.position_m.y(), spread_m);
    }
    // Force share / tactel area, N/m^2 -> kPa.
    const double scale = load.force_n / g.TactelArea() * 1e-3;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c)
        p(r, c) += scale * sy[static_cast<std::size_t>(r)] * sx[static_cast<std::size_t>(c)];
  }
  return p;
}

ArrayModel::ArrayModel(const ArrayGeometry& geometry, std::uint32_t seed,
                       const CharacteristicSpread& spread)
    : geometry_(geometry), noise_(spread.noise_counts) {
  if (geometry.rows < 1 || geometry.cols < 1 || !(geometry.pitch_m > 0))
    throw std::invalid_argument("ArrayModel: rows, cols and pitch must be positive");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(spread.offset_min, spread.offset_max);
  std::uniform_real_distribution<double> span(spread.span_min, spread.span_max);
  std::uniform_real_distribution<double> p_sat(spread.p_sat_min_kpa, spread.p_sat_max_kpa);
  offset_.resize(geometry.rows, geometry.cols);
  span_.resize(geometry.rows, geometry.cols);
  p_sat_.resize(geometry.rows, geometry.cols);
  for (int r = 0; r < geometry.rows; ++r)
    for (int c = 0; c < geometry.cols; ++c) {
      offset_(r, c) = offset(rng);
      span_(r, c) = span(rng);
      p_sat_(r, c) = p_sat(rng);
    }
}

double ArrayModel::Counts(int r, int c, double pressure_kpa) const {
  const double p = std::max(0.0, pressure_kpa);
  return offset_(r, c) + span_(r, c) * (1.0 - std::exp(-p / p_sat_(r, c)));
}

Image ArrayModel::Read(const Image& pressure_kpa, std::mt19937* rng) const {
  if (pressure_kpa.rows() != geometry_.rows || pressure_kpa.cols() != geometry_.cols)
    throw std::invalid_argument(
        "ArrayModel::Read: the pressure image is " + std::to_string(pressure_kpa.rows()) + "x" +
        std::to_string(pressure_kpa.cols()) + ", the array " + std::to_string(geometry_.rows) +
        "x" + std::to_string(geometry_.cols));
  std::normal_distribution<double> noise(0.0, noise_);
  Image counts(geometry_.rows, geometry_.cols);
  for (int r = 0; r < geometry_.rows; ++r)
    for (int c = 0; c < geometry_.cols; ++c) {
      double v = Counts(r, c, pressure_kpa(r, c));
      if (rng != nullptr && noise_ > 0) v += noise(*rng);
      counts(r, c) = std::clamp(std::round(v), 0.0, 4095.0);
    }
  return counts;
}

Image ArrayCalibration::Apply(const Image& counts) const {
  if (counts.rows() != offset.rows() || counts.cols() != offset.cols())
    throw std::invalid_argument(
        "ArrayCalibration::Apply: the image is " + std::to_string(counts.rows()) + "x" +
        std::to_string(counts.cols()) + ", the calibration " + std::to_string(offset.rows()) + "x" +
        std::to_string(offset.cols()));
  return (counts - offset).cwiseQuotient(gain);
}

ArrayCalibration CalibrateOnBench(const ArrayModel& model, double linear_max_kpa, int levels,
                                  int repeats, std::mt19937* rng) {
  if (!(linear_max_kpa > 0) || levels < 2 || repeats < 1)
    throw std::invalid_argument("CalibrateOnBench: needs linear_max_kpa > 0, 2 levels, 1 repeat");
  const ArrayGeometry& g = model.geometry();
  // Per tactel sums for the line counts = offset + gain p.
  Image sp = Image::Zero(g.rows, g.cols), sc = sp, spp = sp, spc = sp;
  double n = 0;
  for (int l = 0; l < levels; ++l) {
    const double p = linear_max_kpa * l / (levels - 1);
    const Image pressure = Image::Constant(g.rows, g.cols, p);
    for (int k = 0; k < repeats; ++k) {
      const Image c = model.Read(pressure, rng);
      sp.array() += p;
      spp.array() += p * p;
      sc += c;
      spc += p * c;
      n += 1;
    }
  }
  ArrayCalibration cal;
  const Image det = n * spp - sp.cwiseProduct(sp);
  cal.gain = (n * spc - sp.cwiseProduct(sc)).cwiseQuotient(det);
  cal.offset = (sc - cal.gain.cwiseProduct(sp)) / n;
  return cal;
}

}  // namespace toolframe::tactile
