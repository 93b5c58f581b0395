#include "render/chiang.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"

namespace tressel::render {

namespace {

constexpr double kPi = 3.14159265358979323846;

float safe_sqrt(float x) {
  return std::sqrt(std::max(0.0f, x));
}
float sqr(float x) {
  return x * x;
}

/// log of the modified Bessel function I0(x), x >= 0.
double log_i0(double x) {
  if (x > 12) return x + 0.5 * (std::log(1 / (2 * kPi * x)) + 1 / (8 * x));
  // I0(x) = sum_k (x^2 / 4)^k / (k!)^2
  const double q = x * x / 4;
  double term = 1, sum = 1;
  for (int k = 1; k < 64 && term > 1e-16 * sum; ++k) {
    term *= q / (double(k) * double(k));
    sum += term;
  }
  return std::log(sum);
}

/// d'Eon et al.'s longitudinal term, normalized over theta_i with measure cos:
/// exp(-sin_i sin_o / v) I0(cos_i cos_o / v) / (2 v sinh(1 / v)), in logs so that a
/// small variance neither overflows nor loses the peak.
float longitudinal(float cos_i, float sin_i, float cos_o, float sin_o, float v) {
  const double a = double(cos_i) * cos_o / v, b = double(sin_i) * sin_o / v;
  const double log_norm = std::log(double(v)) + 1.0 / v + std::log1p(-std::exp(-2.0 / v));
  return float(std::exp(log_i0(a) - b - log_norm));
}

float logistic(float x, float s) {
  x = std::fabs(x);
  const float e = std::exp(-x / s);
  return e / (s * sqr(1 + e));
}
float logistic_cdf(float x, float s) {
  return 1 / (1 + std::exp(-x / s));
}

/// The logistic restricted to [-pi, pi] and renormalized there.
float trimmed_logistic(float x, float s) {
  const float pi = float(kPi);
  return logistic(x, s) / (logistic_cdf(pi, s) - logistic_cdf(-pi, s));
}
float sample_trimmed_logistic(float u, float s) {
  const float pi = float(kPi);
  const float lo = logistic_cdf(-pi, s), k = logistic_cdf(pi, s) - lo;
  const float x = -s * std::log(1 / (u * k + lo) - 1);
  return std::clamp(x, -pi, pi);
}

/// Unpolarized Fresnel reflectance of a dielectric of relative index eta.
float fresnel(float cos_i, float eta) {
  cos_i = std::clamp(cos_i, 0.0f, 1.0f);
  const float sin_t2 = (1 - cos_i * cos_i) / (eta * eta);
  if (sin_t2 >= 1) return 1;
  const float cos_t = safe_sqrt(1 - sin_t2);
  const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return 0.5f * (rs * rs + rp * rp);
}

float wrap_pi(float x) {
  const float pi = float(kPi), two_pi = float(2 * kPi);
  x = std::fmod(x, two_pi);
  if (x > pi) x -= two_pi;
  if (x < -pi) x += two_pi;
  return x;
}

/// What every lobe needs about wo and h.
struct Outgoing {
  float sin_o, cos_o, phi_o, gamma_o, gamma_t;
  Vec3 a[kChiangLobes];  ///< A_p
};

Outgoing outgoing(const Chiang& m, float h, const Vec3& wo) {
  Outgoing o;
  o.sin_o = std::clamp(wo.x, -1.0f, 1.0f);
  o.cos_o = std::max(safe_sqrt(1 - o.sin_o * o.sin_o), 1e-6f);
  o.phi_o = std::atan2(wo.z, wo.y);
  h = std::clamp(h, -1.0f, 1.0f);
  o.gamma_o = std::asin(h);
  // The refracted ray: its longitudinal angle, and its azimuthal one through the
  // modified index of the normal-plane projection (Bravais).
  const float sin_t = o.sin_o / m.eta, cos_t = safe_sqrt(1 - sin_t * sin_t);
  const float eta_p = safe_sqrt(m.eta * m.eta - o.sin_o * o.sin_o) / o.cos_o;
  const float sin_gt = h / eta_p, cos_gt = safe_sqrt(1 - sin_gt * sin_gt);
  o.gamma_t = std::asin(std::clamp(sin_gt, -1.0f, 1.0f));
  const Vec3 T = glm::exp(-m.sigma_a * (2 * cos_gt / std::max(cos_t, 1e-6f)));
  const float f = fresnel(o.cos_o * safe_sqrt(1 - h * h), m.eta);
  o.a[0] = Vec3(f);
  o.a[1] = sqr(1 - f) * T;
  o.a[2] = o.a[1] * f * T;
  o.a[3] = o.a[2] * f * T / (Vec3(1) - f * T);
  return o;
}

/// sin and |cos| of theta_o turned by lobe p's cuticle tilt: -2 alpha for R,
/// +alpha for TT, +4 alpha for TRT, none for the residual.
void tilted(const Chiang& m, int p, float sin_o, float cos_o, float* s, float* c) {
  if (p == 0) {
    *s = sin_o * m.cos_tilt[1] - cos_o * m.sin_tilt[1];
    *c = cos_o * m.cos_tilt[1] + sin_o * m.sin_tilt[1];
  } else if (p == 1) {
    *s = sin_o * m.cos_tilt[0] + cos_o * m.sin_tilt[0];
    *c = cos_o * m.cos_tilt[0] - sin_o * m.sin_tilt[0];
  } else if (p == 2) {
    *s = sin_o * m.cos_tilt[2] + cos_o * m.sin_tilt[2];
    *c = cos_o * m.cos_tilt[2] - sin_o * m.sin_tilt[2];
  } else {
    *s = sin_o, *c = cos_o;
  }
  *c = std::fabs(*c);
}

/// M_p N_p of lobe p for wi (the product without A_p).
float lobe_shape(const Chiang& m, const Outgoing& o, int p, const Vec3& wi) {
  const float sin_i = std::clamp(wi.x, -1.0f, 1.0f), cos_i = safe_sqrt(1 - sin_i * sin_i);
  float s, c;
  tilted(m, p, o.sin_o, o.cos_o, &s, &c);
  const float mp = longitudinal(cos_i, sin_i, c, s, m.v[p]);
  if (p == 3) return mp / float(2 * kPi);
  const float dphi = std::atan2(wi.z, wi.y) - o.phi_o;
  const float phi_p = 2 * p * o.gamma_t - 2 * o.gamma_o + p * float(kPi);
  return mp * trimmed_logistic(wrap_pi(dphi - phi_p), m.s);
}

/// Each lobe's probability: its share of the luminance of A_p.
void lobe_pdf(const Outgoing& o, float pdf[kChiangLobes]) {
  float sum = 0;
  for (int p = 0; p < kChiangLobes; ++p) {
    pdf[p] = glm::dot(o.a[p], Vec3(0.2126f, 0.7152f, 0.0722f));
    sum += pdf[p];
  }
  for (int p = 0; p < kChiangLobes; ++p) pdf[p] = sum > 0 ? pdf[p] / sum : 0.25f;
}

}  // namespace

Chiang chiang_material(float eta, float beta_m, float beta_n, float alpha_deg,
                       const Vec3& sigma_a) {
  Chiang m;
  m.eta = eta;
  m.sigma_a = sigma_a;
  const float v0 = sqr(0.726f * beta_m + 0.812f * beta_m * beta_m + 3.7f * std::pow(beta_m, 20.0f));
  m.v[0] = v0, m.v[1] = 0.25f * v0, m.v[2] = 4 * v0, m.v[3] = 4 * v0;
  m.s = std::sqrt(float(kPi) / 8) *
        (0.265f * beta_n + 1.194f * beta_n * beta_n + 5.372f * std::pow(beta_n, 22.0f));
  const double a = double(alpha_deg) * kPi / 180;
  for (int k = 0; k < 3; ++k)
    m.sin_tilt[k] = float(std::sin(a * (1 << k))), m.cos_tilt[k] = float(std::cos(a * (1 << k)));
  return m;
}

Vec3 sigma_a_from_melanin(float eumelanin, float pheomelanin) {
  return eumelanin * Vec3(0.419f, 0.697f, 1.37f) + pheomelanin * Vec3(0.187f, 0.4f, 1.05f);
}

Vec3 sigma_a_from_reflectance(const Vec3& c, float beta_n) {
  const float b = beta_n;
  const float d = 5.969f - 0.215f * b + 2.532f * b * b - 10.73f * std::pow(b, 3.0f) +
                  5.574f * std::pow(b, 4.0f) + 0.245f * std::pow(b, 5.0f);
  Vec3 out;
  for (int k = 0; k < 3; ++k) out[k] = sqr(std::log(std::clamp(c[k], 1e-4f, 1.0f)) / d);
  return out;
}

Vec3 chiang_sigma_a(const scene::ChiangHair& c) {
  switch (c.absorption) {
    case scene::Absorption::sigma_a:
      return c.sigma_a;
    case scene::Absorption::reflectance:
      return sigma_a_from_reflectance(c.reflectance, c.beta_n);
    default:
      return sigma_a_from_melanin(c.eumelanin, c.pheomelanin);
  }
}

Chiang chiang_material(const scene::ChiangHair& c) {
  return chiang_material(c.eta, c.beta_m, c.beta_n, c.alpha, chiang_sigma_a(c));
}

Vec3 chiang_albedo(const Chiang& m) {
  Rng rng(0x616c6265646full /* "albedo" */);
  const int n = 64;  // strata of h, times 64 samples each
  Vec3 sum(0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const float h = -1 + 2 * (i + rng.uniform()) / n;
      const float z = -1 + 2 * (j + rng.uniform()) / n, phi = float(2 * kPi) * rng.uniform();
      const float r = safe_sqrt(1 - z * z);
      const Vec3 wo(z, r * std::cos(phi), r * std::sin(phi));
      const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
      const ChiangSample s = chiang_sample(m, h, wo, u);
      if (s.pdf > 0) sum += s.weight;
    }
  return sum / float(n * n);
}

void chiang_lobes(const Chiang& m, float h, const Vec3& wo, const Vec3& wi,
                  Vec3 lobes[kChiangLobes]) {
  const Outgoing o = outgoing(m, h, wo);
  for (int p = 0; p < kChiangLobes; ++p) lobes[p] = o.a[p] * lobe_shape(m, o, p, wi);
}

Vec3 chiang_f(const Chiang& m, float h, const Vec3& wo, const Vec3& wi) {
  Vec3 l[kChiangLobes];
  chiang_lobes(m, h, wo, wi, l);
  return l[0] + l[1] + l[2] + l[3];
}

float chiang_pdf(const Chiang& m, float h, const Vec3& wo, const Vec3& wi) {
  const Outgoing o = outgoing(m, h, wo);
  float w[kChiangLobes];
  lobe_pdf(o, w);
  float pdf = 0;
  for (int p = 0; p < kChiangLobes; ++p) pdf += w[p] * lobe_shape(m, o, p, wi);
  return pdf;
}

ChiangSample chiang_sample(const Chiang& m, float h, const Vec3& wo, const float u[4]) {
  const Outgoing o = outgoing(m, h, wo);
  float w[kChiangLobes];
  lobe_pdf(o, w);
  // The lobe from u[0], which is then stretched back to [0, 1) for the azimuth.
  int p = 0;
  float u0 = u[0];
  while (p < kChiangLobes - 1 && u0 >= w[p]) u0 -= w[p++];
  u0 = std::clamp(w[p] > 0 ? u0 / w[p] : 0.5f, 0.0f, 1.0f - 1e-7f);
  // theta_i: d'Eon's sampling of M_p about the mirror of the tilted theta_o.
  float s, c;
  tilted(m, p, o.sin_o, o.cos_o, &s, &c);
  const float v = m.v[p], u1 = std::max(u[1], 1e-5f);
  const float cos_t = 1 + v * std::log(u1 + (1 - u1) * std::exp(-2 / v));
  const float sin_t = safe_sqrt(1 - cos_t * cos_t);
  const float sin_i =
      std::clamp(-cos_t * s + sin_t * std::cos(float(2 * kPi) * u[2]) * c, -1.0f, 1.0f);
  const float cos_i = safe_sqrt(1 - sin_i * sin_i);
  // phi_i: around the lobe's perfect-specular exit angle, or uniform for the residual.
  float dphi;
  if (p < 3)
    dphi = 2 * p * o.gamma_t - 2 * o.gamma_o + p * float(kPi) + sample_trimmed_logistic(u0, m.s);
  else
    dphi = float(2 * kPi) * u0;
  const float phi_i = o.phi_o + dphi;
  ChiangSample r;
  r.lobe = p;
  r.wi = Vec3(sin_i, cos_i * std::cos(phi_i), cos_i * std::sin(phi_i));
  float pdf = 0;
  Vec3 f(0);
  for (int q = 0; q < kChiangLobes; ++q) {
    const float shape = lobe_shape(m, o, q, r.wi);
    pdf += w[q] * shape;
    f += o.a[q] * shape;
  }
  r.pdf = pdf;
  r.weight = pdf > 0 ? f / pdf : Vec3(0);
  return r;
}

FibreFrame fibre_frame(const Vec3& T, const Vec3& wo, const Vec3& n) {
  FibreFrame fr;
  fr.x = T;
  Vec3 z = wo - glm::dot(wo, T) * T;
  float len = glm::length(z);
  if (!(len > 1e-6f)) {  // looking along the fibre: any normal-plane direction
    z = glm::cross(T, std::fabs(T.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0));
    len = glm::length(z);
  }
  fr.z = z / len;
  fr.y = glm::cross(fr.z, fr.x);
  Vec3 np = n - glm::dot(n, T) * T;
  const float nl = glm::length(np);
  if (nl > 0) {
    np /= nl;
    if (glm::dot(np, fr.z) < 0) np = -np;
    fr.h = std::clamp(glm::dot(np, fr.y), -1.0f, 1.0f);
  }
  return fr;
}

}  // namespace tressel::render
