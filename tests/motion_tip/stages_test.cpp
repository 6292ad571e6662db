// The stages of the motion-tip detector on synthetic images and edge lists with known answers.
#include "toolframe/motion_tip/stages.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>

namespace toolframe::motion_tip {
namespace {

// A static textured background (seeded noise, smoothed) with a bright bar pasted at `offset`.
cv::Mat1b Scene(const cv::Point& offset, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(60, 120);
  cv::Mat1b small(24, 32);
  for (uchar& v : small) v = static_cast<uchar>(grey(rng));
  cv::Mat1b img;
  cv::resize(small, img, cv::Size(320, 240), 0, 0, cv::INTER_CUBIC);
  cv::rectangle(img, cv::Rect(100 + offset.x, 80 + offset.y, 60, 14), cv::Scalar(230), cv::FILLED);
  cv::circle(img, cv::Point(160 + offset.x, 87 + offset.y), 7, cv::Scalar(230), cv::FILLED);
  return img;
}

TEST(MotionTipStages, BlockMatchingFindsTheBarsMotionAndTheStaticBackground) {
  const cv::Mat1b a = Scene({0, 0}, 7), b = Scene({6, 3}, 7);
  const EdgeImage ea = PrepareEdges(a, EdgeOptions{}), eb = PrepareEdges(b, EdgeOptions{});
  MotionOptions o;
  for (const char* method : {"block", "lk"}) {
    o.method = method;
    const std::vector<EdgeMotion> m =
        o.method == "lk" ? TrackEdges(ea, eb, o, 100000) : MatchEdges(ea, eb, o, 100000);
    ASSERT_GT(m.size(), 50u) << method;
    int bar = 0, bar_ok = 0;
    for (const EdgeMotion& e : m) {
      // Edge pixels on the bar's outline (its bright pixels are at x 100..167, y 80..94).
      const bool on_bar = a(static_cast<int>(e.px.y()), static_cast<int>(e.px.x())) > 200 ||
                          (e.px.x() > 98 && e.px.x() < 170 && e.px.y() > 78 && e.px.y() < 96);
      if (!on_bar) continue;
      ++bar;
      // The normal component of the motion is what an edge measures (the aperture problem);
      // within 1.5 px of the truth's (a pixel of quantisation plus the block's smoothing).
      const double normal = e.motion_px.dot(e.normal), truth = Eigen::Vector2d(6, 3).dot(e.normal);
      bar_ok += std::abs(normal - truth) < 1.5;
    }
    ASSERT_GT(bar, 20) << method;
    EXPECT_GT(bar_ok, 0.8 * bar) << method;  // most, not all: corners near the background blur
  }
}

TEST(MotionTipStages, AnEdgeStillAgainstTheFrameBeforeIsStatic) {
  // A static background step (dark left of x = 150, bright right) that a bar moving in from the
  // left covers in the next frame (x 140..159): against the next frame the step's block no longer
  // matches at zero, and it is matched to one of the bar's edges; against the frame before (the
  // same background, the bar elsewhere) it matches at zero, so with that frame it is static. A
  // static edge keeps only the near-zero displacements where the next frame still has its
  // gradient, and the bar has covered it: it drops out rather than carrying a false motion.
  cv::Mat1b before(200, 300, uchar(70)), a(200, 300, uchar(70)), next(200, 300, uchar(70));
  for (cv::Mat1b* m : {&before, &a, &next}) (*m)(cv::Rect(150, 0, 150, 200)).setTo(180);
  before(cv::Rect(100, 40, 20, 120)).setTo(240);  // the bar moves 20 px per frame
  a(cv::Rect(120, 40, 20, 120)).setTo(240);
  next(cv::Rect(140, 40, 20, 120)).setTo(240);
  const EdgeImage ea = PrepareEdges(a, EdgeOptions{}), en = PrepareEdges(next, EdgeOptions{});
  const cv::Mat1b smoothed_before = PrepareEdges(before, EdgeOptions{}).smoothed;
  // The step's edge pixels on the rows the bar covers in the next frame that carry a motion of
  // more than 1 px (the near-zero candidates are within 1 px).
  auto moving_step = [&](const cv::Mat1b* other) {
    int n = 0;
    for (const EdgeMotion& e : MatchEdges(ea, en, MotionOptions{}, 100000, other))
      n += std::abs(e.px.x() - 150) <= 1 && e.px.y() > 60 && e.px.y() < 140 &&
           e.motion_px.norm() > 1.0;
    return n;
  };
  EXPECT_GT(moving_step(nullptr), 40);  // most of the 79 rows' step pixels
  EXPECT_EQ(moving_step(&smoothed_before), 0);
  // The bar's own edges move against both frames and are still matched (its right edge at x 139,
  // 20 px to the right in the next frame).
  int bar = 0;
  for (const EdgeMotion& e : MatchEdges(ea, en, MotionOptions{}, 100000, &smoothed_before))
    bar += std::abs(e.px.x() - 139.5) <= 1 && std::abs(e.motion_px.x() - 20) <= 1;
  EXPECT_GT(bar, 40);
}

TEST(MotionTipStages, CovarianceIsElongatedAlongAStraightEdge) {
  cv::Mat1b a(120, 120, uchar(60)), b(120, 120, uchar(60));
  a(cv::Rect(60, 0, 60, 120)).setTo(200);  // one vertical edge, no texture along it
  b(cv::Rect(62, 0, 58, 120)).setTo(200);
  const EdgeImage ea = PrepareEdges(a, EdgeOptions{}), eb = PrepareEdges(b, EdgeOptions{});
  const std::vector<EdgeMotion> m = MatchEdges(ea, eb, MotionOptions{}, 100000);
  ASSERT_FALSE(m.empty());
  int elongated = 0, right = 0;
  for (const EdgeMotion& e : m) {
    if (e.px.y() < 30 || e.px.y() > 90) continue;
    elongated += e.covariance(1, 1) > 10 * e.covariance(0, 0);  // along y: unknown
    right += std::abs(e.motion_px.x() - 2) < 0.5;               // across: measured
  }
  EXPECT_GT(elongated, 40);
  EXPECT_GT(right, 40);
}

TEST(MotionTipStages, GlobalAffineIgnoresTheMovingTool) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 640), v(0, 480), n(-0.3, 0.3);
  Eigen::Matrix<double, 2, 3> truth;
  truth << 0.01, -0.02, 1.5, 0.015, 0.005, -0.8;
  std::vector<EdgeMotion> edges;
  for (int i = 0; i < 2000; ++i) {
    EdgeMotion e;
    e.px = {u(rng), v(rng)};
    e.covariance = Eigen::Matrix2d::Identity() * 0.1;
    e.motion_px = truth * Eigen::Vector3d(e.px.x(), e.px.y(), 1) + Eigen::Vector2d(n(rng), n(rng));
    // 35 % of the edges on a tool moving 12 px to the right.
    if (i % 20 < 7) e.motion_px += Eigen::Vector2d(12, 0);
    edges.push_back(e);
  }
  const GlobalMotion g = FitGlobalMotion(edges, MotionOptions{});
  // The model's motion at the image's corners within 0.1 px (the noise is +-0.3 px uniform over
  // 1300 inliers: the fit's error is two orders smaller; 0.1 leaves room for Tukey's bias).
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(640, 0, 1),
                                   Eigen::Vector3d(0, 480, 1), Eigen::Vector3d(640, 480, 1)}) {
    EXPECT_LT((g.affine * p - truth * p).norm(), 0.1);
  }
  EXPECT_GT(g.inliers, 1250);
  const std::vector<double> w = MotionWeights(edges, g, MotionOptions{});
  EXPECT_GT(w[0], 20.0);  // a tool edge: 12 px / sqrt(0.1) = 38 sigma
  EXPECT_LT(w[10], 3.0);  // a background edge
}

TEST(MotionTipStages, InterestOperatorFindsTheRoundEndAtItsScale) {
  // A bar of half-width 8 px ending in a semicircle centred at (200, 150), its edges moving
  // (weight 20), the rest of the scene still (weight 0): the end is the strongest candidate.
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  auto add = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& n, double weight) {
    EdgeMotion e;
    e.px = p;
    e.normal = n.normalized();
    edges.push_back(e);
    w.push_back(weight);
  };
  for (int x = 100; x <= 200; ++x) {
    add({x, 142}, {0, -1}, 20);
    add({x, 158}, {0, 1}, 20);
  }
  for (int k = 0; k <= 25; ++k) {
    const double t = -M_PI / 2 + M_PI * k / 25.0;
    add({200 + 8 * std::cos(t), 150 + 8 * std::sin(t)}, {std::cos(t), std::sin(t)}, 20);
  }
  for (int x = 0; x < 300; x += 2) add({x, 300}, {0, 1}, 0);  // a still edge does not vote
  // The raw operator (end_power 0, the paper's): the end's centre within 3 px of (200, 150) (a bin
  // of r/3 = 2.8 px at the 8.5 px scale), at the scale nearest 8 px (scales are sqrt(2) apart:
  // 6.0, 8.5, 12); the ridge between the sides responds too, but less (Fig. 5 of paper 2).
  InterestOptions raw;
  raw.end_power = 0;
  const std::vector<Candidate> r = InterestPoints(edges, w, cv::Size(400, 400), raw, 5);
  ASSERT_GE(r.size(), 2u);
  EXPECT_LT((r[0].centre_px - Eigen::Vector2d(200, 150)).norm(), 3.0) << r[0].centre_px.transpose();
  EXPECT_NEAR(r[0].scale_px, 8.5, 0.1);
  EXPECT_LT(r[1].response, 0.6 * r[0].response);
  // Its apex: r toward the arc's side, within 3 px of the end's point (208, 150).
  EXPECT_LT((r[0].px - Eigen::Vector2d(208, 150)).norm(), 3.0) << r[0].px.transpose();
  // With the end weighting (the default) the ridge is gone: every other candidate is under a
  // sixth of the end's; the end's apex within 4 px of (208, 150) (found at the 6 px scale, whose
  // 2 px bins and the arc's one-sided votes place it a little off).
  const std::vector<Candidate> c =
      InterestPoints(edges, w, cv::Size(400, 400), InterestOptions{}, 5);
  ASSERT_FALSE(c.empty());
  EXPECT_LT((c[0].px - Eigen::Vector2d(208, 150)).norm(), 4.0) << c[0].px.transpose();
  for (std::size_t i = 1; i < c.size(); ++i) EXPECT_LT(c[i].response, c[0].response / 6);
  for (std::size_t i = 1; i < c.size(); ++i) EXPECT_LE(c[i].response, c[0].response);
}

TEST(MotionTipStages, ARefusedCandidateSuppressesNothing) {
  // Two round ends of radius 8 px facing each other: a strong one centred at (200, 150) whose
  // arc (and apex, (208, 150)) is on its right, and a weaker one centred at (214, 150) whose
  // arc (apex (206, 150)) is on its left. The apexes are 2 px apart, inside each other's
  // suppression radius, so without `admit` only the strong one is kept there; when `admit`
  // refuses it (the robot's hand) the weak one is found, its centre within 3 px (a bin of r / 3
  // at the 8.5 px scale plus the crossing arcs' votes).
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  auto arc = [&](const Eigen::Vector2d& c, double start, double weight) {
    for (int k = 0; k <= 25; ++k) {
      const double t = start + M_PI * k / 25.0;
      EdgeMotion e;
      e.px = c + 8 * Eigen::Vector2d(std::cos(t), std::sin(t));
      e.normal = Eigen::Vector2d(std::cos(t), std::sin(t));
      edges.push_back(e);
      w.push_back(weight);
    }
  };
  arc({200, 150}, -M_PI / 2, 20);
  arc({214, 150}, M_PI / 2, 10);
  InterestOptions raw;
  raw.end_power = 0;
  const auto near_weak = [](const Candidate& c) {
    return (c.centre_px - Eigen::Vector2d(214, 150)).norm() < 3.0;
  };
  const std::vector<Candidate> all = InterestPoints(edges, w, cv::Size(400, 400), raw, 5);
  ASSERT_FALSE(all.empty());
  EXPECT_LT((all[0].centre_px - Eigen::Vector2d(200, 150)).norm(), 3.0)
      << all[0].centre_px.transpose();
  EXPECT_TRUE(std::none_of(all.begin(), all.end(), near_weak));
  const auto not_strong = [](const Candidate& c) {
    return (c.centre_px - Eigen::Vector2d(200, 150)).norm() > 4.0;
  };
  const std::vector<Candidate> admitted =
      InterestPoints(edges, w, cv::Size(400, 400), raw, 5, not_strong);
  ASSERT_FALSE(admitted.empty());
  EXPECT_TRUE(near_weak(admitted[0])) << admitted[0].centre_px.transpose();
}

void AddEdge(std::vector<EdgeMotion>* edges, std::vector<double>* w, const Eigen::Vector2d& px,
             const Eigen::Vector2d& normal, double weight) {
  EdgeMotion e;
  e.px = px;
  e.normal = normal.normalized();
  edges->push_back(e);
  w->push_back(weight);
}

Candidate CandidateAt(const Eigen::Vector2d& centre, const Eigen::Vector2d& apex, double scale) {
  Candidate c;
  c.centre_px = centre;
  c.px = apex;
  c.scale_px = scale;
  return c;
}

// Moving edge pixels (weight 20) of a pencil seen from the side along +x: a body of half-width 4 px
// from x = 100 to 160, then a cone narrowing to its point at (190, 150), whose last 4 px give no
// edge (a pale point, as Canny sees it). Normals point outward.
void AddPencil(std::vector<EdgeMotion>* edges, std::vector<double>* w) {
  auto add = [&](double x, double y, const Eigen::Vector2d& n) {
    AddEdge(edges, w, Eigen::Vector2d(x, y), n, 20.0);
  };
  for (int x = 100; x < 160; ++x) {
    add(x, 146, {0, -1});
    add(x, 154, {0, 1});
  }
  for (int x = 160; x <= 186; ++x) {
    const double half = 4.0 * (190 - x) / 30.0;
    add(x, 150 - half, {4.0 / 30.0, -1});
    add(x, 150 + half, {4.0 / 30.0, 1});
  }
}

TEST(MotionTipStages, EndAlongAxisCarriesAConesSidePointToItsLastEdge) {
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  AddPencil(&edges, &w);
  // The operator's candidate on the cone's upper side, 14 px short of the point, its apex pointing
  // across the pencil (as seen on the pencil sequences): scale 3 px.
  const Candidate c = CandidateAt({176, 151}, {176, 148}, 3.0);
  const Eigen::Vector2d hand(0, 150);
  const std::optional<Eigen::Vector2d> p = EndAlongAxis(edges, w, c, hand, 15.0, 3.0);
  ASSERT_TRUE(p.has_value());
  // Along the axis to the last edge, x = 186 (within 0.5 px: the edges lie on whole pixels and the
  // axis is within a degree of x); across, it keeps the candidate's offset (y 148, within 0.5 px).
  EXPECT_NEAR(p->x(), 186.0, 0.5) << p->transpose();
  EXPECT_NEAR(p->y(), 148.0, 0.5) << p->transpose();
  // At most max_extend_px: with 5 px it stops at x <= 181.
  const std::optional<Eigen::Vector2d> short_reach = EndAlongAxis(edges, w, c, hand, 5.0, 3.0);
  ASSERT_TRUE(short_reach.has_value());
  EXPECT_LE(short_reach->x(), 181.0 + 1e-9);
  // A hand on the other side turns the axis round: the point is carried back along the body, away
  // from that hand (the tool's far end is away from the hand).
  const std::optional<Eigen::Vector2d> back =
      EndAlongAxis(edges, w, c, Eigen::Vector2d(400, 150), 15.0, 3.0);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT(back->x(), c.px.x());
}

TEST(MotionTipStages, EndAlongAxisFollowsAMovingRidgeBeyondTheLastEdge) {
  // The pencil of AddPencil drawn bright (160) on grey (100): its cone a line 1 px wide near the
  // point at (190, 150), and its edges listed only up to x = 186 (the faint last pixels). In the
  // next frame the pencil has moved 6 px down; in a still copy it has not.
  cv::Mat1b grey(300, 300, uchar(100)), moved(300, 300, uchar(100));
  for (int x = 100; x <= 190; ++x) {
    const double half = x < 160 ? 4.0 : std::max(0.5, 4.0 * (190 - x) / 30.0);
    for (int y = 140; y <= 160; ++y) {
      if (std::abs(y - 150) <= half) grey(y, x) = 160;
      if (std::abs(y - 156) <= half) moved(y, x) = 160;
    }
  }
  cv::Mat1b smoothed, smoothed_moved;
  cv::GaussianBlur(grey, smoothed, cv::Size(0, 0), 1.0);
  cv::GaussianBlur(moved, smoothed_moved, cv::Size(0, 0), 1.0);
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  AddPencil(&edges, &w);
  const Candidate c = CandidateAt({176, 151}, {176, 148}, 3.0);
  RidgeOptions ridge;
  ridge.image = &smoothed;
  ridge.next = &smoothed_moved;
  const std::optional<Eigen::Vector2d> p = EndAlongAxis(edges, w, c, {0, 150}, 15.0, 3.0, ridge);
  ASSERT_TRUE(p.has_value());
  // From the last edge (x 186) on to the point: 188.5..192, the Gaussian of 1 px spreading the
  // line's end by a pixel or two; across, onto the ridge (y 150 within 1 px).
  EXPECT_GE(p->x(), 188.5) << p->transpose();
  EXPECT_LE(p->x(), 192.0) << p->transpose();
  EXPECT_NEAR(p->y(), 150.0, 1.0) << p->transpose();
  // The same ridge holding still (the next frame unchanged) is background: the point stays at
  // the last edge (x 186, y 148 as without the ridge).
  ridge.next = &smoothed;
  const std::optional<Eigen::Vector2d> still =
      EndAlongAxis(edges, w, c, {0, 150}, 15.0, 3.0, ridge);
  ASSERT_TRUE(still.has_value());
  EXPECT_NEAR(still->x(), 186.0, 0.5) << still->transpose();
}

TEST(MotionTipStages, EndAlongAxisLeavesRoundEndsAndGapsAlone) {
  // A ring of radius 8 px: its normals point every way, so there is no axis (nothing returned).
  std::vector<EdgeMotion> ring;
  std::vector<double> w;
  for (int k = 0; k < 50; ++k) {
    const double t = 2 * M_PI * k / 50.0;
    AddEdge(&ring, &w, {200 + 8 * std::cos(t), 150 + 8 * std::sin(t)}, {std::cos(t), std::sin(t)},
            20.0);
  }
  EXPECT_FALSE(EndAlongAxis(ring, w, CandidateAt({200, 150}, {206, 150}, 8.0), {0, 150}, 15.0, 3.0)
                   .has_value());
  // The pencil's point at x = 186 with a moving clutter edge on the axis from x = 191 (a
  // horizontal line, 5 px beyond): the 5 px gap is more than the chain's 3 px, so the point stops
  // at the pencil's last edge.
  std::vector<EdgeMotion> edges;
  std::vector<double> wb;
  AddPencil(&edges, &wb);
  for (int x = 191; x <= 200; ++x) AddEdge(&edges, &wb, {x, 150}, {0, 1}, 20.0);
  const Candidate t = CandidateAt({183, 150}, {184, 150}, 3.0);
  const std::optional<Eigen::Vector2d> p =
      EndAlongAxis(edges, wb, t, Eigen::Vector2d(0, 150), 15.0, 1.0);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 186.0, 0.5) << p->transpose();
  // Edges that move with the global model (weight <= 2) are no chain.
  std::vector<double> still(wb.size(), 1.0);
  EXPECT_FALSE(EndAlongAxis(edges, still, t, Eigen::Vector2d(0, 150), 15.0, 1.0).has_value());
}

// Moving edges (weight 20) of a bar along +x, half-width 10 px about y = 150, from x = 100 to a
// flat end at x = 200 (its corners at (200, 140) and (200, 160)). Normals point outward.
void AddFlatEndedBar(std::vector<EdgeMotion>* edges, std::vector<double>* w) {
  for (int x = 100; x <= 200; ++x) {
    AddEdge(edges, w, {x, 140}, {0, -1}, 20.0);
    AddEdge(edges, w, {x, 160}, {0, 1}, 20.0);
  }
  for (int y = 141; y < 160; ++y) AddEdge(edges, w, {200, y}, {1, 0}, 20.0);
}

// Every local maximum of the operator with the default options on a 400 x 300 image.
std::vector<Candidate> AllPeaks(const std::vector<EdgeMotion>& edges,
                                const std::vector<double>& w) {
  std::vector<Candidate> peaks;
  InterestPoints(edges, w, cv::Size(400, 300), InterestOptions{}, 10, {}, &peaks);
  return peaks;
}

// The smallest-scale peak whose apex lies within 4 px of `at` (the operator's corner response).
std::optional<Candidate> PeakNear(const std::vector<Candidate>& peaks, const Eigen::Vector2d& at) {
  std::optional<Candidate> best;
  for (const Candidate& k : peaks)
    if ((k.px - at).norm() < 4.0 && (!best || k.scale_px < best->scale_px)) best = k;
  return best;
}

TEST(MotionTipStages, EndOfLargerScaleCentresAFlatEndsCorner) {
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  AddFlatEndedBar(&edges, &w);
  const std::vector<Candidate> peaks = AllPeaks(edges, w);
  const std::optional<Candidate> corner = PeakNear(peaks, {200, 140});
  ASSERT_TRUE(corner.has_value());
  EXPECT_LT(corner->scale_px, 6.1);
  const std::optional<Candidate> end = EndOfLargerScale(edges, w, peaks, *corner);
  ASSERT_TRUE(end.has_value());
  // The end's middle (200, 150), within 3 px (a bin of r / 3 = 2.8 px at the 8.5 px scale, the
  // nearest to the half-width 10), found at 8.5 or 12 px.
  EXPECT_LT((end->px - Eigen::Vector2d(200, 150)).norm(), 3.0) << end->px.transpose();
  EXPECT_GE(end->scale_px, 8.4);
  EXPECT_LE(end->scale_px, 12.1);
  // Demanding more strength than the end has: nothing.
  EXPECT_FALSE(EndOfLargerScale(edges, w, peaks, *corner, 1e3).has_value());
  // Without the sides behind the end (only its last 2 px of side), no end is confirmed.
  std::vector<EdgeMotion> short_end;
  std::vector<double> ws;
  for (std::size_t i = 0; i < edges.size(); ++i)
    if (edges[i].px.x() >= 198) {
      short_end.push_back(edges[i]);
      ws.push_back(w[i]);
    }
  EXPECT_FALSE(EndOfLargerScale(short_end, ws, peaks, *corner).has_value());
}

TEST(MotionTipStages, EndOfLargerScaleTakesTheFaceNotTheWholeHead) {
  // A hammer seen side on: a handle along +x (half-width 4 px, to x = 136) under a head across
  // it, x 136-170 and y 116-184, whose face is its end at y = 116 (corners (136, 116) and
  // (170, 116)). The corner (170, 116) is on the end of two circles: the face's (17 px, apex
  // (153, 116)) and the head top's (34 px, centred (136, 150), apex (170, 150)), which touches
  // the face and the peen level with its centre, where they stop. The face is the corner's end.
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  for (int x = 100; x < 136; ++x) {
    AddEdge(&edges, &w, {x, 146}, {0, -1}, 20.0);
    AddEdge(&edges, &w, {x, 154}, {0, 1}, 20.0);
  }
  for (int y = 116; y <= 184; ++y) {
    AddEdge(&edges, &w, {170, y}, {1, 0}, 20.0);
    if (y < 146 || y > 154) AddEdge(&edges, &w, {136, y}, {-1, 0}, 20.0);
  }
  for (int x = 137; x < 170; ++x) {
    AddEdge(&edges, &w, {x, 116}, {0, -1}, 20.0);
    AddEdge(&edges, &w, {x, 184}, {0, 1}, 20.0);
  }
  const std::vector<Candidate> peaks = AllPeaks(edges, w);
  const std::optional<Candidate> corner = PeakNear(peaks, {170, 116});
  ASSERT_TRUE(corner.has_value());
  const std::optional<Candidate> end = EndOfLargerScale(edges, w, peaks, *corner);
  ASSERT_TRUE(end.has_value());
  // The face's middle (153, 116), within 4 px (a bin of r / 3 = 5.7 px at the 17 px scale).
  EXPECT_LT((end->px - Eigen::Vector2d(153, 116)).norm(), 4.0) << end->px.transpose();
}

TEST(MotionTipStages, EndOfLargerScaleLeavesAPointedEndAlone) {
  // The pencil's cone: its point has no broader end.
  std::vector<EdgeMotion> edges;
  std::vector<double> w;
  AddPencil(&edges, &w);
  const std::vector<Candidate> peaks = AllPeaks(edges, w);
  const std::optional<Candidate> point = PeakNear(peaks, {186, 150});
  ASSERT_TRUE(point.has_value());
  EXPECT_FALSE(EndOfLargerScale(edges, w, peaks, *point).has_value());
}

TEST(MotionTipStages, ColourEdgesSeeAHueTheGreyImageDoesNot) {
  // A bar of a cream hue (BGR 120, 215, 215: grey 204 by OpenCV's weights) on a light grey
  // background (200, 200, 200): 4 grey levels apart, 80 in the blue channel. The grey image's
  // gradient (at most 4 x 4 = 16 after the 3x3 Sobel) stays under Canny's low threshold of 30;
  // the colour gradients (blue: 4 x 80 = 320) find the bar's two long sides.
  cv::Mat3b colour(120, 160, cv::Vec3b(200, 200, 200));
  colour(cv::Rect(20, 50, 120, 20)).setTo(cv::Vec3b(120, 215, 215));
  cv::Mat1b grey;
  cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
  EdgeOptions grey_only;
  grey_only.colour = false;
  EXPECT_EQ(cv::countNonZero(PrepareEdges(grey, grey_only, &colour).edges), 0);
  // Without the colour image, the colour option falls back to grey.
  EXPECT_EQ(cv::countNonZero(PrepareEdges(grey, EdgeOptions{}).edges), 0);
  const EdgeImage e = PrepareEdges(grey, EdgeOptions{}, &colour);
  // Both long sides (rows 49-50 and 69-70 for a 1 px blur) along the bar's 100 inner columns.
  int top = 0, bottom = 0;
  for (int x = 30; x < 130; ++x) {
    top += e.edges(49, x) || e.edges(50, x);
    bottom += e.edges(69, x) || e.edges(70, x);
  }
  EXPECT_EQ(top, 100);
  EXPECT_EQ(bottom, 100);
  // The gradient is the blue channel's: at the top side it points up, out of the bar (blue is
  // 200 above, 120 inside).
  EXPECT_LT(e.dy(50, 80) + e.dy(49, 80), 0);
}

TEST(MotionTipStages, NoMotionNoCandidate) {
  const cv::Mat1b a = Scene({0, 0}, 3);
  const EdgeImage e = PrepareEdges(a, EdgeOptions{});
  std::vector<EdgeMotion> m = MatchEdges(e, e, MotionOptions{}, 100000);
  ASSERT_FALSE(m.empty());
  for (const EdgeMotion& x : m) EXPECT_EQ(x.motion_px, Eigen::Vector2d::Zero());
  const GlobalMotion g = FitGlobalMotion(m, MotionOptions{});
  const std::vector<double> w = MotionWeights(m, g, MotionOptions{});
  EXPECT_TRUE(InterestPoints(m, w, a.size(), InterestOptions{}, 10).empty());
}

}  // namespace
}  // namespace toolframe::motion_tip
