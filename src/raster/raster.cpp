#include "raster/raster.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <mutex>

#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"

namespace tressel::raster {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04x", v);
  return b;
}

void check_gl(const char* what) {
  GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    throw ExternalError("OpenGL: " + std::string(what) + " failed (error " + hex(e) + ")");
}

/// The EGL display of the surfaceless platform, initialized once per process and
/// kept: EGL hands back the same display on every call anyway, and terminating it
/// unloads the driver (whose few bytes of internal state would then show up as
/// leaks from an unknown module under LeakSanitizer).
EGLDisplay surfaceless_display(const char* hint) {
  static EGLDisplay display = EGL_NO_DISPLAY;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [&] {
    if (!epoxy_has_egl()) {
      failure = "OpenGL: no EGL library could be loaded";
      return;
    }
    if (!epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless") ||
        !epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_base")) {
      failure = "OpenGL: EGL lacks the surfaceless platform";
      return;
    }
    EGLDisplay d =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
      failure = "OpenGL: eglInitialize failed (EGL error " + hex(unsigned(eglGetError())) + ")";
      return;
    }
    if (!epoxy_has_egl_extension(d, "EGL_KHR_no_config_context") &&
        !epoxy_has_egl_extension(d, "EGL_MESA_configless_context")) {
      failure = "OpenGL: EGL cannot make a context without a config";
      return;
    }
    display = d;
  });
  if (display == EGL_NO_DISPLAY) throw ExternalError(failure + hint);
  return display;
}

/// A headless OpenGL 3.3 core context on EGL's surfaceless platform (no window,
/// no config, no surface; drawing goes to framebuffer objects).
class Context {
 public:
  Context() {
    const char* hint =
        " (the raster mode needs EGL with EGL_MESA_platform_surfaceless: on Debian the packages "
        "libegl1, libegl-mesa0 and libgl1-mesa-dri)";
    display_ = surfaceless_display(hint);
    if (!eglBindAPI(EGL_OPENGL_API))
      throw ExternalError("OpenGL: EGL has no desktop OpenGL (EGL error " +
                          hex(unsigned(eglGetError())) + ")" + hint);
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              3,
                              EGL_CONTEXT_MINOR_VERSION,
                              3,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                              EGL_NONE};
    context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (context_ == EGL_NO_CONTEXT)
      throw ExternalError("OpenGL: could not create a 3.3 core context (EGL error " +
                          hex(unsigned(eglGetError())) + ")" + hint);
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      eglDestroyContext(display_, context_);
      throw ExternalError("OpenGL: eglMakeCurrent failed (EGL error " +
                          hex(unsigned(eglGetError())) + ")");
    }
  }
  ~Context() {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_dir;
layout(location = 2) in vec3 a_color;
uniform mat4 u_mvp;
out vec3 v_pos;
out vec3 v_dir;
out vec3 v_color;
void main() {
  v_pos = a_pos;
  v_dir = a_dir;
  v_color = a_color;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

// Kajiya-Kay for hair (v_dir = fibre tangent), Lambert for skin (v_dir = normal), the
// same formulas as render::kajiya_kay and the ray tracer's skin, without shadows.
const char* kFragmentShader = R"(#version 330 core
in vec3 v_pos;
in vec3 v_dir;
in vec3 v_color;
uniform int u_hair;
uniform vec3 u_eye;
uniform int u_nlights;
uniform vec4 u_light[8];        // xyz: direction to a directional light, or a point light's position; w: 0 or 1
uniform vec3 u_light_color[8];  // colour times intensity
uniform vec3 u_ambient;
uniform vec3 u_spec;
uniform float u_kd;
uniform float u_ks;
uniform float u_exp;
layout(location = 0) out vec4 o_color;
layout(location = 1) out vec4 o_coverage;
void main() {
  vec3 E = normalize(v_pos - u_eye);
  vec3 Lo = u_ambient * v_color;
  vec3 T = normalize(v_dir);
  vec3 n = dot(T, E) > 0.0 ? -T : T;
  for (int i = 0; i < u_nlights; ++i) {
    vec3 L = u_light[i].xyz;
    vec3 I = u_light_color[i];
    if (u_light[i].w != 0.0) {
      vec3 d = u_light[i].xyz - v_pos;
      float d2 = max(dot(d, d), 1e-8);
      L = d * inversesqrt(d2);
      I /= d2;
    }
    if (u_hair == 1) {
      float tl = dot(T, L), te = dot(T, E);
      float stl = sqrt(max(0.0, 1.0 - tl * tl)), ste = sqrt(max(0.0, 1.0 - te * te));
      float cs = max(0.0, tl * te + stl * ste);
      Lo += I * (u_kd * stl * v_color + u_ks * pow(cs, u_exp) * u_spec);
    } else {
      Lo += I * max(dot(n, L), 0.0) * v_color;
    }
  }
  o_color = vec4(Lo, 1.0);
  o_coverage = vec4(float(u_hair), 0.0, 0.0, 1.0);
}
)";

GLuint compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw ExternalError(std::string("OpenGL: shader compile failed: ") + log);
  }
  return s;
}

GLuint link_program() {
  GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader);
  GLuint fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
  GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw ExternalError(std::string("OpenGL: program link failed: ") + log);
  }
  return p;
}

struct Vertex {
  Vec3 pos, dir, color;
};

/// One vertex array: interleaved Vertex, optionally indexed.
struct Mesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
  bool indexed = false;
  Mesh(const std::vector<Vertex>& v, const std::vector<uint32_t>* idx) {
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(Vertex)), v.data(), GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                            reinterpret_cast<const void*>(size_t(a) * sizeof(Vec3)));
    }
    if (idx) {
      glGenBuffers(1, &ibo);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx->size() * sizeof(uint32_t)), idx->data(),
                   GL_STATIC_DRAW);
      count = GLsizei(idx->size());
      indexed = true;
    } else {
      count = GLsizei(v.size());
    }
    glBindVertexArray(0);
    check_gl("uploading geometry");
  }
  ~Mesh() {
    if (ibo) glDeleteBuffers(1, &ibo);
    glDeleteBuffers(1, &vbo);
    glDeleteVertexArrays(1, &vao);
  }
  void draw() const {
    if (!count) return;
    glBindVertexArray(vao);
    if (indexed)
      glDrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
    else
      glDrawArrays(GL_TRIANGLES, 0, count);
  }
};

/// The multisampled float target (colour and hair coverage, depth) and its
/// single-sample resolve.
struct Target {
  GLuint ms_fbo = 0, rb[3] = {0, 0, 0}, fbo = 0, tex[2] = {0, 0};
  int w, h;
  Target(int width, int height, int samples) : w(width), h(height) {
    glGenFramebuffers(1, &ms_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, ms_fbo);
    glGenRenderbuffers(3, rb);
    const GLenum formats[3] = {GL_RGBA32F, GL_RGBA32F, GL_DEPTH_COMPONENT32F};
    for (int i = 0; i < 3; ++i) {
      glBindRenderbuffer(GL_RENDERBUFFER, rb[i]);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, formats[i], w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER,
                                i < 2 ? GL_COLOR_ATTACHMENT0 + i : GL_DEPTH_ATTACHMENT,
                                GL_RENDERBUFFER, rb[i]);
    }
    check_gl("creating the multisampled framebuffer");
    GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
      throw ExternalError("OpenGL: the " + std::to_string(samples) +
                          "x multisampled float framebuffer of " + std::to_string(w) + " x " +
                          std::to_string(h) + " is incomplete (" + hex(st) + ")");
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenTextures(2, tex);
    for (int i = 0; i < 2; ++i) {
      glBindTexture(GL_TEXTURE_2D, tex[i]);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D, tex[i], 0);
    }
    st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
      throw ExternalError("OpenGL: the resolve framebuffer is incomplete (" + hex(st) + ")");
    check_gl("creating the resolve framebuffer");
  }
  ~Target() {
    glDeleteTextures(2, tex);
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(3, rb);
    glDeleteFramebuffers(1, &ms_fbo);
  }
  /// Resolves the samples (box average per pixel) and reads attachment i, bottom row first.
  void read(int i, std::vector<float>* out) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, ms_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0 + i);
    GLenum draw = GL_COLOR_ATTACHMENT0 + i;
    glDrawBuffers(1, &draw);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0 + i);
    out->resize(size_t(w) * h * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, out->data());
    check_gl("reading the framebuffer");
  }
};

/// Rotation-minimizing frame by double reflection (Wang, Jüttler, Zheng, Liu 2008).
Vec3 next_frame(const Vec3& x0, const Vec3& t0, const Vec3& r0, const Vec3& x1, const Vec3& t1) {
  Vec3 v1 = x1 - x0;
  float c1 = glm::dot(v1, v1);
  if (c1 <= 0) return r0;
  Vec3 rl = r0 - (2 / c1) * glm::dot(v1, r0) * v1;
  Vec3 tl = t0 - (2 / c1) * glm::dot(v1, t0) * v1;
  Vec3 v2 = t1 - tl;
  float c2 = glm::dot(v2, v2);
  Vec3 r1 = c2 > 0 ? rl - (2 / c2) * glm::dot(v2, rl) * v2 : rl;
  r1 -= glm::dot(r1, t1) * t1;  // keep it exactly perpendicular
  float l = glm::length(r1);
  return l > 0 ? r1 / l : r0;
}

Vec3 any_perpendicular(const Vec3& t) {
  Vec3 a = std::fabs(t.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  return glm::normalize(glm::cross(t, a));
}

}  // namespace

Prism tessellate(const hair::Strands& strands, size_t h, float tolerance) {
  Prism p;
  BezierChain c = strands.chain(h);
  const int nseg = c.segments();
  const float r0 = strands.radius[strands.offset[h]],
              r1 = strands.radius[strands.offset[h + 1] - 1];
  std::vector<Vec3> centers, tangents;
  for (int s = 0; s < nseg; ++s) {
    CubicBezier seg = c.segment(s);
    // Chord error of n uniform pieces <= (1/8) max|B''| / n^2 = (3/4) M / n^2.
    float M = std::max(glm::length(seg.p[0] - 2.0f * seg.p[1] + seg.p[2]),
                       glm::length(seg.p[1] - 2.0f * seg.p[2] + seg.p[3]));
    int n = std::clamp(int(std::ceil(std::sqrt(0.75f * M / std::max(tolerance, 1e-9f)))), 1, 64);
    for (int k = (s == 0 ? 0 : 1); k <= n; ++k) {
      float u = float(k) / n;
      centers.push_back(seg.eval(u));
      Vec3 d = seg.derivative(u);
      float l = glm::length(d);
      tangents.push_back(l > 0 ? d / l : (tangents.empty() ? Vec3(0, -1, 0) : tangents.back()));
      p.params.push_back((s + u) / float(nseg));
    }
  }
  Vec3 r = any_perpendicular(tangents[0]);
  const float half = 0.78539816f;  // pi/4: mean projected width of the square = 2 r
  for (size_t k = 0; k < centers.size(); ++k) {
    if (k) r = next_frame(centers[k - 1], tangents[k - 1], r, centers[k], tangents[k]);
    Vec3 b = glm::cross(tangents[k], r);
    float radius = half * (r0 + (r1 - r0) * p.params[k]);
    for (int j = 0; j < 4; ++j) {
      float a = j == 0 || j == 3 ? 1.0f : -1.0f, bb = j < 2 ? 1.0f : -1.0f;
      p.corners.push_back(centers[k] + radius * (a * r + bb * b));
    }
    p.tangents.push_back(tangents[k]);
  }
  return p;
}

namespace {

/// The draw's vertex arrays: the hair's prisms (indexed) and the head's triangles.
struct Geometry {
  std::vector<Vertex> hair;
  std::vector<uint32_t> hair_indices;
  std::vector<Vertex> head;
  Bounds3 box;  ///< of everything drawn
};

Geometry build_geometry(const RasterInput& in, const Vec3& eye, float pixel_angle,
                        RasterStats* stats) {
  const scene::Scene& sc = *in.scene;
  Geometry g;
  std::vector<Vertex>& hv = g.hair;
  std::vector<uint32_t>& hi = g.hair_indices;
  Bounds3& box = g.box;
  const hair::Strands& st = *in.strands;
  for (size_t h = 0; h < st.size(); ++h) {
    const Vec3 root = st.points[st.offset[h]];
    // A quarter pixel where the hair is, but no finer than its own radius.
    float tol = std::max(0.25f * pixel_angle * glm::length(root - eye), st.radius[st.offset[h]]);
    Prism p = tessellate(st, h, tol);
    Vec3 color = h < st.color.size() && st.color[h].x >= 0 ? st.color[h] : sc.material.hair.color;
    const uint32_t base = uint32_t(hv.size());
    const size_t rings = p.tangents.size();
    for (size_t k = 0; k < rings; ++k)
      for (int j = 0; j < 4; ++j) {
        hv.push_back({p.corners[4 * k + j], p.tangents[k], color});
        box.extend(p.corners[4 * k + j]);
      }
    for (uint32_t k = 0; k + 1 < rings; ++k)
      for (uint32_t j = 0; j < 4; ++j) {
        uint32_t a = base + 4 * k + j, b = base + 4 * k + (j + 1) % 4;
        uint32_t c = b + 4, d = a + 4;
        hi.insert(hi.end(), {a, b, c, a, c, d});
      }
    stats->hair_rings += rings;
  }
  std::vector<Vertex>& mv = g.head;
  const TriMesh& head = *in.head;
  const bool smooth = head.normals.size() == head.positions.size();
  for (size_t t = 0; t < head.triangles.size(); ++t) {
    const auto& tri = head.triangles[t];
    Vec3 ng = glm::cross(head.positions[tri[1]] - head.positions[tri[0]],
                         head.positions[tri[2]] - head.positions[tri[0]]);
    Vec3 color = head.face_colors.empty() ? sc.material.skin.color : head.face_colors[t];
    for (int k = 0; k < 3; ++k) {
      mv.push_back({head.positions[tri[k]], smooth ? head.normals[tri[k]] : ng, color});
      box.extend(head.positions[tri[k]]);
    }
  }
  return g;
}

/// The lights, eye and Kajiya-Kay material as the shaders' uniforms.
void set_shading_uniforms(GLuint program, const scene::Scene& sc) {
  const Vec3 eye = sc.camera.position;
  auto loc = [&](const char* n) { return glGetUniformLocation(program, n); };
  const int nl = std::min<int>(8, int(sc.lights.size()));
  std::vector<float> lights(size_t(4) * 8, 0.0f), colors(size_t(3) * 8, 0.0f);
  for (int i = 0; i < nl; ++i) {
    const scene::Light& l = sc.lights[size_t(i)];
    Vec4 v = l.type == scene::LightType::directional ? Vec4(glm::normalize(l.direction), 0)
                                                     : Vec4(l.position, 1);
    Vec3 c = l.color * l.intensity;
    for (int k = 0; k < 4; ++k) lights[size_t(4 * i + k)] = v[k];
    for (int k = 0; k < 3; ++k) colors[size_t(3 * i + k)] = c[k];
  }
  glUniform1i(loc("u_nlights"), nl);
  glUniform4fv(loc("u_light"), 8, lights.data());
  glUniform3fv(loc("u_light_color"), 8, colors.data());
  glUniform3fv(loc("u_eye"), 1, glm::value_ptr(eye));
  glUniform3fv(loc("u_ambient"), 1, glm::value_ptr(sc.render.ambient));
  glUniform3fv(loc("u_spec"), 1, glm::value_ptr(sc.material.hair.specular_color));
  glUniform1f(loc("u_kd"), sc.material.hair.kd);
  glUniform1f(loc("u_ks"), sc.material.hair.ks);
  glUniform1f(loc("u_exp"), sc.material.hair.exponent);
}

/// The ray tracer's pinhole as a GL projection, near and far around the scene's box.
glm::mat4 projection(const scene::Scene& sc, const Bounds3& box, int W, int H) {
  const Vec3 eye = sc.camera.position;
  float near = INFINITY, far = 0;
  for (int k = 0; k < 8; ++k) {
    Vec3 c(k & 1 ? box.hi.x : box.lo.x, k & 2 ? box.hi.y : box.lo.y, k & 4 ? box.hi.z : box.lo.z);
    float d = glm::length(c - eye);
    far = std::max(far, d);
  }
  near = std::max(1e-3f, 0.02f * far);
  if (box.contains(eye)) near = 1e-3f;
  far = std::max(far * 1.01f, near * 2);
  return glm::perspective(radians(sc.camera.fov_y), float(W) / float(H), near, far);
}

/// Adds one pass's resolved colour (RGBA) and hair coverage to accum (5 floats a pixel,
/// top row first).
void accumulate(Target& target, std::vector<float>* pixels, std::vector<float>* accum) {
  const int W = target.w, H = target.h;
  target.read(0, pixels);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float* s = &(*pixels)[(size_t(H - 1 - y) * W + x) * 4];
      float* a = &(*accum)[(size_t(y) * W + x) * 5];
      for (int k = 0; k < 4; ++k) a[k] += s[k];
    }
  target.read(1, pixels);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      (*accum)[(size_t(y) * W + x) * 5 + 4] += (*pixels)[(size_t(H - 1 - y) * W + x) * 4];
}

}  // namespace

Image render(const RasterInput& in, RasterStats* stats_out, bool progress_enabled) {
  const scene::Scene& sc = *in.scene;
  const int W = sc.render.width, H = sc.render.height;
  RasterStats stats;
  auto t0 = Clock::now();
  Context context;
  stats.renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  stats.version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  GLint max_samples = 1, max_size = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (W > max_size || H > max_size)
    throw InputError("raster mode: " + std::to_string(W) + " x " + std::to_string(H) +
                     " is larger than this OpenGL's " + std::to_string(max_size) + " pixel limit");
  const int samples = std::clamp(std::min(sc.render.spp, int(max_samples)), 1, 64);
  stats.msaa_samples = samples;
  stats.passes = (sc.render.spp + samples - 1) / samples;
  GLuint program = link_program();
  stats.context_seconds = since(t0);

  // Geometry.
  auto t1 = Clock::now();
  const Vec3 eye = sc.camera.position;
  const float pixel_angle = 2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(H);
  check_cancel(in.cancel);
  Geometry geo = build_geometry(in, eye, pixel_angle, &stats);
  const Bounds3& box = geo.box;
  stats.triangles = geo.hair_indices.size() / 3 + geo.head.size() / 3;
  Mesh hair_mesh(geo.hair, &geo.hair_indices), head_mesh(geo.head, nullptr);
  geo.hair = {}, geo.hair_indices = {}, geo.head = {};
  stats.tessellate_seconds = since(t1);

  // Camera: the ray tracer's pinhole, with near and far planes around the scene.
  const glm::mat4 view = glm::lookAt(eye, sc.camera.look_at, sc.camera.up);
  const glm::mat4 proj0 = projection(sc, box, W, H);

  Target target(W, H, samples);
  glUseProgram(program);
  set_shading_uniforms(program, sc);
  auto loc = [&](const char* n) { return glGetUniformLocation(program, n); };
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_MULTISAMPLE);
  glDisable(GL_CULL_FACE);
  glViewport(0, 0, W, H);
  check_gl("setting up the draw");

  // Jittered passes: offsets drawn like the ray tracer's samples (stratified, then
  // warped by its tent filter), so both paths filter the image alike.
  const int P = stats.passes;
  const int grid = std::max(1, int(std::ceil(std::sqrt(double(P)))));
  Rng rng(sc.seed, 0x726173746572ull /* "raster" */, 0);
  auto tent = [](float x) { return x < 0.5f ? std::sqrt(2 * x) - 1 : 1 - std::sqrt(2 - 2 * x); };
  std::vector<float> accum(size_t(W) * H * 5, 0.0f), pixels;
  Progress progress("rasterizing", P, progress_enabled);
  auto t2 = Clock::now();
  for (int pass = 0; pass < P; ++pass) {
    check_cancel(in.cancel);
    float jx = 0, jy = 0;
    if (P > 1) {
      jx = sc.render.filter_radius * tent((pass % grid + rng.uniform()) / grid);
      jy = sc.render.filter_radius * tent((pass / grid % grid + rng.uniform()) / grid);
    }
    glm::mat4 proj = proj0;
    proj[2][0] += 2.0f * jx / float(W);  // shifts NDC x by 2 jx / W after the divide
    proj[2][1] -= 2.0f * jy / float(H);  // image y runs down, GL's up
    glm::mat4 mvp = proj * view;
    glUniformMatrix4fv(loc("u_mvp"), 1, GL_FALSE, glm::value_ptr(mvp));
    glBindFramebuffer(GL_FRAMEBUFFER, target.ms_fbo);
    const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, bufs);
    const float bg[4] = {sc.render.background.x, sc.render.background.y, sc.render.background.z, 0};
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, bg);
    glClearBufferfv(GL_COLOR, 1, zero);
    const float one = 1.0f;
    glClearBufferfv(GL_DEPTH, 0, &one);
    glUniform1i(loc("u_hair"), 0);
    head_mesh.draw();
    // Prism faces wind counter-clockwise seen from outside (corners turn about the
    // tangent): back faces can go.
    glEnable(GL_CULL_FACE);
    glUniform1i(loc("u_hair"), 1);
    hair_mesh.draw();
    glDisable(GL_CULL_FACE);
    check_gl("drawing");
    accumulate(target, &pixels, &accum);
    progress.advance();
  }
  glFinish();
  progress.finish();
  stats.draw_seconds = since(t2);
  glDeleteProgram(program);

  // The whole frame is drawn (its passes' jitter is the frame's, so a region
  // cut from it is the same pixels the full render has); a tile keeps its region.
  const scene::PixelBounds region = sc.render.region();
  Image img(region.width(), region.height(), {"R", "G", "B", "A", "coverage"});
  img.x = region.x0, img.y = region.y0, img.full_width = W, img.full_height = H;
  const int C = img.nchannels();
  for (int y = 0; y < region.height(); ++y)
    for (int x = 0; x < region.width(); ++x) {
      const float* src = &accum[(size_t(y + region.y0) * W + size_t(x + region.x0)) * C];
      float* dst = img.pixel(x, y);
      for (int c = 0; c < C; ++c) dst[c] = src[c] / float(P);
    }
  if (stats_out) *stats_out = stats;
  return img;
}

}  // namespace tressel::raster
