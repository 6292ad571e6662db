#include "toolframe/render/renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
// clang-format off
#include <GL/gl.h>
#include <GL/glext.h>
// clang-format on

#include <cmath>
#include <string>

namespace toolframe::render {
namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
layout(location = 3) in vec2 a_uv;
uniform mat4 u_camera_from_object;  // OpenCV camera frame
uniform mat3 u_normal_matrix;
uniform mat4 u_projection;          // takes OpenGL eye coordinates
out vec3 v_position;                // camera frame, metres
out vec3 v_normal;
out vec3 v_color;
out vec2 v_uv;
void main() {
  vec4 p = u_camera_from_object * vec4(a_position, 1.0);
  v_position = p.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_color = a_color;
  v_uv = a_uv;
  gl_Position = u_projection * vec4(p.x, -p.y, -p.z, 1.0);
}
)";

constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 v_position;
in vec3 v_normal;
in vec3 v_color;
in vec2 v_uv;
uniform int u_color_source;  // 0 material, 1 vertex colours, 2 texture
uniform vec3 u_diffuse;
uniform sampler2D u_texture;
uniform float u_specular;
uniform float u_shininess;
uniform vec3 u_ambient;
uniform int u_num_lights;
uniform vec4 u_lights[3];  // xyz: direction to the light (w = 0) or position (w = 1), camera frame
uniform vec3 u_light_colors[3];
uniform float u_inverse_gamma;
uniform uint u_label;
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_depth;
layout(location = 2) out uint o_label;
void main() {
  vec3 albedo = u_color_source == 1 ? v_color
              : u_color_source == 2 ? texture(u_texture, v_uv).rgb : u_diffuse;
  vec3 n = normalize(v_normal);
  vec3 to_eye = normalize(-v_position);
  if (dot(n, to_eye) < 0.0) n = -n;  // two-sided: CAD meshes have mixed windings
  vec3 c = u_ambient * albedo;
  for (int i = 0; i < u_num_lights; ++i) {
    vec3 l = u_lights[i].w == 0.0 ? normalize(u_lights[i].xyz)
                                  : normalize(u_lights[i].xyz - v_position);
    float nl = max(dot(n, l), 0.0);
    float spec = nl > 0.0 ? pow(max(dot(n, normalize(l + to_eye)), 0.0), u_shininess) : 0.0;
    c += u_light_colors[i] * (albedo * nl + vec3(u_specular * spec));
  }
  o_color = vec4(pow(clamp(c, 0.0, 1.0), vec3(u_inverse_gamma)), 1.0);
  o_depth = v_position.z;
  o_label = u_label;
}
)";

constexpr const char* kBackgroundVertexShader = R"(#version 330 core
out vec2 v_uv;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  v_uv = corner;  // the texture's t = 0 is the image's bottom row (UploadTexture flips)
  gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char* kBackgroundFragmentShader = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D u_image;
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(texture(u_image, v_uv).rgb, 1.0); }
)";

void CheckGl(const char* where) {
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) {
    throw RenderError(std::string("OpenGL error 0x") + std::to_string(error) + " in " + where);
  }
}

GLuint Compile(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    throw RenderError(std::string("shader does not compile: ") + log);
  }
  return shader;
}

GLuint Link(const char* vertex, const char* fragment) {
  const GLuint program = glCreateProgram();
  const GLuint vs = Compile(GL_VERTEX_SHADER, vertex);
  const GLuint fs = Compile(GL_FRAGMENT_SHADER, fragment);
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    throw RenderError(std::string("shader program does not link: ") + log);
  }
  return program;
}

GLuint UploadTexture(const ImageRgb8& image, bool srgb) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Row 0 of the image is its top; OpenGL's t = 0 is the first row given: flip t in the sampler
  // coordinates instead (mesh uvs have v up, so row 0 = v 1).
  std::vector<std::uint8_t> flipped(image.rgb.size());
  const std::size_t row = static_cast<std::size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y) {
    std::copy_n(
        image.rgb.begin() + static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(y)), row,
        flipped.begin() +
            static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(image.height - 1 - y)));
  }
  glTexImage2D(GL_TEXTURE_2D, 0, srgb ? GL_SRGB8 : GL_RGB8, image.width, image.height, 0, GL_RGB,
               GL_UNSIGNED_BYTE, flipped.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return texture;
}

struct GpuMesh {
  GLuint vao = 0;
  GLuint buffers[5] = {0, 0, 0, 0, 0};
  GLsizei index_count = 0;
  bool has_colors = false;
  bool has_texture = false;
  GLuint texture = 0;
};

}  // namespace

struct Renderer::Impl {
  int width = 0;
  int height = 0;
  RendererOptions options;
  OSMesaContext context = nullptr;
  std::vector<std::uint8_t> default_buffer;
  GLuint program = 0;
  GLuint background_program = 0;
  GLuint background_vao = 0;
  GLuint background_texture = 0;
  Eigen::Vector3f background_rgb = Eigen::Vector3f::Zero();
  GLuint fbo = 0;
  GLuint renderbuffers[4] = {0, 0, 0, 0};  // colour, depth (R32F), label (R16UI), z-buffer
  std::vector<GpuMesh> meshes;

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(context, default_buffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
      throw RenderError("OSMesaMakeCurrent failed");
    }
  }
};

Renderer::Renderer(int width_px, int height_px, const RendererOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (width_px <= 0 || height_px <= 0 || width_px > 8192 || height_px > 8192) {
    throw RenderError("image size " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                      " is outside 1..8192");
  }
  if (!(options.near_m > 0.0 && options.far_m > options.near_m && options.gamma > 0.0)) {
    throw RenderError("renderer options: need 0 < near < far and gamma > 0");
  }
  Impl& r = *impl_;
  r.width = width_px;
  r.height = height_px;
  r.options = options;
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            0,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
  r.context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (r.context == nullptr) {
    throw RenderError("cannot create an OSMesa OpenGL 3.3 core context (is libosmesa6 installed?)");
  }
  r.default_buffer.assign(4, 0);
  r.MakeCurrent();
  r.program = Link(kVertexShader, kFragmentShader);
  r.background_program = Link(kBackgroundVertexShader, kBackgroundFragmentShader);
  glGenVertexArrays(1, &r.background_vao);

  glGenFramebuffers(1, &r.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, r.fbo);
  glGenRenderbuffers(4, r.renderbuffers);
  const GLenum formats[4] = {GL_RGBA8, GL_R32F, GL_R16UI, GL_DEPTH_COMPONENT32F};
  const GLenum attachments[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                                 GL_DEPTH_ATTACHMENT};
  for (int i = 0; i < 4; ++i) {
    glBindRenderbuffer(GL_RENDERBUFFER, r.renderbuffers[i]);
    glRenderbufferStorage(GL_RENDERBUFFER, formats[i], width_px, height_px);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachments[i], GL_RENDERBUFFER, r.renderbuffers[i]);
  }
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw RenderError("the offscreen framebuffer is incomplete");
  }
  CheckGl("framebuffer set-up");
}

Renderer::~Renderer() {
  if (impl_ && impl_->context != nullptr) {
    try {
      impl_->MakeCurrent();
      for (GpuMesh& m : impl_->meshes) {
        glDeleteVertexArrays(1, &m.vao);
        glDeleteBuffers(5, m.buffers);
        if (m.texture != 0) glDeleteTextures(1, &m.texture);
      }
      if (impl_->background_texture != 0) glDeleteTextures(1, &impl_->background_texture);
      glDeleteRenderbuffers(4, impl_->renderbuffers);
      glDeleteFramebuffers(1, &impl_->fbo);
      glDeleteVertexArrays(1, &impl_->background_vao);
      glDeleteProgram(impl_->program);
      glDeleteProgram(impl_->background_program);
    } catch (const RenderError&) {
      // The context is destroyed below either way.
    }
    OSMesaDestroyContext(impl_->context);
  }
}

int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }

int Renderer::AddMesh(const TriangleMesh& mesh) {
  try {
    mesh.CheckValid();
  } catch (const std::invalid_argument& e) {
    throw RenderError(std::string("AddMesh: invalid mesh: ") + e.what());
  }
  if (mesh.indices.empty()) throw RenderError("AddMesh: the mesh has no triangles");
  Impl& r = *impl_;
  r.MakeCurrent();
  GpuMesh gpu;
  glGenVertexArrays(1, &gpu.vao);
  glBindVertexArray(gpu.vao);
  glGenBuffers(5, gpu.buffers);
  auto upload = [&](int slot, GLuint location, const void* data, std::size_t bytes, int size) {
    glBindBuffer(GL_ARRAY_BUFFER, gpu.buffers[slot]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_STATIC_DRAW);
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, 0, nullptr);
  };
  const std::size_t n = mesh.positions.size();
  upload(0, 0, mesh.positions.data(), n * sizeof(Eigen::Vector3f), 3);
  upload(1, 1, mesh.normals.data(), n * sizeof(Eigen::Vector3f), 3);
  gpu.has_colors = !mesh.colors.empty();
  if (gpu.has_colors) {
    upload(2, 2, mesh.colors.data(), n * sizeof(Eigen::Vector3f), 3);
  } else {
    glDisableVertexAttribArray(2);
    glVertexAttrib3f(2, 0.7f, 0.7f, 0.7f);
  }
  if (!mesh.uvs.empty()) {
    upload(3, 3, mesh.uvs.data(), n * sizeof(Eigen::Vector2f), 2);
  } else {
    glDisableVertexAttribArray(3);
    glVertexAttrib2f(3, 0.0f, 0.0f);
  }
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gpu.buffers[4]);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  gpu.index_count = static_cast<GLsizei>(mesh.indices.size());
  if (mesh.texture && !mesh.uvs.empty()) {
    gpu.texture = UploadTexture(*mesh.texture, r.options.srgb_textures);
    gpu.has_texture = true;
  }
  glBindVertexArray(0);
  CheckGl("AddMesh");
  r.meshes.push_back(gpu);
  return static_cast<int>(r.meshes.size() - 1);
}

void Renderer::SetBackground(const Eigen::Vector3f& linear_rgb) {
  Impl& r = *impl_;
  r.MakeCurrent();
  if (r.background_texture != 0) glDeleteTextures(1, &r.background_texture);
  r.background_texture = 0;
  r.background_rgb = linear_rgb;
}

void Renderer::SetBackground(const ImageRgb8& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    throw RenderError("SetBackground: image size and data disagree");
  }
  Impl& r = *impl_;
  r.MakeCurrent();
  if (r.background_texture != 0) glDeleteTextures(1, &r.background_texture);
  r.background_texture = UploadTexture(image, false);
  CheckGl("SetBackground");
}

RenderedView Renderer::Render(const Intrinsics& intrinsics, const std::vector<DrawItem>& items,
                              const Lighting& lighting) {
  Impl& r = *impl_;
  if (intrinsics.width_px != r.width || intrinsics.height_px != r.height) {
    throw RenderError("Render: the intrinsics' image size is not the renderer's");
  }
  if (lighting.lights.size() > static_cast<std::size_t>(kMaxLights)) {
    throw RenderError("Render: at most 3 lights");
  }
  r.MakeCurrent();
  glBindFramebuffer(GL_FRAMEBUFFER, r.fbo);
  glViewport(0, 0, r.width, r.height);
  const GLenum all[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glDrawBuffers(3, all);
  const float gamma_inverse = static_cast<float>(1.0 / r.options.gamma);
  const GLfloat background[4] = {std::pow(r.background_rgb.x(), gamma_inverse),
                                 std::pow(r.background_rgb.y(), gamma_inverse),
                                 std::pow(r.background_rgb.z(), gamma_inverse), 1.0f};
  const GLfloat zero_depth[4] = {0, 0, 0, 0};
  const GLuint zero_label[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, background);
  glClearBufferfv(GL_COLOR, 1, zero_depth);
  glClearBufferuiv(GL_COLOR, 2, zero_label);
  glClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
  glClear(GL_DEPTH_BUFFER_BIT);

  if (r.background_texture != 0) {  // colour only: depth and label stay "no surface"
    glDrawBuffers(1, all);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(r.background_program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, r.background_texture);
    glUniform1i(glGetUniformLocation(r.background_program, "u_image"), 0);
    glBindVertexArray(r.background_vao);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glDrawBuffers(3, all);
  }

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glUseProgram(r.program);
  const Eigen::Matrix4f projection =
      ProjectionFromIntrinsics(intrinsics, r.options.near_m, r.options.far_m).cast<float>();
  auto location = [&](const char* name) { return glGetUniformLocation(r.program, name); };
  glUniformMatrix4fv(location("u_projection"), 1, GL_FALSE, projection.data());
  glUniform3fv(location("u_ambient"), 1, lighting.ambient_rgb.data());
  glUniform1i(location("u_num_lights"), static_cast<GLint>(lighting.lights.size()));
  for (std::size_t i = 0; i < lighting.lights.size(); ++i) {
    const Light& light = lighting.lights[i];
    const Eigen::Vector3f v = light.vector_in_camera.cast<float>();
    const std::string index = "[" + std::to_string(i) + "]";
    glUniform4f(location(("u_lights" + index).c_str()), v.x(), v.y(), v.z(),
                light.directional ? 0.0f : 1.0f);
    glUniform3fv(location(("u_light_colors" + index).c_str()), 1, light.color_rgb.data());
  }
  glUniform1f(location("u_inverse_gamma"), gamma_inverse);
  glUniform1i(location("u_texture"), 0);
  for (const DrawItem& item : items) {
    if (item.mesh < 0 || item.mesh >= static_cast<int>(r.meshes.size())) {
      throw RenderError("Render: unknown mesh handle " + std::to_string(item.mesh));
    }
    const GpuMesh& mesh = r.meshes[static_cast<std::size_t>(item.mesh)];
    const Eigen::Matrix4f model = item.camera_from_object.ToMatrix().cast<float>();
    const Eigen::Matrix3f normal = item.camera_from_object.RotationMatrix().cast<float>();
    glUniformMatrix4fv(location("u_camera_from_object"), 1, GL_FALSE, model.data());
    glUniformMatrix3fv(location("u_normal_matrix"), 1, GL_FALSE, normal.data());
    const int source = item.material.use_texture && mesh.has_texture        ? 2
                       : item.material.use_vertex_colors && mesh.has_colors ? 1
                                                                            : 0;
    glUniform1i(location("u_color_source"), source);
    glUniform3fv(location("u_diffuse"), 1, item.material.diffuse_rgb.data());
    glUniform1f(location("u_specular"), item.material.specular);
    glUniform1f(location("u_shininess"), item.material.shininess);
    glUniform1ui(location("u_label"), item.label);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, mesh.texture);
    glBindVertexArray(mesh.vao);
    glDrawElements(GL_TRIANGLES, mesh.index_count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  glFinish();
  CheckGl("Render");

  RenderedView view;
  view.width = r.width;
  view.height = r.height;
  const auto pixels = static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height);
  std::vector<std::uint8_t> rgba(pixels * 4);
  std::vector<float> depth(pixels);
  std::vector<std::uint16_t> labels(pixels);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, r.width, r.height, GL_RED, GL_FLOAT, depth.data());
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glReadPixels(0, 0, r.width, r.height, GL_RED_INTEGER, GL_UNSIGNED_SHORT, labels.data());
  CheckGl("read-back");
  // OpenGL rows run bottom to top.
  view.rgb.resize(pixels * 3);
  view.depth_m.resize(pixels);
  view.labels.resize(pixels);
  const auto w = static_cast<std::size_t>(r.width);
  for (std::size_t y = 0; y < static_cast<std::size_t>(r.height); ++y) {
    const std::size_t from = (static_cast<std::size_t>(r.height) - 1 - y) * w;
    const std::size_t to = y * w;
    for (std::size_t x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) view.rgb[3 * (to + x) + c] = rgba[4 * (from + x) + c];
      view.depth_m[to + x] = depth[from + x];
      view.labels[to + x] = labels[from + x];
    }
  }
  return view;
}

Eigen::Matrix4d ProjectionFromIntrinsics(const Intrinsics& k, double near_m, double far_m) {
  const double w = k.width_px, h = k.height_px;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2.0 * k.fx_px / w;
  p(0, 2) = 1.0 - (2.0 * k.cx_px + 1.0) / w;
  p(1, 1) = 2.0 * k.fy_px / h;
  p(1, 2) = (2.0 * k.cy_px + 1.0) / h - 1.0;
  p(2, 2) = -(far_m + near_m) / (far_m - near_m);
  p(2, 3) = -2.0 * far_m * near_m / (far_m - near_m);
  p(3, 2) = -1.0;
  return p;
}

}  // namespace toolframe::render
