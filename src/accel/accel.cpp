#include "accel/accel.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "core/clip.h"
#include "core/error.h"

namespace tressel::accel {

// ---------------------------------------------------------------------------
// Device

struct Device::State {
  std::mutex mutex;
  std::string first_error;
  std::atomic<int64_t> bytes{0}, peak{0};
};

static const char* error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
    default:
      return "error";
  }
}

static void on_embree_error(void* user, RTCError code, const char* str) {
  auto* state = static_cast<Device::State*>(user);
  std::lock_guard<std::mutex> lock(state->mutex);
  if (state->first_error.empty())
    state->first_error =
        std::string(error_name(code)) + (str ? std::string(": ") + str : std::string());
}

static bool on_embree_memory(void* user, ssize_t bytes, bool /*post*/) {
  auto* state = static_cast<Device::State*>(user);
  int64_t now = state->bytes += bytes;
  int64_t peak = state->peak.load();
  while (now > peak && !state->peak.compare_exchange_weak(peak, now)) {
  }
  return true;
}

Device::Device(int threads) : state_(std::make_unique<State>()) {
  std::string config = threads > 0 ? "threads=" + std::to_string(threads) : "";
  RTCDevice d = rtcNewDevice(config.c_str());
  if (!d)
    throw ExternalError("Embree: could not create a device (" +
                        std::string(error_name(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(d, on_embree_error, state_.get());
  rtcSetDeviceMemoryMonitorFunction(d, on_embree_memory, state_.get());
  device_ = d;
}

Device::~Device() {
  rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

int64_t Device::memory_bytes() const {
  return state_->bytes.load();
}

int64_t Device::peak_memory_bytes() const {
  return state_->peak.load();
}

void Device::check(const char* what) {
  std::lock_guard<std::mutex> lock(state_->mutex);
  if (!state_->first_error.empty()) {
    std::string msg = "Embree: " + std::string(what) + " failed: " + state_->first_error;
    state_->first_error.clear();
    throw ExternalError(msg);
  }
}

// ---------------------------------------------------------------------------
// Shared helpers

/// The one check before geometry reaches Embree, which asserts or aborts on
/// coordinates it cannot box (the readers reject such input first, with its
/// location; this catches whatever else would slip through).
static void check_coordinate_bound(const Vec3& p, float radius, const char* what, size_t i) {
  if (within_coordinate_bound(p) && std::fabs(radius) <= kMaxCoordinate) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %zu at (%g, %g, %g), radius %g", what, i, p.x, p.y, p.z,
                radius);
  throw InputError(std::string(buf) + ": beyond the coordinate bound (|x| <= " +
                   std::to_string(int(kMaxCoordinate)) + ")");
}

static void check_coordinate_bound(const TriMesh& mesh) {
  for (size_t k = 0; k < mesh.positions.size(); ++k)
    check_coordinate_bound(mesh.positions[k], 0, "head mesh: vertex", k);
}

static RTCGeometry make_triangles(RTCDevice dev, const TriMesh& mesh) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Shared buffers point at the mesh's own storage: no copy. Embree may read 16
  // bytes from the last float3, hence the padded copy for vertices.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
  if (v) std::memcpy(v, mesh.positions.data(), mesh.positions.size() * sizeof(Vec3));
  auto* i = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangles.size()));
  if (i) std::memcpy(i, mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]));
  rtcCommitGeometry(g);
  return g;
}

static void init_ray(RTCRayHit& rh, const Vec3& o, const Vec3& d, float tnear, float tfar) {
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.u = rh.hit.v = 0;
  rh.hit.Ng_x = rh.hit.Ng_y = rh.hit.Ng_z = 0;
}

static std::optional<Hit> to_hit(const RTCRayHit& rh);

/// The closest hit of one ray in `scene` (shared by the modeling and render scenes).
static std::optional<Hit> closest_hit(void* scene, const Vec3& o, const Vec3& d, float tnear,
                                      float tfar) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  init_ray(rh, o, d, tnear, tfar);
  rtcIntersect1(static_cast<RTCScene>(scene), &ctx, &rh);
  return to_hit(rh);
}

static std::optional<Hit> to_hit(const RTCRayHit& rh) {
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  Hit h;
  h.t = rh.ray.tfar;
  h.geom = rh.hit.geomID;
  h.prim = rh.hit.primID;
  h.u = rh.hit.u;
  h.v = rh.hit.v;
  h.ng = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  return h;
}

// ---------------------------------------------------------------------------
// MeshQuery

MeshQuery::MeshQuery(Device& device, const TriMesh& mesh) : device_(device), mesh_(mesh) {
  if (mesh.triangles.empty()) throw InputError("head mesh has no triangles");
  check_coordinate_bound(mesh);
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene s = rtcNewScene(dev);
  rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(s, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry g = make_triangles(dev, mesh);
  rtcAttachGeometry(s, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(s);
  scene_ = s;
  device_.check("building the head mesh query scene");
  tris_.resize(mesh.triangles.size());
  for (size_t i = 0; i < tris_.size(); ++i) {
    const auto& t = mesh.triangles[i];
    Triangle& r = tris_[i];
    r.a = mesh.positions[t[0]], r.b = mesh.positions[t[1]], r.c = mesh.positions[t[2]];
    // The computed normal's direction is off by about eps |ab| |ac| / |ab x ac|
    // (worse for a sliver), times the corners' size over the edges' (b - a loses
    // that much): the rejection widens its slack by a generous multiple of that,
    // and a triangle whose normal is that uncertain is never rejected.
    const Vec3 ab = r.b - r.a, ac = r.c - r.a;
    const Vec3 ng = glm::cross(ab, ac);
    const float l = glm::length(ng), la = glm::length(ab), lc = glm::length(ac);
    const float size = std::max({glm::length(r.a), glm::length(r.b), glm::length(r.c)});
    const float tol =
        l > 0 ? 64 * FLT_EPSILON * (la * lc / l) * (1 + size / std::min(la, lc)) : INFINITY;
    const bool usable = l > 0 && std::isfinite(l) && tol < 1e-2f;
    r.n = usable ? ng / l : Vec3(0);
    r.tol = usable ? tol : 0.0f;
  }
  Bounds3 b = mesh.bounds();
  far_ = 4.0f * glm::length(b.extent()) + 1.0f;
}

MeshQuery::~MeshQuery() {
  rtcReleaseScene(static_cast<RTCScene>(scene_));
}

std::optional<Hit> MeshQuery::intersect(const Vec3& o, const Vec3& d, float tnear,
                                        float tfar) const {
  return closest_hit(scene_, o, d, tnear, tfar);
}

std::optional<Vec3> MeshQuery::outermost_hit(const Vec3& center, const Vec3& dir) const {
  Vec3 d = glm::normalize(dir);
  Vec3 start = center + far_ * d;
  auto h = intersect(start, -d, 0.0f, far_);
  if (!h) return std::nullopt;
  // Recompute the point from the triangle's barycentrics: more accurate than org + t*dir.
  const auto& tri = mesh_.triangles[h->prim];
  const Vec3 &a = mesh_.positions[tri[0]], &b = mesh_.positions[tri[1]],
             &c = mesh_.positions[tri[2]];
  return (1 - h->u - h->v) * a + h->u * b + h->v * c;
}

struct MeshQuery::Closest {
  const MeshQuery::Triangle* tris;
  Vec3 p;
  Vec3 best{0};
  float best_d2 = INFINITY;
  uint32_t prim = 0;
};

namespace {

bool closest_callback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<MeshQuery::Closest*>(args->userPtr);
  const MeshQuery::Triangle& tri = q->tris[args->primID];
  const float r = args->query->radius;
  // The triangle lies in its plane, so it is at least the plane's distance away: one
  // beyond the radius is not an answer. The slack is far above the float error of
  // both this distance and the exact test below, so no triangle that test would
  // keep is dropped, and the answer stays the same.
  const Vec3 pa = q->p - tri.a;
  const float s = glm::dot(tri.n, pa);
  if (std::fabs(s) > r * 1.0001f +
                         (2e-6f + tri.tol) * (std::fabs(pa.x) + std::fabs(pa.y) + std::fabs(pa.z)) +
                         1e-6f * (1 + std::fabs(q->p.x) + std::fabs(q->p.y) + std::fabs(q->p.z)))
    return false;
  Vec3 cp = closest_point_on_triangle(q->p, tri.a, tri.b, tri.c);
  Vec3 d = cp - q->p;
  float d2 = glm::dot(d, d);
  // Embree visits triangles whose bounds reach the query sphere: one beyond the radius is
  // not an answer (so the radius never grows, and a capped search finds only what lies
  // within its cap). Ties go to the lower triangle id, and the radius keeps a sliver of
  // slack so that a tie is still visited: the answer does not depend on the order
  // triangles are met in (nor so on the starting radius, below).
  if (d2 > r * r) return false;
  if (d2 < q->best_d2 || (d2 == q->best_d2 && args->primID < q->prim)) {
    q->best_d2 = d2;
    q->best = cp;
    q->prim = args->primID;
    args->query->radius = std::sqrt(d2) * (1 + 1e-6f);
    return true;  // radius shrank
  }
  return false;
}

/// The last closest point found on this thread, and by which query: successive queries
/// are mostly near each other (samples along a curve, scalp vertices in order), and the
/// distance to a point known to be on the mesh bounds the search from the start.
struct ClosestHint {
  const void* owner = nullptr;
  Vec3 point{0};
};
thread_local ClosestHint t_closest_hint;
}  // namespace

bool MeshQuery::search(const Vec3& p, float radius, Closest& q) const {
  // The search starts from the distance to the last point found on this mesh where that
  // is smaller (a point on the surface, so the closest one is no farther): Embree then
  // skips every node beyond it from the start instead of narrowing down from the cap.
  // Should the hint be stale (another mesh at the same address), nothing is found within
  // it and the search reruns at the cap.
  float start = radius;
  if (t_closest_hint.owner == this)
    start = std::min(
        radius, glm::length(p - t_closest_hint.point) * (1 + 1e-5f) + 1e-6f * (1 + glm::length(p)));
  for (float r : {start, radius}) {
    RTCPointQuery pq;
    pq.x = p.x;
    pq.y = p.y;
    pq.z = p.z;
    pq.time = 0;
    pq.radius = r;
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(static_cast<RTCScene>(scene_), &pq, &ctx, closest_callback, &q);
    if (q.best_d2 < INFINITY) {
      t_closest_hint = {this, q.best};
      return true;
    }
    if (r == radius) break;
  }
  return false;
}

Vec3 MeshQuery::finish(const Closest& q, uint32_t* triangle, Vec3* normal) const {
  if (triangle) *triangle = q.prim;
  if (normal) {
    const auto& tri = mesh_.triangles[q.prim];
    const Vec3 &a = mesh_.positions[tri[0]], &b = mesh_.positions[tri[1]],
               &c = mesh_.positions[tri[2]];
    Vec3 ng = glm::cross(b - a, c - a);
    if (mesh_.normals.size() == mesh_.positions.size()) {
      // Barycentrics of the closest point, then the interpolated vertex normal.
      Vec3 v0 = b - a, v1 = c - a, v2 = q.best - a;
      float d00 = glm::dot(v0, v0), d01 = glm::dot(v0, v1), d11 = glm::dot(v1, v1);
      float d20 = glm::dot(v2, v0), d21 = glm::dot(v2, v1);
      float den = d00 * d11 - d01 * d01;
      float bv = den != 0 ? (d11 * d20 - d01 * d21) / den : 0;
      float bw = den != 0 ? (d00 * d21 - d01 * d20) / den : 0;
      Vec3 n = (1 - bv - bw) * mesh_.normals[tri[0]] + bv * mesh_.normals[tri[1]] +
               bw * mesh_.normals[tri[2]];
      if (glm::dot(n, n) > 0) ng = n;
    }
    float l = glm::length(ng);
    *normal = l > 0 ? ng / l : Vec3(0, 1, 0);
  }
  return q.best;
}

Vec3 MeshQuery::closest_point(const Vec3& p, uint32_t* triangle, Vec3* normal) const {
  Closest q{tris_.data(), p};
  search(p, INFINITY, q);
  return finish(q, triangle, normal);
}

std::optional<Vec3> MeshQuery::closest_point_within(const Vec3& p, float radius, uint32_t* triangle,
                                                    Vec3* normal) const {
  Closest q{tris_.data(), p};
  if (!search(p, radius, q)) return std::nullopt;
  return finish(q, triangle, normal);
}

float MeshQuery::signed_distance(const Vec3& p) const {
  Vec3 n;
  Vec3 cp = closest_point(p, nullptr, &n);
  float d = glm::length(p - cp);
  return glm::dot(p - cp, n) < 0 ? -d : d;
}

// ---------------------------------------------------------------------------
// RenderScene

namespace {

constexpr int kInlineHairs = 48;
constexpr int kFlatTessellation = 8;  ///< linear ribbon pieces per flat curve piece

/// Embree 3 idiom: the intersect context is the first member, so the filter can
/// cast its context pointer back to this struct.
struct ShadowContext {
  RTCIntersectContext ctx;
  const CurveSet* curves;
  const uint32_t* line_piece = nullptr;  ///< linear curves: per cone, its curve piece
  float min_transmittance;
  float running;  // product so far, only for the early-out decision
  int count = 0;
  uint32_t inline_hairs[kInlineHairs];
  std::vector<uint32_t> more;  // overflow, rarely used

  bool seen(uint32_t h) const {
    int n = std::min(count, kInlineHairs);
    for (int i = 0; i < n; ++i)
      if (inline_hairs[i] == h) return true;
    return std::find(more.begin(), more.end(), h) != more.end();
  }
  void add(uint32_t h) {
    if (count < kInlineHairs)
      inline_hairs[count] = h;
    else
      more.push_back(h);
    ++count;
  }
};

void shadow_filter(const RTCFilterFunctionNArguments* args) {
  auto* sc = reinterpret_cast<ShadowContext*>(args->context);
  if (!sc->curves) return;  // plain occlusion query: accept
  uint32_t prim = RTCHitN_primID(args->hit, args->N, 0);
  if (sc->line_piece) prim = sc->line_piece[prim];
  uint32_t hair = sc->curves->segment_hair[prim];
  if (!sc->seen(hair)) {
    sc->add(hair);
    sc->running *= 1.0f - sc->curves->hair_opacity[hair];
  }
  if (sc->running < sc->min_transmittance) return;  // accept: the ray is (nearly) blocked
  args->valid[0] = 0;                               // reject and keep looking
}

constexpr int kMaxCones = 64;  ///< cones a linear curve piece may have

/// Where the cones of a linear curve piece (control points c, radius in w) end: t[1..n]
/// (t[0] = 0, t[n] = 1), n returned, and the bound they reach in radii and pixels. A
/// chord of a cubic over [a, b] strays from it by at most (b - a)^2 / 8 times its
/// second derivative's largest length there; the derivative, 6 ((1 - t) d0 + t d1)
/// for the control points' second differences d0 and d1, is linear in t, so that
/// length is largest at a or b. Each cone is made as long as that bound allows
/// (`fixed` > 0 in the options: that many equal ones); a piece that would need more
/// than kMaxCones gets kMaxCones equal ones, and the bound says how far they stray. A
/// pixel is measured at a lower bound of the piece's distance from the eye (the control
/// points' hull holds the curve: its centroid's distance less its radius).
struct Cones {
  int n;
  float radii, pixels;
};
Vec3 d0_of(const Vec4* c) {
  return Vec3(c[0]) - 2.0f * Vec3(c[1]) + Vec3(c[2]);
}
Vec3 d1_of(const Vec4* c) {
  return Vec3(c[1]) - 2.0f * Vec3(c[2]) + Vec3(c[3]);
}
Cones cut_cones(const Vec4* c, const RenderScene::Options& o, float* t) {
  const Vec3 d0 = d0_of(c), d1 = d1_of(c);
  auto bend = [&](float x) { return 0.75f * glm::length((1 - x) * d0 + x * d1); };
  const Vec3 mid = 0.25f * (Vec3(c[0]) + Vec3(c[1]) + Vec3(c[2]) + Vec3(c[3]));
  float hull = 0;
  for (int k = 0; k < 4; ++k) hull = std::max(hull, glm::length(Vec3(c[k]) - mid));
  const float near = std::max(glm::length(mid - o.eye) - hull, 0.0f);
  const float pixel = std::max(near * o.pixel_slope, 1e-12f);
  const float r = std::max(0.5f * (c[0].w + c[3].w), 1e-12f);
  const float tol = o.linear_tolerance * pixel;
  int n = 0;
  float worst = 0;
  t[0] = 0;
  int equal = o.linear_pieces;
  if (equal <= 0) {
    float x = 0;
    while (x < 1 && n < kMaxCones) {
      // The longest stretch whose bound at its start allows it, shortened once by the
      // bound at its end: |(1 - x) d0 + x d1| is convex in x, so on the shorter stretch
      // the bound at either end is within the one used.
      const float at = bend(x);
      float h = at > 0 ? std::sqrt(tol / at) : 1.0f;
      const float m = std::max(at, bend(std::min(1.0f, x + h)));
      if (m > 0) h = std::min(h, std::sqrt(tol / m));
      x = std::min(1.0f, x + h);
      t[++n] = x;
    }
    if (x < 1) equal = kMaxCones;  // more than kMaxCones would not do: equal ones
  }
  if (equal > 0) {
    n = equal;
    for (int k = 1; k <= n; ++k) t[k] = float(k) / float(n);
  }
  t[n] = 1;
  for (int k = 0; k < n; ++k) {
    const float h = t[k + 1] - t[k];
    worst = std::max(worst, h * h * std::max(bend(t[k]), bend(t[k + 1])));
  }
  return {n, worst / r, worst / pixel};
}

}  // namespace

void RenderScene::make_lines(const CurveSet& hair) {
  // Each piece's cones are counted, a prefix sum places them; hair h's vertices start
  // at h plus its first cone (one vertex more than cones per hair), so that every
  // piece writes its own slots in parallel and the arrays are the same on any thread
  // count. A cone's piece is the curve piece it stands for.
  const size_t pieces = hair.segment_first.size();
  // The layout needs each hair's pieces in a row, hairs in order, consecutive pieces of
  // a hair sharing their joint (as render::make_curve_set makes them).
  for (size_t p = 1; p < pieces; ++p)
    if (hair.segment_hair[p] < hair.segment_hair[p - 1] ||
        (hair.segment_hair[p] == hair.segment_hair[p - 1] &&
         hair.segment_first[p] != hair.segment_first[p - 1] + 3))
      throw std::invalid_argument("RenderScene: linear curves need each hair's pieces in order");
  std::vector<size_t> first(pieces + 1, 0);
  std::vector<float> radii(pieces), pixels(pieces);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pieces, 4096), [&](const auto& range) {
    float t[kMaxCones + 1];
    for (size_t p = range.begin(); p != range.end(); ++p) {
      const Cones k = cut_cones(&hair.control[hair.segment_first[p]], options_, t);
      first[p + 1] = size_t(k.n);
      radii[p] = k.radii, pixels[p] = k.pixels;
    }
  });
  for (size_t p = 0; p < pieces; ++p) first[p + 1] += first[p];
  linear_error_ = pieces ? *std::max_element(radii.begin(), radii.end()) : 0;
  linear_error_px_ = pieces ? *std::max_element(pixels.begin(), pixels.end()) : 0;
  const size_t cones = first[pieces];
  if (cones + hair.hairs() > size_t(UINT32_MAX))
    throw InputError("hair: " + std::to_string(cones) +
                     " linear pieces, more than Embree's 32-bit indices hold (raise "
                     "render.curve_tolerance, lower render.curve_splits or the hair count)");
  line_vertices_.resize(cones + hair.hairs());
  line_first_.resize(cones);
  line_piece_.resize(cones);
  line_t0_.resize(cones);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pieces, 4096), [&](const auto& range) {
    float t[kMaxCones + 1];
    for (size_t p = range.begin(); p != range.end(); ++p) {
      const uint32_t h = hair.segment_hair[p];
      const bool last = p + 1 == pieces || hair.segment_hair[p + 1] != h;
      const Vec4* c = &hair.control[hair.segment_first[p]];
      const size_t n = size_t(cut_cones(c, options_, t).n), l0 = first[p];
      for (size_t k = 0; k <= n; ++k) {
        if (k == n && !last) break;  // the next piece's first vertex
        const float x = t[k], s = 1 - x;
        Vec4 v = s * s * s * c[0] + 3 * s * s * x * c[1] + 3 * s * x * x * c[2] + x * x * x * c[3];
        // A chord lies inside its arc, by up to h^2 / 8 of the second derivative across
        // the curve (h its parameter stretch): 2/3 of that on average. Each vertex moves
        // out by 2/3 of its cones' mean sag, so that the cones straddle the curve (the
        // hair keeps its outline: unmoved, it shrank by a fraction of the tolerance, 0.7%
        // of the coverage at 96 x 96) and the bound still holds.
        const float h0 = k > 0 ? t[k] - t[k - 1] : t[1] - t[0];
        const float h1 = k < n ? t[k + 1] - t[k] : h0;
        const Vec3 tangent = s * s * (Vec3(c[1]) - Vec3(c[0])) +
                             2 * s * x * (Vec3(c[2]) - Vec3(c[1])) +
                             x * x * (Vec3(c[3]) - Vec3(c[2]));
        Vec3 across = 6.0f * ((1 - x) * d0_of(c) + x * d1_of(c));
        const float tl = glm::dot(tangent, tangent);
        // (Where the tangent vanishes, a repeated control point, across is unknown.)
        across = tl > 0 ? across - tangent * (glm::dot(across, tangent) / tl) : Vec3(0);
        v -= Vec4(across * ((h0 * h0 + h1 * h1) / 2 / 12), 0);
        line_vertices_[l0 + k + h] = v;
        if (k == n) break;
        line_first_[l0 + k] = uint32_t(l0 + k + h);
        line_piece_[l0 + k] = uint32_t(p);
        line_t0_[l0 + k] = x;
      }
    }
  });
}

Vec4 RenderScene::cone_centre(const Hit& h) const {
  const uint32_t l = h.cone;
  const float t0 = line_t0_[l];
  const float t1 =
      l + 1 < line_piece_.size() && line_piece_[l + 1] == line_piece_[l] ? line_t0_[l + 1] : 1;
  const float u = t1 > t0 ? std::clamp((h.u - t0) / (t1 - t0), 0.0f, 1.0f) : 0.0f;
  const Vec4 a = line_vertices_[line_first_[l]], b = line_vertices_[line_first_[l] + 1];
  return a + u * (b - a);
}

RenderScene::RenderScene(Device& device, const TriMesh* head, const CurveSet* hair,
                         const Options& options)
    : device_(device), hair_(hair), options_(options) {
  if (head) check_coordinate_bound(*head);
  if (hair)
    for (size_t k = 0; k < hair->control.size(); ++k)
      check_coordinate_bound(Vec3(hair->control[k]), hair->control[k].w, "hair: control point", k);
  auto t0 = std::chrono::steady_clock::now();
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene s = rtcNewScene(dev);
  rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_MEDIUM);
  compact_ = hair && !options.linear_curves && !hair->segment_first.empty() &&
             hair->segment_first.size() >= options.compact_pieces;
  if (compact_) rtcSetSceneFlags(s, RTC_SCENE_FLAG_COMPACT);
  scene_ = s;
  if (head && !head->triangles.empty()) {
    RTCGeometry g = make_triangles(dev, *head);
    rtcAttachGeometryByID(s, g, 0);
    rtcReleaseGeometry(g);
  }
  if (hair && !hair->segment_first.empty() && options.linear_curves) {
    // Cone linear curves (capped cones, no spheres at the joints): faster to intersect
    // than round linear ones (render 10% less on the default scene), and within the
    // tolerance a joint's gap on the outside of a bend is a sliver of the fibre.
    make_lines(*hair);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_CONE_LINEAR_CURVE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                               line_vertices_.data(), 0, sizeof(Vec4), line_vertices_.size());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, line_first_.data(), 0,
                               sizeof(uint32_t), line_first_.size());
    if (options.transmittance_filter) rtcSetGeometryOccludedFilterFunction(g, shadow_filter);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 1);
    rtcReleaseGeometry(g);
  } else if (hair && !hair->segment_first.empty()) {
    RTCGeometry g = rtcNewGeometry(dev, options.flat_curves ? RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE
                                                            : RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                               hair->control.data(), 0, sizeof(Vec4), hair->control.size());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT,
                               hair->segment_first.data(), 0, sizeof(uint32_t),
                               hair->segment_first.size());
    // Embree draws a flat curve as linear ribbon pieces, 4 to a curve by default; 8 come
    // closer to the tube (against round tubes at 1024 x 1024, RMSE 0.0036 -> 0.0026) at
    // no measurable cost (docs/PERFORMANCE.md).
    if (options.flat_curves) rtcSetGeometryTessellationRate(g, float(kFlatTessellation));
    if (options.transmittance_filter) rtcSetGeometryOccludedFilterFunction(g, shadow_filter);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 1);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(s);
  device_.check("building the render scene");
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

RenderScene::~RenderScene() {
  rtcReleaseScene(static_cast<RTCScene>(scene_));
}

std::optional<Hit> RenderScene::intersect(const Vec3& o, const Vec3& d, float tnear,
                                          float tfar) const {
  std::optional<Hit> h = closest_hit(scene_, o, d, tnear, tfar);
  if (h) to_piece(*h);
  return h;
}

void RenderScene::intersect_packet(const Vec3& o, const Vec3* d, int count,
                                   std::optional<Hit>* hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (int i = 0; i < 16; ++i) {
    const bool on = i < count;
    valid[i] = on ? -1 : 0;
    const Vec3 di = on ? d[i] : Vec3(0, 0, 1);
    rh.ray.org_x[i] = o.x, rh.ray.org_y[i] = o.y, rh.ray.org_z[i] = o.z;
    rh.ray.dir_x[i] = di.x, rh.ray.dir_y[i] = di.y, rh.ray.dir_z[i] = di.z;
    rh.ray.tnear[i] = 0.0f, rh.ray.tfar[i] = INFINITY;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = unsigned(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(valid, static_cast<RTCScene>(scene_), &ctx, &rh);
  for (int i = 0; i < count; ++i) {
    if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
      hit[i] = std::nullopt;
      continue;
    }
    Hit h;
    h.t = rh.ray.tfar[i];
    h.geom = rh.hit.geomID[i];
    h.prim = rh.hit.primID[i];
    h.u = rh.hit.u[i];
    h.v = rh.hit.v[i];
    h.ng = Vec3(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
    to_piece(h);
    hit[i] = h;
  }
}

float RenderScene::transmittance(const Vec3& o, const Vec3& d, float tnear, float tfar,
                                 uint32_t skip_hair) const {
  ShadowContext sc;
  rtcInitIntersectContext(&sc.ctx);
  sc.curves = options_.transmittance_filter ? hair_ : nullptr;
  if (!line_piece_.empty()) sc.line_piece = line_piece_.data();
  sc.min_transmittance = options_.min_transmittance;
  sc.running = 1.0f;
  if (skip_hair != UINT32_MAX) sc.add(skip_hair);
  RTCRayHit rh;
  init_ray(rh, o, d, tnear, tfar);
  rtcOccluded1(static_cast<RTCScene>(scene_), &sc.ctx, &rh.ray);
  if (rh.ray.tfar < 0) return 0.0f;  // blocked by the head or by enough hair
  if (!sc.curves) return 1.0f;
  // Multiply in a fixed order (sorted hair ids): traversal order depends on the
  // BVH, and the product must not. Sorted in place (no allocation per shadow ray)
  // unless the inline set overflowed.
  auto product = [&](uint32_t* first, uint32_t* last) {
    std::sort(first, last);
    float t = 1.0f;
    for (const uint32_t* h = first; h != last; ++h)
      if (*h != skip_hair) t *= 1.0f - hair_->hair_opacity[*h];
    return t;
  };
  if (sc.more.empty()) return product(sc.inline_hairs, sc.inline_hairs + sc.count);
  sc.more.insert(sc.more.end(), sc.inline_hairs, sc.inline_hairs + kInlineHairs);
  return product(sc.more.data(), sc.more.data() + sc.more.size());
}

bool RenderScene::occluded(const Vec3& o, const Vec3& d, float tnear, float tfar) const {
  ShadowContext sc;
  rtcInitIntersectContext(&sc.ctx);
  sc.curves = nullptr;
  RTCRayHit rh;
  init_ray(rh, o, d, tnear, tfar);
  rtcOccluded1(static_cast<RTCScene>(scene_), &sc.ctx, &rh.ray);
  return rh.ray.tfar < 0;
}

}  // namespace tressel::accel

namespace tressel::accel {

// ---------------------------------------------------------------------------
// TexelScene

struct TexelScene::Geometry {
  const std::vector<Bounds3>* bounds;
  const std::vector<std::array<Vec4, 6>>* hulls;
  float margin;
};

namespace {

struct GatherContext {
  RTCIntersectContext ctx;          // first member: Embree hands this pointer back
  std::vector<TexelInterval>* out;  ///< where the stretches go
  float cone;                       ///< grow each box by cone x its distance (0: a thin ray)
  /// > 0: a windowed gather: the ray is cut to `window` past the nearest entry met so far
  float window = 0;
  float nearest = INFINITY;  ///< the nearest entry met so far (windowed gathers)
};

void texel_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* g = static_cast<const TexelScene::Geometry*>(args->geometryUserPtr);
  const Bounds3& b = (*g->bounds)[args->primID];
  RTCBounds* o = args->bounds_o;
  o->lower_x = b.lo.x, o->lower_y = b.lo.y, o->lower_z = b.lo.z;
  o->upper_x = b.hi.x, o->upper_y = b.hi.y, o->upper_z = b.hi.z;
  o->lower_x -= g->margin, o->lower_y -= g->margin, o->lower_z -= g->margin;
  o->upper_x += g->margin, o->upper_y += g->margin, o->upper_z += g->margin;
}

void texel_intersect(const RTCIntersectFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* g = static_cast<const TexelScene::Geometry*>(args->geometryUserPtr);
  auto* gc = reinterpret_cast<GatherContext*>(args->context);
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
  Vec3 o(RTCRayN_org_x(ray, args->N, 0), RTCRayN_org_y(ray, args->N, 0),
         RTCRayN_org_z(ray, args->N, 0));
  Vec3 d(RTCRayN_dir_x(ray, args->N, 0), RTCRayN_dir_y(ray, args->N, 0),
         RTCRayN_dir_z(ray, args->N, 0));
  Bounds3 b = (*g->bounds)[args->primID];
  float grow = 0;
  if (gc->cone > 0) {
    const Vec3 half = 0.5f * (b.hi - b.lo);
    grow = gc->cone * (glm::length(b.lo + half - o) + glm::length(half));
    b.lo -= Vec3(grow), b.hi += Vec3(grow);
  }
  float t0 = RTCRayN_tnear(ray, args->N, 0), t1 = RTCRayN_tfar(ray, args->N, 0);
  if (!clip_to_box(b, o, d, &t0, &t1)) return;
  // The convex hull: each plane cuts the stretch where the ray crosses it.
  if (g->hulls && !clip_to_planes((*g->hulls)[args->primID], grow, o, d, &t0, &t1)) return;
  if (gc->window > 0 && t0 < gc->nearest) {
    // A nearer entry: nothing starting a window past it is wanted, so the ray is cut
    // there (reported as a hit, so traversal shrinks the ray to it).
    gc->nearest = t0;
    const float cut = t0 + gc->window;
    if (cut < RTCRayN_tfar(ray, args->N, 0)) {
      RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
      RTCRayN_tfar(ray, args->N, 0) = cut;
      RTCHitN_primID(hit, args->N, 0) = args->primID;
      RTCHitN_geomID(hit, args->N, 0) = args->geomID;
      RTCHitN_instID(hit, args->N, 0, 0) = args->context->instID[0];
    }
  }
  // A plain gather never reports a hit: the ray's tfar stays put, so traversal visits
  // every texel.
  gc->out->push_back({args->primID, t0, t1});
}

void texel_occluded(const RTCOccludedFunctionNArguments*) {}

}  // namespace

TexelScene::TexelScene(Device& device, const std::vector<Bounds3>& bounds,
                       const std::vector<std::array<Vec4, 6>>* hulls, float margin)
    : device_(device),
      geometry_(new Geometry{&bounds, hulls && !hulls->empty() ? hulls : nullptr, margin}) {
  auto t0 = std::chrono::steady_clock::now();
  RTCDevice dev = static_cast<RTCDevice>(device.handle());
  RTCScene s = rtcNewScene(dev);
  rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_MEDIUM);
  scene_ = s;
  if (!bounds.empty()) {
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, unsigned(bounds.size()));
    rtcSetGeometryUserData(g, geometry_.get());
    rtcSetGeometryBoundsFunction(g, texel_bounds, nullptr);
    rtcSetGeometryIntersectFunction(g, texel_intersect);
    rtcSetGeometryOccludedFunction(g, texel_occluded);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 0);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(s);
  device_.check("building the texel scene");
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TexelScene::~TexelScene() {
  rtcReleaseScene(static_cast<RTCScene>(scene_));
}

namespace {

/// One traversal of the texel BVH into `out`: every stretch, or (window > 0) those up to
/// a window past the nearest entry, which goes to *nearest.
void traverse_texels(void* scene, const Vec3& o, const Vec3& d, float tnear, float tfar,
                     std::vector<TexelInterval>* out, float cone, float window = 0,
                     float* nearest = nullptr) {
  GatherContext gc;
  rtcInitIntersectContext(&gc.ctx);
  gc.out = out;
  gc.cone = cone;
  gc.window = window;
  RTCRayHit rh;
  init_ray(rh, o, d, tnear, tfar);
  rtcIntersect1(static_cast<RTCScene>(scene), &gc.ctx, &rh);
  if (nearest) *nearest = gc.nearest;
}

/// Sorts a gather by t0 (then texel id) and drops repeats.
void sort_gather(std::vector<TexelInterval>* out) {
  std::sort(out->begin(), out->end(), [](const TexelInterval& a, const TexelInterval& b) {
    return a.t0 != b.t0 ? a.t0 < b.t0 : a.texel < b.texel;
  });
  // A primitive is visited once per ray in Embree's BVH, but drop repeats should it not be.
  out->erase(std::unique(out->begin(), out->end(),
                         [](const TexelInterval& a, const TexelInterval& b) {
                           return a.texel == b.texel && a.t0 == b.t0;
                         }),
             out->end());
}

}  // namespace

void TexelScene::gather(const Vec3& o, const Vec3& d, float tnear, float tfar,
                        std::vector<TexelInterval>* out, float cone) const {
  out->clear();
  traverse_texels(scene_, o, d, tnear, tfar, out, cone);
  sort_gather(out);
}

float TexelScene::gather_window(const Vec3& o, const Vec3& d, float tnear, float tfar, float window,
                                std::vector<TexelInterval>* out, float cone) const {
  out->clear();
  float w0 = INFINITY;
  traverse_texels(scene_, o, d, tnear, tfar, out, cone, window, &w0);
  if (!(w0 < INFINITY)) {
    out->clear();
    return INFINITY;
  }
  // The ray was cut at most to w0 + window, never short of it; drop what starts past it.
  const float w1 = w0 + window;
  out->erase(std::remove_if(out->begin(), out->end(),
                            [&](const TexelInterval& iv) { return !(iv.t0 < w1); }),
             out->end());
  for (TexelInterval& iv : *out) iv.t1 = std::min(iv.t1, w1);
  sort_gather(out);
  return w0;
}

}  // namespace tressel::accel
