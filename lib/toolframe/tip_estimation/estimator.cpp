// Eq. (1)-(2) of paper 2 (sec. III-B). Notation of docs/tip-estimation.md:
//   e_i(x) = T_i(x) - d_i (px), s_i = |e_i|^2 / sigma_t^2,
//   a_i = m / (1 - m) * (sigma_t / sigma_f)^2 * exp(-|d_i - centre|^2 / (2 sigma_f^2)),
//   -log p(d_i | x) = -log((1 - m) / (2 pi sigma_t^2)) - log(exp(-s_i / 2) + a_i),
//   the true component's responsibility w_i = exp(-s_i / 2) / (exp(-s_i / 2) + a_i).
// The Ceres formulation: residual r_i = e_i / sigma_t with the loss rho(s) = -2 log(exp(-s/2) +
// a_i)
// + 2 log(1 + a_i), so that 1/2 rho(s_i) is the negative log-likelihood up to a constant and
// rho'(s_i) = w_i.
#include "toolframe/tip_estimation/estimator.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <utility>

#include "toolframe/tip_estimation/nelder_mead.h"

namespace toolframe::tip_estimation {
namespace {

// A point nearer the camera's plane than this (or behind it) in some frame has no projection: its
// detection is explained by the false component only (the residual is kFarResidual sigmas).
constexpr double kMinDepthM = 1e-3;
constexpr double kFarResidual = 1e6;
// The prior's wall: wall_per_m * (sqrt(v^2 + eps^2) - eps) for a violation v > 0, so the penalty is
// C1 at the support's boundary and wall_per_m * (v - eps) beyond a few eps.
constexpr double kWallSmoothingM = 1e-4;
// EM: the start of the unknown parameters, the floor and ceiling of sigma_t, the range of m.
constexpr double kInitialSigmaPx = 8.0;
constexpr double kInitialMixing = 0.25;
constexpr double kSigmaFloorPx = 0.3;
constexpr double kSigmaFMinPx = 20.0;  // EM keeps sigma_f at least this (and 3 sigma_t)
constexpr double kMixingMin = 1e-3, kMixingMax = 0.9;
constexpr double kEmSigmaTolerance = 1e-4;  // relative change
constexpr double kEmMixingTolerance = 1e-5;
constexpr double kEmPositionToleranceM = 1e-8;

std::string Num(double v, int precision = 3) {
  std::ostringstream out;
  out.precision(precision);
  out << v;
  return out.str();
}

// ---- The projection, templated for Ceres Jets (the arithmetic of camera/pinhole.cpp). ----

struct Lens {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  bool tilt = false;
  Eigen::Matrix3d tilt_matrix = Eigen::Matrix3d::Identity();
};

Lens MakeLens(const camera::PinholeCamera& camera) {
  std::array<double, 14> k{};
  std::copy_n(camera.distortion.begin(), std::min<std::size_t>(camera.distortion.size(), 14),
              k.begin());
  Lens lens;
  lens.fx = camera.fx_px;
  lens.fy = camera.fy_px;
  lens.cx = camera.cx_px;
  lens.cy = camera.cy_px;
  lens.k1 = k[0];
  lens.k2 = k[1];
  lens.p1 = k[2];
  lens.p2 = k[3];
  lens.k3 = k[4];
  lens.k4 = k[5];
  lens.k5 = k[6];
  lens.k6 = k[7];
  lens.s1 = k[8];
  lens.s2 = k[9];
  lens.s3 = k[10];
  lens.s4 = k[11];
  lens.tilt = k[12] != 0.0 || k[13] != 0.0;
  if (lens.tilt) lens.tilt_matrix = camera::TiltMatrix(k[12], k[13]);
  return lens;
}

// Precondition p[2] > 0.
template <typename T>
void Project(const Lens& k, const T* p, T* px) {
  const T inv_z = T(1.0) / p[2];
  const T x = p[0] * inv_z;
  const T y = p[1] * inv_z;
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T r6 = r4 * r2;
  const T a1 = 2.0 * x * y;
  const T a2 = r2 + 2.0 * x * x;
  const T a3 = r2 + 2.0 * y * y;
  const T cdist = 1.0 + k.k1 * r2 + k.k2 * r4 + k.k3 * r6;
  const T icdist2 = 1.0 / (1.0 + k.k4 * r2 + k.k5 * r4 + k.k6 * r6);
  T dx = x * cdist * icdist2 + k.p1 * a1 + k.p2 * a2 + k.s1 * r2 + k.s2 * r4;
  T dy = y * cdist * icdist2 + k.p1 * a3 + k.p2 * a1 + k.s3 * r2 + k.s4 * r4;
  if (k.tilt) {
    const Eigen::Matrix3d& m = k.tilt_matrix;
    const T tx = m(0, 0) * dx + m(0, 1) * dy + m(0, 2);
    const T ty = m(1, 0) * dx + m(1, 1) * dy + m(1, 2);
    const T tz = m(2, 0) * dx + m(2, 1) * dy + m(2, 2);
    const T inv_proj = tz != T(0.0) ? T(1.0) / tz : T(1.0);
    dx = inv_proj * tx;
    dy = inv_proj * ty;
  }
  px[0] = dx * k.fx + k.cx;
  px[1] = dy * k.fy + k.cy;
}

// ---- The data and the mixture. ----

struct Frame {
  Eigen::Matrix3d rotation;  // camera_from_hand
  Eigen::Vector3d translation;
  Eigen::Vector2d detection;
  double centre_distance2 = 0;  // |d_i - image centre|^2, px^2
};

struct Data {
  Lens lens;
  std::vector<Frame> frames;
};

// The mixture's parameters and what follows from them; the Ceres cost functions and losses read
// these through pointers, so EM changes them without rebuilding the problem.
struct Mixture {
  double sigma_t = 1, sigma_f = 1, mixing = 0;
  double inv_sigma_t = 1;
  double constant = 0;         // -log((1 - m) / (2 pi sigma_t^2)), per detection
  std::vector<double> log_a;   // log a_i (-inf when m = 0)
  std::vector<double> log1pa;  // log(1 + a_i)

  void Set(const Data& data, double sigma_t_px, double sigma_f_px, double m) {
    sigma_t = sigma_t_px;
    sigma_f = sigma_f_px;
    mixing = m;
    inv_sigma_t = 1.0 / sigma_t;
    constant = -std::log((1.0 - m) / (2.0 * std::numbers::pi * sigma_t * sigma_t));
    const std::size_t n = data.frames.size();
    log_a.resize(n);
    log1pa.resize(n);
    const double base = m > 0 ? std::log(m / (1.0 - m)) + 2.0 * std::log(sigma_t / sigma_f)
                              : -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      log_a[i] = base - data.frames[i].centre_distance2 / (2.0 * sigma_f * sigma_f);
      const double la = log_a[i];
      log1pa[i] = la <= 0 ? std::log1p(std::exp(la)) : la + std::log1p(std::exp(-la));
    }
  }
};

// log(exp(u) + exp(v)), with exp(-inf) = 0.
double LogSumExp(double u, double v) {
  const double hi = std::max(u, v), lo = std::min(u, v);
  if (hi == -std::numeric_limits<double>::infinity()) return hi;
  return hi + std::log1p(std::exp(lo - hi));
}

// The pixel residual of frame i at x (px), false when x is (nearly) behind the camera.
bool Residual(const Data& data, std::size_t i, const Eigen::Vector3d& x, Eigen::Vector2d* e) {
  const Frame& f = data.frames[i];
  const Eigen::Vector3d p = f.rotation * x + f.translation;
  if (!(p.z() >= kMinDepthM)) return false;
  Eigen::Vector2d px;
  Project(data.lens, p.data(), px.data());
  *e = px - f.detection;
  return e->allFinite();
}

double Responsibility(const Mixture& mix, std::size_t i, double s) {
  const double log_true = -0.5 * s;
  return std::exp(log_true - LogSumExp(log_true, mix.log_a[i]));
}

// ---- The prior. ----

struct Violation {
  double depth = 0;  // > 0: outside the support by this much (m)
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  std::string what;
};

// One entry per constraint: the radius, then the spheres, then the boxes.
std::vector<Violation> Violations(const Prior& prior, const Eigen::Vector3d& x) {
  std::vector<Violation> out;
  out.reserve(1 + prior.body_spheres.size() + prior.body_boxes.size());
  {
    Violation v;
    const double r = x.norm();
    v.depth = r - prior.max_distance_m;
    v.gradient = r > 0 ? Eigen::Vector3d(x / r) : Eigen::Vector3d::UnitX();
    v.what = "beyond max_distance_m = " + Num(prior.max_distance_m) + " m of the hand";
    out.push_back(std::move(v));
  }
  for (std::size_t k = 0; k < prior.body_spheres.size(); ++k) {
    const Sphere& s = prior.body_spheres[k];
    Violation v;
    const Eigen::Vector3d d = x - s.centre_m;
    const double r = d.norm();
    v.depth = s.radius_m - r;
    v.gradient = r > 0 ? Eigen::Vector3d(-d / r) : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
    v.what = "inside body sphere " + std::to_string(k);
    out.push_back(std::move(v));
  }
  for (std::size_t k = 0; k < prior.body_boxes.size(); ++k) {
    const Box& b = prior.body_boxes[k];
    Violation v;
    v.depth = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
      const double low = x(axis) - b.min_m(axis), high = b.max_m(axis) - x(axis);
      if (low < v.depth) {
        v.depth = low;
        v.gradient = Eigen::Vector3d::Unit(axis);
      }
      if (high < v.depth) {
        v.depth = high;
        v.gradient = -Eigen::Vector3d::Unit(axis);
      }
    }
    v.what = "inside body box " + std::to_string(k);
    out.push_back(std::move(v));
  }
  return out;
}

// The smoothed wall of one violation and its derivative by the depth.
double Wall(double wall_per_m, double depth, double* derivative) {
  if (!(depth > 0)) {
    if (derivative) *derivative = 0;
    return 0;
  }
  const double root = std::sqrt(depth * depth + kWallSmoothingM * kWallSmoothingM);
  if (derivative) *derivative = wall_per_m * depth / root;
  return wall_per_m * (root - kWallSmoothingM);
}

double PriorPenalty(const Prior& prior, const Eigen::Vector3d& x, Eigen::Vector3d* gradient) {
  double total = 0;
  if (gradient) gradient->setZero();
  for (const Violation& v : Violations(prior, x)) {
    double derivative = 0;
    total += Wall(prior.wall_per_m, v.depth, &derivative);
    if (gradient) *gradient += derivative * v.gradient;
  }
  return total;
}

// The negative log posterior and optionally its gradient (by the Jet projection).
double Objective(const Data& data, const Mixture& mix, const Prior& prior, const Eigen::Vector3d& x,
                 Eigen::Vector3d* gradient) {
  using Jet = ceres::Jet<double, 3>;
  double total = PriorPenalty(prior, x, gradient);
  const Jet xj[3] = {Jet(x(0), 0), Jet(x(1), 1), Jet(x(2), 2)};
  for (std::size_t i = 0; i < data.frames.size(); ++i) {
    const Frame& f = data.frames[i];
    double s = kFarResidual * kFarResidual;
    Eigen::Vector3d ds = Eigen::Vector3d::Zero();  // d s / d x
    const Eigen::Vector3d p = f.rotation * x + f.translation;
    if (p.z() >= kMinDepthM) {
      if (gradient) {
        Jet pj[3], px[2];
        for (int r = 0; r < 3; ++r) {
          pj[r] = f.rotation(r, 0) * xj[0] + f.rotation(r, 1) * xj[1] + f.rotation(r, 2) * xj[2] +
                  f.translation(r);
        }
        Project(data.lens, pj, px);
        const double e0 = px[0].a - f.detection.x(), e1 = px[1].a - f.detection.y();
        if (std::isfinite(e0) && std::isfinite(e1)) {
          const double k = mix.inv_sigma_t * mix.inv_sigma_t;
          s = (e0 * e0 + e1 * e1) * k;
          ds = 2.0 * k * (e0 * px[0].v + e1 * px[1].v);
        }
      } else {
        Eigen::Vector2d px;
        Project(data.lens, p.data(), px.data());
        const Eigen::Vector2d e = px - f.detection;
        if (e.allFinite()) s = e.squaredNorm() * mix.inv_sigma_t * mix.inv_sigma_t;
      }
    }
    const double log_true = -0.5 * s;
    const double lse = LogSumExp(log_true, mix.log_a[i]);
    total += mix.constant - lse;
    if (gradient) *gradient += 0.5 * std::exp(log_true - lse) * ds;
  }
  return total;
}

// ---- Ceres pieces. ----

struct ReprojectionResidual {
  const Lens* lens;
  const Frame* frame;
  const double* inv_sigma_t;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Matrix3d& rot = frame->rotation;
    T p[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = rot(k, 0) * x[0] + rot(k, 1) * x[1] + rot(k, 2) * x[2] + frame->translation(k);
    }
    if (!(p[2] >= T(kMinDepthM))) {  // no projection: a far-off detection, zero gradient
      r[0] = T(kFarResidual);
      r[1] = T(0.0);
      return true;
    }
    T px[2];
    Project(*lens, p, px);
    r[0] = (px[0] - frame->detection.x()) * (*inv_sigma_t);
    r[1] = (px[1] - frame->detection.y()) * (*inv_sigma_t);
    using std::isfinite;
    if (!isfinite(r[0]) || !isfinite(r[1])) {
      r[0] = T(kFarResidual);
      r[1] = T(0.0);
    }
    return true;
  }
};

// rho(s) = -2 log(exp(-s/2) + a) + 2 log(1 + a): rho(0) = 0, rho' = w (the responsibility) in
// (0, 1], rho'' = -w (1 - w) / 2. With a = 0 (m = 0): rho(s) = s, plain least squares.
class MixtureLoss : public ceres::LossFunction {
 public:
  MixtureLoss(const double* log_a, const double* log1pa) : log_a_(log_a), log1pa_(log1pa) {}
  void Evaluate(double s, double rho[3]) const override {
    const double log_true = -0.5 * s;
    const double lse = LogSumExp(log_true, *log_a_);
    const double w = std::exp(log_true - lse);
    rho[0] = -2.0 * lse + 2.0 * (*log1pa_);
    rho[1] = w;
    rho[2] = -0.5 * w * (1.0 - w);
  }

 private:
  const double* log_a_;
  const double* log1pa_;
};

// One residual per constraint: sqrt(2 Wall(depth)), so the block's cost 1/2 sum r^2 is the penalty.
class PriorCost : public ceres::CostFunction {
 public:
  explicit PriorCost(const Prior* prior) : prior_(prior) {
    set_num_residuals(static_cast<int>(1 + prior->body_spheres.size() + prior->body_boxes.size()));
    mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d x(parameters[0][0], parameters[0][1], parameters[0][2]);
    const std::vector<Violation> violations = Violations(*prior_, x);
    for (std::size_t k = 0; k < violations.size(); ++k) {
      double derivative = 0;
      const double wall = Wall(prior_->wall_per_m, violations[k].depth, &derivative);
      const double r = std::sqrt(2.0 * wall);
      residuals[k] = r;
      if (jacobians && jacobians[0]) {
        // d r / d depth = derivative / r; at tiny depths wall ~ w d^2 / (2 eps), r ~ d sqrt(w/eps).
        double dr = 0;
        if (violations[k].depth > 0) {
          dr = r > 1e-150 ? derivative / r : std::sqrt(prior_->wall_per_m / kWallSmoothingM);
        }
        for (int c = 0; c < 3; ++c) jacobians[0][3 * k + c] = dr * violations[k].gradient(c);
      }
    }
    return true;
  }

 private:
  const Prior* prior_;
};

class GradientObjective : public ceres::FirstOrderFunction {
 public:
  GradientObjective(const Data* data, const Mixture* mix, const Prior* prior)
      : data_(data), mix_(mix), prior_(prior) {}
  bool Evaluate(const double* parameters, double* cost, double* gradient) const override {
    const Eigen::Vector3d x(parameters[0], parameters[1], parameters[2]);
    Eigen::Vector3d g;
    *cost = Objective(*data_, *mix_, *prior_, x, gradient ? &g : nullptr);
    if (gradient) std::copy_n(g.data(), 3, gradient);
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return 3; }

 private:
  const Data* data_;
  const Mixture* mix_;
  const Prior* prior_;
};

// Minimises the negative log posterior at the current mixture from a start, with one solver.
class Minimiser {
 public:
  Minimiser(const Data& data, const Mixture& mix, const Prior& prior, Solver solver)
      : data_(data), mix_(mix), prior_(prior), solver_(solver) {
    if (solver_ == Solver::kCeres) {
      problem_ = std::make_unique<ceres::Problem>();
      for (std::size_t i = 0; i < data.frames.size(); ++i) {
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 3>(
            new ReprojectionResidual{&data.lens, &data.frames[i], &mix.inv_sigma_t});
        problem_->AddResidualBlock(cost, new MixtureLoss(&mix.log_a[i], &mix.log1pa[i]), x_.data());
      }
      problem_->AddResidualBlock(new PriorCost(&prior), nullptr, x_.data());
      options_.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
      options_.max_num_iterations = 200;
      options_.function_tolerance = 1e-14;
      options_.gradient_tolerance = 1e-14;
      options_.parameter_tolerance = 1e-12;
      options_.logging_type = ceres::SILENT;
      options_.num_threads = 1;
    }
  }

  // x in: the start; out: the optimum. Returns the objective there (NegativeLogPosterior).
  double Run(Eigen::Vector3d* x, int* iterations) {
    switch (solver_) {
      case Solver::kCeres: {
        x_ = *x;
        ceres::Solver::Summary summary;
        ceres::Solve(options_, problem_.get(), &summary);
        *iterations += static_cast<int>(summary.iterations.size());
        if (x_.allFinite()) *x = x_;
        break;
      }
      case Solver::kCeresLbfgs: {
        ceres::GradientProblem problem(new GradientObjective(&data_, &mix_, &prior_));
        ceres::GradientProblemSolver::Options options;
        options.line_search_direction_type = ceres::LBFGS;
        options.max_num_iterations = 500;
        options.function_tolerance = 1e-14;
        options.gradient_tolerance = 1e-8;
        options.parameter_tolerance = 1e-12;
        options.logging_type = ceres::SILENT;
        ceres::GradientProblemSolver::Summary summary;
        Eigen::Vector3d y = *x;
        ceres::Solve(options, problem, y.data(), &summary);
        *iterations += static_cast<int>(summary.iterations.size());
        if (y.allFinite()) *x = y;
        break;
      }
      case Solver::kNelderMead: {
        NelderMeadOptions options;
        options.initial_step = 0.01;
        options.x_tolerance = 1e-10;
        options.f_tolerance = 1e-10;
        const NelderMeadResult r = MinimizeNelderMead(
            [&](const Eigen::VectorXd& v) {
              return Objective(data_, mix_, prior_, Eigen::Vector3d(v), nullptr);
            },
            Eigen::VectorXd(*x), options);
        *iterations += r.iterations;
        *x = r.x;
        break;
      }
    }
    return Objective(data_, mix_, prior_, *x, nullptr);
  }

 private:
  const Data& data_;
  const Mixture& mix_;
  const Prior& prior_;
  Solver solver_;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Options options_;
};

// ---- Starts. ----

struct Ray {
  Eigen::Vector3d origin, direction;  // in the hand frame, direction unit
};

std::vector<Ray> Rays(const camera::PinholeCamera& camera, const Data& data) {
  std::vector<Ray> rays;
  for (const Frame& f : data.frames) {
    const std::optional<Eigen::Vector2d> n = camera.NormalizedFromPixel(f.detection);
    if (!n) continue;
    const Eigen::Vector3d direction_in_camera = Eigen::Vector3d(n->x(), n->y(), 1.0).normalized();
    rays.push_back(
        {-f.rotation.transpose() * f.translation, f.rotation.transpose() * direction_in_camera});
  }
  return rays;
}

// The point nearest (weighted least squares) to the rays; the normal matrix through `normal`.
std::optional<Eigen::Vector3d> NearestToRays(const std::vector<Ray>& rays,
                                             const std::vector<double>& weight,
                                             Eigen::Matrix3d* normal) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Matrix3d p =
        Eigen::Matrix3d::Identity() - rays[i].direction * rays[i].direction.transpose();
    a += weight[i] * p;
    b += weight[i] * p * rays[i].origin;
  }
  if (normal) *normal = a;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(a);
  if (!(eigen.eigenvalues()(0) > 1e-9 * eigen.eigenvalues()(2))) return std::nullopt;
  const Eigen::Vector3d x = a.ldlt().solve(b);
  if (!x.allFinite()) return std::nullopt;
  return x;
}

std::vector<Eigen::Vector3d> Starts(const camera::PinholeCamera& camera, const Data& data) {
  std::vector<Eigen::Vector3d> starts;
  const std::vector<Ray> rays = Rays(camera, data);
  std::vector<double> weight(rays.size(), 1.0);
  Eigen::Matrix3d normal;
  const std::optional<Eigen::Vector3d> linear = NearestToRays(rays, weight, &normal);
  if (!linear) {
    // No usable rays: the hand's origin pushed a little away from it (never exactly at a wall).
    starts.push_back(Eigen::Vector3d(0.0, 0.0, 0.1));
    starts.push_back(Eigen::Vector3d(0.0, 0.0, -0.1));
    return starts;
  }
  starts.push_back(*linear);
  // Robust version: Cauchy-reweighted (IRLS), scale 3 x the median ray distance.
  Eigen::Vector3d robust = *linear;
  for (int iteration = 0; iteration < 5; ++iteration) {
    std::vector<double> distance(rays.size());
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const Eigen::Vector3d d = robust - rays[i].origin;
      distance[i] = (d - d.dot(rays[i].direction) * rays[i].direction).norm();
    }
    std::vector<double> sorted = distance;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double scale = std::max(3.0 * sorted[sorted.size() / 2], 1e-5);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      weight[i] = 1.0 / (1.0 + (distance[i] / scale) * (distance[i] / scale));
    }
    const std::optional<Eigen::Vector3d> next = NearestToRays(rays, weight, nullptr);
    if (!next) break;
    robust = *next;
  }
  starts.push_back(robust);
  // Spread along the least-constrained direction (the depth along the mean ray).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normal);
  const Eigen::Vector3d weak = eigen.eigenvectors().col(0);
  starts.push_back(robust + 0.05 * weak);
  starts.push_back(robust - 0.05 * weak);
  return starts;
}

double RotationSpreadDeg(const std::vector<Observation>& observations) {
  // The largest angle is at the smallest |q_a . q_b| (angle = 2 acos |q_a . q_b|); the angle of
  // that pair by RotationAngleBetween (accurate near 0).
  std::vector<Eigen::Vector4d> q;
  q.reserve(observations.size());
  for (const Observation& o : observations) {
    q.push_back(o.camera_from_hand.rotation.coeffs().normalized());
  }
  double smallest = 2.0;
  std::size_t best_a = 0, best_b = 0;
  for (std::size_t a = 0; a < q.size(); ++a) {
    for (std::size_t b = a + 1; b < q.size(); ++b) {
      const double dot = std::abs(q[a].dot(q[b]));
      if (dot < smallest) {
        smallest = dot;
        best_a = a;
        best_b = b;
      }
    }
  }
  if (q.size() < 2) return 0.0;
  return RotationAngleBetween(observations[best_a].camera_from_hand.rotation,
                              observations[best_b].camera_from_hand.rotation) *
         180.0 / std::numbers::pi;
}

Data MakeData(const camera::PinholeCamera& camera, const std::vector<Observation>& observations) {
  Data data;
  data.lens = MakeLens(camera);
  const Eigen::Vector2d centre(0.5 * (camera.width_px - 1), 0.5 * (camera.height_px - 1));
  data.frames.reserve(observations.size());
  for (const Observation& o : observations) {
    Frame f;
    f.rotation = o.camera_from_hand.rotation.normalized().toRotationMatrix();
    f.translation = o.camera_from_hand.translation;
    f.detection = o.detection_px;
    f.centre_distance2 = (o.detection_px - centre).squaredNorm();
    data.frames.push_back(f);
  }
  return data;
}

std::optional<std::string> CheckPrior(const Prior& prior) {
  if (!(std::isfinite(prior.max_distance_m) && prior.max_distance_m > 0)) {
    return "prior max_distance_m = " + Num(prior.max_distance_m) + " must be finite and > 0";
  }
  if (!(std::isfinite(prior.wall_per_m) && prior.wall_per_m >= 0)) {
    return "prior wall_per_m = " + Num(prior.wall_per_m) + " must be finite and >= 0";
  }
  for (std::size_t k = 0; k < prior.body_spheres.size(); ++k) {
    const Sphere& s = prior.body_spheres[k];
    if (!s.centre_m.allFinite() || !(std::isfinite(s.radius_m) && s.radius_m >= 0)) {
      return "prior body sphere " + std::to_string(k) + " is not finite (or has radius < 0)";
    }
  }
  for (std::size_t k = 0; k < prior.body_boxes.size(); ++k) {
    if (!prior.body_boxes[k].min_m.allFinite() || !prior.body_boxes[k].max_m.allFinite()) {
      return "prior body box " + std::to_string(k) + " is not finite";
    }
  }
  return std::nullopt;
}

}  // namespace

Eigen::Vector2d ProjectWithJacobian(const camera::PinholeCamera& camera,
                                    const Eigen::Vector3d& x_in_camera,
                                    Eigen::Matrix<double, 2, 3>* jacobian) {
  using Jet = ceres::Jet<double, 3>;
  const Lens lens = MakeLens(camera);
  const Jet p[3] = {Jet(x_in_camera(0), 0), Jet(x_in_camera(1), 1), Jet(x_in_camera(2), 2)};
  Jet px[2];
  Project(lens, p, px);
  if (jacobian) {
    jacobian->row(0) = px[0].v.transpose();
    jacobian->row(1) = px[1].v.transpose();
  }
  return {px[0].a, px[1].a};
}

double NegativeLogPosterior(const camera::PinholeCamera& camera,
                            const std::vector<Observation>& observations,
                            const Eigen::Vector3d& tip_in_hand_m, double sigma_t_px,
                            double sigma_f_px, double mixing, const Prior& prior) {
  const Data data = MakeData(camera, observations);
  Mixture mix;
  mix.Set(data, sigma_t_px, sigma_f_px, mixing);
  return Objective(data, mix, prior, tip_in_hand_m, nullptr);
}

Estimate EstimateTip(const camera::PinholeCamera& camera,
                     const std::vector<Observation>& observations, const EstimateOptions& options) {
  Estimate out;
  auto refuse = [&out](std::string reason) {
    out.usable = false;
    out.reason = std::move(reason);
    return out;
  };
  if (const std::optional<std::string> problem = camera.Check()) {
    return refuse("camera: " + *problem);
  }
  if (options.sigma_t_px && !(std::isfinite(*options.sigma_t_px) && *options.sigma_t_px > 0)) {
    return refuse("sigma_t_px = " + Num(*options.sigma_t_px) + " must be finite and > 0");
  }
  if (options.sigma_f_px && !(std::isfinite(*options.sigma_f_px) && *options.sigma_f_px > 0)) {
    return refuse("sigma_f_px = " + Num(*options.sigma_f_px) + " must be finite and > 0");
  }
  if (!(std::isfinite(options.max_sigma_t_px) && options.max_sigma_t_px > 0)) {
    return refuse("max_sigma_t_px = " + Num(options.max_sigma_t_px) + " must be finite and > 0");
  }
  if (options.mixing && !(*options.mixing >= 0 && *options.mixing < 1)) {
    return refuse("mixing = " + Num(*options.mixing) + " must be in [0, 1)");
  }
  if (const std::optional<std::string> problem = CheckPrior(options.prior)) return refuse(*problem);
  const int n = static_cast<int>(observations.size());
  if (n < options.min_observations) {
    return refuse("only " + std::to_string(n) + " observations; at least " +
                  std::to_string(options.min_observations) + " are needed");
  }
  for (int i = 0; i < n; ++i) {
    const Observation& o = observations[i];
    if (!o.detection_px.allFinite()) {
      return refuse("observation " + std::to_string(i) + ": the detection is not finite");
    }
    if (!o.camera_from_hand.rotation.coeffs().allFinite() ||
        !o.camera_from_hand.translation.allFinite()) {
      return refuse("observation " + std::to_string(i) + ": camera_from_hand is not finite");
    }
    if (!(o.camera_from_hand.rotation.norm() > 0.5)) {
      return refuse("observation " + std::to_string(i) +
                    ": camera_from_hand's quaternion is not a rotation (norm " +
                    Num(o.camera_from_hand.rotation.norm()) + ")");
    }
  }
  out.rotation_spread_deg = RotationSpreadDeg(observations);
  if (!(out.rotation_spread_deg >= options.min_rotation_spread_deg)) {
    return refuse("the hand's orientation spans only " + Num(out.rotation_spread_deg) +
                  " deg (at least " + Num(options.min_rotation_spread_deg) +
                  " needed); the tip's depth is not observable");
  }

  const Data data = MakeData(camera, observations);
  const double half_diagonal = 0.5 * std::hypot(camera.width_px, camera.height_px);
  double sigma_f = options.sigma_f_px.value_or(half_diagonal);
  const bool free_sigma = !options.sigma_t_px, free_mixing = !options.mixing;
  const bool free_sigma_f = !options.sigma_f_px && options.estimate_sigma_f;
  const double sigma_ceiling = std::max(kSigmaFloorPx, options.max_sigma_t_px);
  double sigma_t =
      options.sigma_t_px.value_or(std::clamp(kInitialSigmaPx, kSigmaFloorPx, sigma_ceiling));
  double mixing = options.mixing.value_or(kInitialMixing);
  Mixture mix;
  mix.Set(data, sigma_t, sigma_f, mixing);

  Minimiser minimiser(data, mix, options.prior, options.solver);
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& start : Starts(camera, data)) {
    Eigen::Vector3d y = start;
    const double value = minimiser.Run(&y, &out.solver_iterations);
    if (value < best) {
      best = value;
      x = y;
    }
  }

  std::vector<double> w(n);
  std::vector<Eigen::Vector2d> e(n);
  std::vector<bool> projected(n);
  auto e_step = [&] {
    for (int i = 0; i < n; ++i) {
      projected[i] = Residual(data, i, x, &e[i]);
      w[i] = projected[i]
                 ? Responsibility(mix, i, e[i].squaredNorm() * mix.inv_sigma_t * mix.inv_sigma_t)
                 : 0.0;
    }
  };
  if (free_sigma || free_mixing || free_sigma_f) {
    for (int iteration = 0; iteration < options.max_em_iterations; ++iteration) {
      e_step();
      double sum_w = 0, sum_we2 = 0, sum_outlier = 0, sum_outlier_d2 = 0;
      for (int i = 0; i < n; ++i) {
        sum_w += w[i];
        if (projected[i]) sum_we2 += w[i] * e[i].squaredNorm();
        sum_outlier += 1.0 - w[i];
        sum_outlier_d2 += (1.0 - w[i]) * data.frames[i].centre_distance2;
      }
      // sigma_f: the false detections' spread about the image centre, once there are a few of
      // them (their expected count > 2), between 3 sigma_t (at least 20 px) and the diagonal.
      const double new_sigma_f =
          free_sigma_f && sum_outlier > 2.0
              ? std::clamp(std::sqrt(sum_outlier_d2 / (2.0 * sum_outlier)),
                           std::max(kSigmaFMinPx, 3.0 * sigma_t), 2.0 * half_diagonal)
              : sigma_f;
      const double new_sigma =
          free_sigma ? std::clamp(sum_w > 0 ? std::sqrt(sum_we2 / (2.0 * sum_w)) : sigma_ceiling,
                                  kSigmaFloorPx, sigma_ceiling)
                     : sigma_t;
      const double new_mixing =
          free_mixing ? std::clamp(sum_outlier / n, kMixingMin, kMixingMax) : mixing;
      const double sigma_change = std::abs(new_sigma - sigma_t) / sigma_t;
      const double mixing_change = std::abs(new_mixing - mixing);
      const double sigma_f_change = std::abs(new_sigma_f - sigma_f) / sigma_f;
      sigma_t = new_sigma;
      mixing = new_mixing;
      sigma_f = new_sigma_f;
      mix.Set(data, sigma_t, sigma_f, mixing);
      const Eigen::Vector3d previous = x;
      minimiser.Run(&x, &out.solver_iterations);
      ++out.em_iterations;
      if (sigma_change < kEmSigmaTolerance && mixing_change < kEmMixingTolerance &&
          sigma_f_change < kEmSigmaTolerance && (x - previous).norm() < kEmPositionToleranceM) {
        break;
      }
    }
  }

  e_step();
  out.tip_in_hand_m = x;
  out.sigma_t_px = sigma_t;
  out.sigma_f_px = sigma_f;
  out.mixing = mixing;
  out.log_likelihood = -Objective(data, mix, options.prior, x, nullptr);
  out.inlier_probability = w;
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  double sum_e2 = 0;
  for (int i = 0; i < n; ++i) {
    if (w[i] > 0.5) {
      ++out.inliers;
      sum_e2 += e[i].squaredNorm();
    }
    if (!projected[i] || w[i] == 0.0) continue;
    const Frame& f = data.frames[i];
    Eigen::Matrix<double, 2, 3> j_camera;
    ProjectWithJacobian(camera, f.rotation * x + f.translation, &j_camera);
    const Eigen::Matrix<double, 2, 3> j = j_camera * f.rotation;  // d pixel / d tip in hand
    hessian += w[i] * mix.inv_sigma_t * mix.inv_sigma_t * j.transpose() * j;
  }
  out.rms_inlier_reprojection_px = out.inliers > 0 ? std::sqrt(sum_e2 / out.inliers) : 0.0;

  if (!x.allFinite() || !std::isfinite(out.log_likelihood)) {
    return refuse("the solver did not reach a finite optimum");
  }
  for (const Violation& v : Violations(options.prior, x)) {
    if (v.depth > 0) {
      return refuse("the optimum is at the prior's wall: " + Num(v.depth * 1e3) + " mm " + v.what +
                    " (the detections, the kinematics or the body model are wrong)");
    }
  }
  // EM at its limits: the detections do not single out one tip (a cluster of chance coincidences
  // among false detections reaches min_observations inliers only with sigma_t or m at a limit).
  if (free_mixing && mixing >= kMixingMax) {
    return refuse("EM puts " + Num(100 * mixing) +
                  " % of the detections down as false (its limit): the detections do not agree "
                  "on one tip");
  }
  if (free_sigma && sigma_t >= sigma_ceiling) {
    return refuse("EM's detection noise sigma_t reached its limit max_sigma_t_px = " +
                  Num(sigma_ceiling) + " px: the detections do not agree on one tip");
  }
  if (out.inliers < options.min_observations) {
    return refuse("only " + std::to_string(out.inliers) + " of " + std::to_string(n) +
                  " detections are inliers (responsibility > 0.5); at least " +
                  std::to_string(options.min_observations) + " are needed");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(hessian);
  if (!(eigen.eigenvalues()(0) > 1e-12 * eigen.eigenvalues()(2)) || !(eigen.eigenvalues()(0) > 0)) {
    return refuse("the tip is not observable: the likelihood's Hessian is singular");
  }
  out.covariance_m2 = eigen.eigenvectors() * eigen.eigenvalues().cwiseInverse().asDiagonal() *
                      eigen.eigenvectors().transpose();
  out.usable = true;
  out.reason.clear();
  return out;
}

Estimate EstimateDistalTip(const camera::PinholeCamera& camera,
                           const std::vector<Observation>& observations,
                           const EstimateOptions& options, const DistalOptions& distal,
                           Estimate* other) {
  Estimate first = EstimateTip(camera, observations, options);
  if (other) *other = Estimate{};
  if (!first.usable) return first;
  std::vector<Observation> rest;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (first.inlier_probability[i] < 0.5) {
      rest.push_back(observations[i]);
      index.push_back(i);
    }
  }
  const double n = static_cast<double>(observations.size());
  if (static_cast<int>(rest.size()) < options.min_observations ||
      static_cast<double>(rest.size()) < distal.min_share * n)
    return first;
  Estimate second = EstimateTip(camera, rest, options);
  if (!second.usable ||
      second.tip_in_hand_m.norm() <= first.tip_in_hand_m.norm() + distal.min_farther_m) {
    if (other) *other = second;
    return first;
  }
  // The farther point: its responsibilities over all observations.
  std::vector<double> p(observations.size(), 0.0);
  for (std::size_t k = 0; k < index.size(); ++k) p[index[k]] = second.inlier_probability[k];
  second.inlier_probability = std::move(p);
  if (other) *other = first;
  return second;
}

}  // namespace toolframe::tip_estimation
