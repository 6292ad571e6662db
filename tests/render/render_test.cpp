// The offscreen renderer: projection convention, exact depth, exact silhouettes, labels, shading,
// textures, background, determinism.
#include <gtest/gtest.h>

#include <cmath>

#include "toolframe/render/renderer.h"

namespace toolframe::render {
namespace {

Intrinsics SmallCamera() {
  Intrinsics k;
  k.width_px = 160;
  k.height_px = 120;
  k.fx_px = 150.0;
  k.fy_px = 155.0;  // fx != fy and an off-centre principal point catch transposed conventions
  k.cx_px = 77.3;
  k.cy_px = 61.8;
  return k;
}

Eigen::Vector2d Project(const Intrinsics& k, const Eigen::Vector3d& x) {
  return {k.fx_px * x.x() / x.z() + k.cx_px, k.fy_px * x.y() / x.z() + k.cy_px};
}

std::size_t At(const RenderedView& v, int x, int y) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(v.width) +
         static_cast<std::size_t>(x);
}

TEST(Render, ProjectionMatrixPlacesPointsAtOpenCvPixels) {
  const Intrinsics k = SmallCamera();
  const Eigen::Matrix4d p = ProjectionFromIntrinsics(k, 0.1, 10.0);
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(0.1, -0.2, 1.5), Eigen::Vector3d(-0.3, 0.1, 0.7)}) {
    const Eigen::Vector4d clip = p * Eigen::Vector4d(x.x(), -x.y(), -x.z(), 1.0);
    const Eigen::Vector2d ndc = clip.head<2>() / clip.w();
    // Window coordinates (origin bottom-left, pixel centres at +0.5), then image rows from the top.
    const double u = (ndc.x() + 1.0) * 0.5 * k.width_px - 0.5;
    const double v = k.height_px - ((ndc.y() + 1.0) * 0.5 * k.height_px) - 0.5;
    const Eigen::Vector2d expected = Project(k, x);
    EXPECT_NEAR(u, expected.x(), 1e-12);  // double arithmetic of the same formula
    EXPECT_NEAR(v, expected.y(), 1e-12);
  }
}

TEST(Render, DepthOfAnObliquePlaneIsExactAtEveryPixel) {
  const Intrinsics k = SmallCamera();
  Renderer renderer(k.width_px, k.height_px);
  const int quad = renderer.AddMesh(MakeQuad(3.0, 3.0));
  const Rigid3 camera_from_plane(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                         Eigen::AngleAxisd(-0.35, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(0.05, -0.03, 1.2));
  const RenderedView view = renderer.Render(k, {{quad, camera_from_plane, {}, 7}}, {});
  const Eigen::Vector3d n = camera_from_plane.RotationMatrix().col(2);
  const Eigen::Vector3d p0 = camera_from_plane.translation;
  double worst = 0.0;
  int covered = 0;
  for (int y = 0; y < k.height_px; ++y) {
    for (int x = 0; x < k.width_px; ++x) {
      const std::size_t i = At(view, x, y);
      if (view.labels[i] == 0) continue;
      ++covered;
      const Eigen::Vector3d ray((x - k.cx_px) / k.fx_px, (y - k.cy_px) / k.fy_px, 1.0);
      const double z = n.dot(p0) / n.dot(ray);  // ray-plane intersection at the pixel centre
      worst = std::max(worst, std::abs(view.depth_m[i] - z));
    }
  }
  EXPECT_EQ(covered, k.width_px * k.height_px);  // the 3 m quad fills the view
  // Float32 interpolation of the camera-frame position at ~1.2 m (ulp 1.2e-7 m): a few ulp.
  EXPECT_LT(worst, 2e-6) << "worst depth error " << worst << " m";
  std::cout << "[ measured ] oblique plane, worst depth error " << worst << " m\n";
}

TEST(Render, SilhouetteFollowsThePixelCentres) {
  // A fronto-parallel square: a pixel is covered exactly when its centre lies inside the projected
  // square (OpenGL's rasterisation rule), so the label image is the analytic silhouette.
  const Intrinsics k = SmallCamera();
  Renderer renderer(k.width_px, k.height_px);
  const int quad = renderer.AddMesh(MakeQuad(0.2, 0.13));
  const Eigen::Vector3d centre(0.013, -0.021, 0.9);
  const RenderedView view =
      renderer.Render(k, {{quad, Rigid3(Eigen::Quaterniond::Identity(), centre), {}, 3}}, {});
  const Eigen::Vector2d lo = Project(k, centre + Eigen::Vector3d(-0.1, -0.065, 0));
  const Eigen::Vector2d hi = Project(k, centre + Eigen::Vector3d(0.1, 0.065, 0));
  int checked = 0;
  for (int y = 0; y < k.height_px; ++y) {
    for (int x = 0; x < k.width_px; ++x) {
      const double margin = std::min({x - lo.x(), hi.x() - x, y - lo.y(), hi.y() - y});
      if (std::abs(margin) < 1e-3) continue;  // centre on the edge: either side is right
      EXPECT_EQ(view.labels[At(view, x, y)], margin > 0 ? 3 : 0) << x << ", " << y;
      EXPECT_EQ(view.depth_m[At(view, x, y)], margin > 0 ? 0.9f : 0.0f) << x << ", " << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, k.width_px * k.height_px - 10);
}

TEST(Render, NearerObjectWinsTheLabelAndTheDepth) {
  const Intrinsics k = SmallCamera();
  Renderer renderer(k.width_px, k.height_px);
  const int quad = renderer.AddMesh(MakeQuad(0.4, 0.4));
  const int ball = renderer.AddMesh(MakeSphere(0.05, 32));
  const std::vector<DrawItem> items = {
      {quad, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1.0)), {}, 1},
      {ball, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0.8)), {}, 2}};
  const RenderedView view = renderer.Render(k, items, {});
  const Eigen::Vector2d c = Project(k, Eigen::Vector3d(0, 0, 0.8));
  const std::size_t centre =
      At(view, static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y())));
  EXPECT_EQ(view.labels[centre], 2);
  // The sphere's front at the pixel nearest its centre: 0.75 m, less the 32-segment facets' sag.
  EXPECT_NEAR(view.depth_m[centre], 0.75, 0.05 * (1 - std::cos(3.14159265 / 16)) + 1e-4);
  EXPECT_EQ(view.labels[At(view, 2, 2)], 0);
}

TEST(Render, LambertShadingMatchesTheFormula) {
  const Intrinsics k = SmallCamera();
  RendererOptions options;
  options.gamma = 1.0;  // linear output to compare with the formula
  Renderer renderer(k.width_px, k.height_px, options);
  const int quad = renderer.AddMesh(MakeQuad(3.0, 3.0));
  Material material;
  material.diffuse_rgb = {0.8f, 0.5f, 0.2f};
  material.specular = 0.0f;
  Lighting lighting;
  lighting.ambient_rgb = {0.1f, 0.1f, 0.1f};
  const double angle = 0.6;  // light 0.6 rad off the plane normal
  lighting.lights = {Light{Eigen::Vector3d(std::sin(angle), 0, -std::cos(angle)), true,
                           Eigen::Vector3f(0.9f, 0.9f, 0.9f)}};
  const RenderedView view = renderer.Render(
      k,
      {{quad,
        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX())),
               Eigen::Vector3d(0, 0, 1)),
        material, 1}},
      lighting);
  const float shade = 0.1f + 0.9f * static_cast<float>(std::cos(angle));
  for (int c = 0; c < 3; ++c) {
    const float expected = 255.0f * material.diffuse_rgb[c] * shade;
    // 8-bit quantisation: within one level.
    EXPECT_NEAR(view.rgb[3 * At(view, 80, 60) + static_cast<std::size_t>(c)], expected, 1.0f) << c;
  }
}

TEST(Render, TextureAndBackgroundImage) {
  const Intrinsics k = SmallCamera();
  RendererOptions options;
  options.gamma = 1.0;
  Renderer renderer(k.width_px, k.height_px, options);
  // A 2x2 texture: top-left red, top-right green, bottom-left blue, bottom-right white.
  TriangleMesh quad = MakeQuad(0.4, 0.4);
  quad.texture = ImageRgb8{2, 2, {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255}};
  const int mesh = renderer.AddMesh(quad);
  ImageRgb8 background{k.width_px, k.height_px, {}};
  background.rgb.resize(static_cast<std::size_t>(k.width_px) *
                        static_cast<std::size_t>(k.height_px) * 3);
  for (std::size_t i = 0; i < background.rgb.size(); ++i) {
    background.rgb[i] = static_cast<std::uint8_t>((i * 7) % 251);
  }
  renderer.SetBackground(background);
  Material material;
  material.specular = 0.0f;
  Lighting lighting;
  lighting.ambient_rgb = {1, 1, 1};  // unlit: the texture's own colours
  lighting.lights.clear();
  // The quad's +y is up in the texture (v up) and the camera's y points down: turn it by pi about
  // x so the texture's top is the image's top, facing the camera.
  const Rigid3 pose(
      Eigen::Quaterniond(Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX())),
      Eigen::Vector3d(0, 0, 1));
  const RenderedView view = renderer.Render(k, {{mesh, pose, material, 1}}, lighting);
  // For the pixel nearest each quadrant's texel centre: the texture's bilinear sample (GL_REPEAT,
  // texel centres at 0.25 and 0.75) at the exact uv where that pixel's ray meets the quad.
  const std::vector<Eigen::Vector3d> texel = {
      {255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
  auto sample = [&](double u, double v) {  // u right, v up; image row 0 (red, green) is v = 1
    const double s_coord = u * 2 - 0.5, t_coord = (1 - v) * 2 - 0.5;
    const double fs = s_coord - std::floor(s_coord), ft = t_coord - std::floor(t_coord);
    auto at = [&](int col, int row) {
      return texel[static_cast<std::size_t>(((row + 2) % 2) * 2 + (col + 2) % 2)];
    };
    const int c0 = static_cast<int>(std::floor(s_coord)),
              r0 = static_cast<int>(std::floor(t_coord));
    return ((1 - fs) * (1 - ft) * at(c0, r0) + fs * (1 - ft) * at(c0 + 1, r0) +
            (1 - fs) * ft * at(c0, r0 + 1) + fs * ft * at(c0 + 1, r0 + 1))
        .eval();
  };
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(-0.1, -0.1, 1), Eigen::Vector3d(0.1, -0.1, 1),
                                   Eigen::Vector3d(-0.1, 0.1, 1), Eigen::Vector3d(0.1, 0.1, 1)}) {
    const Eigen::Vector2d p = Project(k, x);
    const int px = static_cast<int>(std::lround(p.x())), py = static_cast<int>(std::lround(p.y()));
    // The pixel centre's point on the quad (z = 1), in the quad's frame: x right, y up.
    const double qx = (px - k.cx_px) / k.fx_px, qy = -(py - k.cy_px) / k.fy_px;
    const Eigen::Vector3d expected = sample(qx / 0.4 + 0.5, qy / 0.4 + 0.5);
    const std::size_t i = At(view, px, py);
    for (int c = 0; c < 3; ++c) {
      // 8-bit output and llvmpipe's 8-bit filter weights: within 2 levels.
      EXPECT_NEAR(view.rgb[3 * i + static_cast<std::size_t>(c)], expected[c], 2.0) << x.transpose();
    }
  }
  // Background pixels: the image itself (same size, sampled at texel centres), label 0, depth 0.
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{0, 0}, {159, 119}, {3, 100}}) {
    const std::size_t i = At(view, x, y);
    EXPECT_EQ(view.labels[i], 0);
    EXPECT_EQ(view.depth_m[i], 0.0f);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(view.rgb[3 * i + static_cast<std::size_t>(c)],
                  background.rgb[3 * i + static_cast<std::size_t>(c)], 1)
          << x << "," << y;
    }
  }
}

TEST(Render, TexturesAreDecodedFromSrgbUnlessToldOtherwise) {
  const Intrinsics k = SmallCamera();
  // A uniform mid-grey photo, lit by ambient 1 (its own colour) and encoded with gamma 2.2.
  TriangleMesh quad = MakeQuad(0.6, 0.6);
  quad.texture = ImageRgb8{4, 4, std::vector<std::uint8_t>(4 * 4 * 3, 128)};
  Lighting lighting;
  lighting.ambient_rgb = {1, 1, 1};
  lighting.lights.clear();
  Material material;
  material.specular = 0.0f;
  const Rigid3 pose(
      Eigen::Quaterniond(Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX())),
      Eigen::Vector3d(0, 0, 1));
  for (const bool srgb : {true, false}) {
    RendererOptions options;
    options.srgb_textures = srgb;
    Renderer renderer(k.width_px, k.height_px, options);
    const int mesh = renderer.AddMesh(quad);
    const RenderedView view = renderer.Render(k, {{mesh, pose, material, 1}}, lighting);
    const double got = view.rgb[3 * At(view, k.width_px / 2, k.height_px / 2)];
    // sRGB 128 -> linear 0.2158 -> ^(1/2.2) -> 127.1; as linear albedo 0.502 -> ^(1/2.2) -> 186.4.
    // 1.5 levels: 8-bit rounding at the texture, the shader output and llvmpipe's sRGB table.
    EXPECT_NEAR(got, srgb ? 127.1 : 186.4, 1.5) << "srgb " << srgb;
  }
}

TEST(Render, SameInputGivesTheSameBytes) {
  const Intrinsics k = SmallCamera();
  Renderer renderer(k.width_px, k.height_px);
  const int ball = renderer.AddMesh(MakeSphere(0.1, 48));
  const int box = renderer.AddMesh(MakeBox({0.1, 0.2, 0.05}));
  const std::vector<DrawItem> items = {
      {ball, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.05, 0, 1.0)), {}, 1},
      {box,
       Rigid3(Eigen::Quaterniond(0.9, 0.1, 0.3, 0.2).normalized(),
              Eigen::Vector3d(-0.1, 0.05, 0.8)),
       {},
       2}};
  const RenderedView a = renderer.Render(k, items, {});
  Renderer other(k.width_px, k.height_px);
  other.AddMesh(MakeSphere(0.1, 48));
  other.AddMesh(MakeBox({0.1, 0.2, 0.05}));
  const RenderedView b = other.Render(k, items, {});
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.depth_m, b.depth_m);
  EXPECT_EQ(a.labels, b.labels);
}

TEST(Render, BadUseIsARenderError) {
  EXPECT_THROW(Renderer(0, 10), RenderError);
  Renderer renderer(32, 24);
  Intrinsics k = SmallCamera();
  EXPECT_THROW(renderer.Render(k, {}, {}), RenderError);  // size mismatch
  k.width_px = 32;
  k.height_px = 24;
  EXPECT_THROW(renderer.Render(k, {{5, Rigid3(), {}, 1}}, {}), RenderError);  // unknown mesh
  TriangleMesh broken = MakeQuad(1, 1);
  broken.indices.push_back(99);
  EXPECT_THROW(renderer.AddMesh(broken), RenderError);
}

}  // namespace
}  // namespace toolframe::render
