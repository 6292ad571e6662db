// Offscreen OpenGL rendering through Mesa's OSMesa (llvmpipe): no display, no GPU needed.
// Per view: colour (8-bit RGB), metric depth (camera z in metres, computed per fragment in the
// shader and stored as float, so it is exact to float rounding, not quantised by a depth buffer)
// and an instance-label image. GL headers stay in renderer.cpp.
//
// Cameras are pinhole (OpenCV convention: x right, y down, z forward, pixel (0, 0) the centre of
// the top-left pixel); lens distortion is applied afterwards by warping the images (synth).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/render/mesh.h"

namespace toolframe::render {

// No OpenGL context could be made, a shader failed, or GL reported an error: the reason in words.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Intrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0, fy_px = 525.0;
  double cx_px = 319.5, cy_px = 239.5;
};

struct Material {
  Eigen::Vector3f diffuse_rgb{0.7f, 0.7f, 0.7f};  // linear RGB albedo, used without vertex colours
  float specular = 0.15f;                         // Blinn-Phong specular weight
  float shininess = 32.0f;                        // Blinn-Phong exponent
  bool use_vertex_colors = true;                  // when the mesh has colours
  bool use_texture = true;                        // when the mesh has a texture and uvs
};

struct Light {
  // In the camera frame: a direction towards the light (directional) or a position (point).
  Eigen::Vector3d vector_in_camera = Eigen::Vector3d(0.3, -0.5, -1.0);
  bool directional = true;
  Eigen::Vector3f color_rgb{0.8f, 0.8f, 0.8f};  // linear radiance scale (no distance falloff)
};

struct Lighting {
  Eigen::Vector3f ambient_rgb{0.25f, 0.25f, 0.25f};
  std::vector<Light> lights = {Light{}};  // 0 to kMaxLights
};

inline constexpr int kMaxLights = 3;

// One object to draw: a mesh added with Renderer::AddMesh, its pose, material and label.
struct DrawItem {
  int mesh = -1;
  Rigid3 camera_from_object;
  Material material;
  std::uint16_t label = 1;  // written to the label image; 0 is the background
};

struct RenderedView {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;      // width * height * 3, rows top to bottom
  std::vector<float> depth_m;         // camera z of the nearest surface; 0 where none
  std::vector<std::uint16_t> labels;  // label of the nearest surface; 0 where none
};

struct RendererOptions {
  double near_m = 0.02;  // clipping planes
  double far_m = 20.0;
  // Colour encoding: the shader's linear result raised to 1/gamma (2.2: a display-like image;
  // 1.0: linear). The sensor model adds its own response on top.
  double gamma = 2.2;
  // Mesh textures are sRGB-encoded images (photos, glTF base colours): decoded to linear albedo
  // before shading and filtering (GL_SRGB8), so that a lit photo keeps its tones. false: texels
  // are linear albedo as given. The background image is never decoded (it is shown as is).
  bool srgb_textures = true;
};

// One OpenGL context and its framebuffer of a fixed size. Not thread-safe: use it from one thread
// (it makes its context current on that thread at every call).
class Renderer {
 public:
  // Throws RenderError when no context can be made (e.g. no Mesa).
  Renderer(int width_px, int height_px, const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads a mesh (CheckValid first); returns its handle for DrawItem::mesh.
  int AddMesh(const TriangleMesh& mesh);
  // Background drawn behind everything: a colour, or an image stretched over the view.
  void SetBackground(const Eigen::Vector3f& linear_rgb);
  void SetBackground(const ImageRgb8& image);

  // Renders `items` seen through `intrinsics` (its size must be the renderer's).
  RenderedView Render(const Intrinsics& intrinsics, const std::vector<DrawItem>& items,
                      const Lighting& lighting);

  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The OpenGL projection matrix (taking OpenGL eye coordinates: x right, y up, z backwards) that
// places the point (X, Y, Z) of the OpenCV camera frame at pixel (fx X / Z + cx, fy Y / Z + cy).
Eigen::Matrix4d ProjectionFromIntrinsics(const Intrinsics& intrinsics, double near_m, double far_m);

}  // namespace toolframe::render
