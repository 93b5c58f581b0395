// Property tests of the Chiang et al. 2016 fibre model (render/chiang.h), as
// pbrt-v4 tests its HairBxDF: the white furnace, reciprocity where the model is
// reciprocal, the sampling weights, and a chi-square test of the sampled
// directions against the pdf.
#include "render/chiang.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/rng.h"

using namespace tressel;
using namespace tressel::render;

namespace {

constexpr double kTau = 2 * 3.14159265358979323846;

Vec3 sphere_dir(double z, double phi) {
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  return Vec3(float(z), float(r * std::cos(phi)), float(r * std::sin(phi)));
}

Vec3 random_dir(Rng& rng) {
  return sphere_dir(-1 + 2 * rng.uniform(), kTau * rng.uniform());
}

/// The integral of S(wo, .) over the sphere, by a stratified n x n grid in (sin theta, phi).
Vec3 furnace(const Chiang& m, float h, const Vec3& wo, int n, Rng& rng) {
  Vec3 sum(0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double z = -1 + 2 * (i + rng.uniform()) / n, phi = kTau * (j + rng.uniform()) / n;
      sum += chiang_f(m, h, wo, sphere_dir(z, phi));
    }
  return sum * float((2 * kTau) / (double(n) * n));
}

}  // namespace

TEST(Chiang, WhiteFurnaceIntegratesToOne) {
  Rng rng(17);
  for (float beta_m : {0.2f, 0.4f, 0.7f, 1.0f})
    for (float beta_n : {0.2f, 0.5f, 0.9f})
      for (float h : {-0.8f, 0.0f, 0.55f}) {
        const Chiang m = chiang_material(1.55f, beta_m, beta_n, 2.0f, Vec3(0));
        const Vec3 wo = random_dir(rng);
        const Vec3 e = furnace(m, h, wo, 300, rng);
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(e[k], 1.0f, 0.01f)
              << "beta_m " << beta_m << " beta_n " << beta_n << " h " << h << " wo.x " << wo.x;
      }
}

TEST(Chiang, FurnaceLosesEnergyToAbsorption) {
  // The furnace test can fail: with absorption the integral drops below 1, most in blue.
  Rng rng(3);
  const Chiang m = chiang_material(1.55f, 0.3f, 0.3f, 2.0f, sigma_a_from_melanin(1.3f, 0));
  const Vec3 e = furnace(m, 0.2f, sphere_dir(0.1, 1.0), 300, rng);
  EXPECT_LT(e.x, 0.8f);
  EXPECT_LT(e.z, e.y);
  EXPECT_LT(e.y, e.x);
  EXPECT_GT(e.z, 0.03f);  // R alone reflects a few percent
}

TEST(Chiang, SampledWhiteFurnaceWeightsAreOne) {
  // Without absorption A_p is grey, the lobe choice follows it exactly, and the pdf
  // equals S: every sample's weight S / pdf is 1, also at low roughness.
  Rng rng(5);
  for (float beta_m : {0.1f, 0.3f, 0.8f})
    for (float beta_n : {0.1f, 0.3f, 0.8f}) {
      const Chiang m = chiang_material(1.55f, beta_m, beta_n, 2.0f, Vec3(0));
      double mean = 0;
      const int n = 20000;
      for (int i = 0; i < n; ++i) {
        const float h = -1 + 2 * rng.uniform();
        const Vec3 wo = random_dir(rng);
        const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
        const ChiangSample s = chiang_sample(m, h, wo, u);
        ASSERT_GT(s.pdf, 0);
        EXPECT_NEAR(s.weight.y, 1.0f, 2e-3f) << "beta_m " << beta_m << " beta_n " << beta_n;
        mean += s.weight.y;
      }
      EXPECT_NEAR(mean / n, 1.0, 1e-3);
    }
}

TEST(Chiang, SamplingWeightIsFOverPdf) {
  // With absorption: the returned pdf is chiang_pdf of the returned direction, and the
  // weight is chiang_f / chiang_pdf there (evaluated afresh).
  Rng rng(7);
  for (int i = 0; i < 2000; ++i) {
    const float beta_m = 0.1f + 0.9f * rng.uniform(), beta_n = 0.1f + 0.9f * rng.uniform();
    const Vec3 sa = sigma_a_from_melanin(8 * rng.uniform(), 2 * rng.uniform());
    const Chiang m = chiang_material(1.55f, beta_m, beta_n, 2.0f, sa);
    const float h = -1 + 2 * rng.uniform();
    const Vec3 wo = random_dir(rng);
    const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
    const ChiangSample s = chiang_sample(m, h, wo, u);
    const float pdf = chiang_pdf(m, h, wo, s.wi);
    ASSERT_GT(pdf, 0);
    EXPECT_NEAR(s.pdf, pdf, 1e-4f * pdf);
    const Vec3 f = chiang_f(m, h, wo, s.wi);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.weight[k], f[k] / pdf, 1e-4f * (f[k] / pdf + 1e-6f));
    EXPECT_NEAR(glm::length(s.wi), 1.0f, 1e-4f);
  }
}

TEST(Chiang, ReciprocalOnTheSpecularCone) {
  // Chiang's A_p is evaluated at theta_o, so the model is reciprocal where
  // swapping the directions keeps |theta|: on the specular cone theta_i = -theta_o.
  // There, without cuticle tilt, S(wo, wi; h) = S(wi, wo; -h) (the reversed path
  // through the round fibre leaves at the mirrored offset).
  Rng rng(11);
  for (int i = 0; i < 500; ++i) {
    const Vec3 sa = sigma_a_from_melanin(0.3f + 7.7f * rng.uniform(), rng.uniform());
    const Chiang m =
        chiang_material(1.55f, 0.1f + 0.9f * rng.uniform(), 0.1f + 0.9f * rng.uniform(), 0, sa);
    const float h = -1 + 2 * rng.uniform();
    const double z = -0.95 + 1.9 * rng.uniform();
    const Vec3 wo = sphere_dir(z, kTau * rng.uniform());
    const Vec3 wi = sphere_dir(-z, kTau * rng.uniform());
    const Vec3 a = chiang_f(m, h, wo, wi), b = chiang_f(m, -h, wi, wo);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-3f * std::max(a[k], 1e-4f));
  }
  // The check can fail: the cuticle tilt turns each lobe's theta_o, not theta_i, and
  // breaks the symmetry (measured: up to 24% apart over the same cases).
  Rng tilt(11);
  float worst = 0;
  for (int i = 0; i < 500; ++i) {
    const Chiang m = chiang_material(1.55f, 0.1f + 0.9f * tilt.uniform(),
                                     0.1f + 0.9f * tilt.uniform(), 2.0f, Vec3(0.5f));
    const float h = -1 + 2 * tilt.uniform();
    const double z = -0.95 + 1.9 * tilt.uniform();
    const Vec3 wo = sphere_dir(z, kTau * tilt.uniform()),
               wi = sphere_dir(-z, kTau * tilt.uniform());
    const Vec3 a = chiang_f(m, h, wo, wi), b = chiang_f(m, -h, wi, wo);
    if (a.x > 1e-4f) worst = std::max(worst, std::fabs(a.x - b.x) / a.x);
  }
  EXPECT_GT(worst, 0.05f);
}

TEST(Chiang, SampledDirectionsFollowThePdf) {
  // Chi-square: n samples in a grid of equal-area bins (sin theta x phi) against the
  // pdf integrated over each bin; bins expecting fewer than 5 pooled.
  struct Case {
    float beta_m, beta_n, h, z;
  };
  for (const Case& c : {Case{0.3f, 0.3f, 0.3f, 0.2f}, Case{0.15f, 0.6f, -0.7f, -0.5f},
                        Case{0.7f, 0.15f, 0.0f, 0.7f}}) {
    const Chiang m = chiang_material(1.55f, c.beta_m, c.beta_n, 2.0f, Vec3(0.2f, 0.4f, 0.8f));
    const Vec3 wo = sphere_dir(c.z, 0.7);
    const int nz = 24, np = 48, sub = 12, n = 400000;
    std::vector<double> expected(size_t(nz * np), 0.0), observed(size_t(nz * np), 0.0);
    double total = 0;
    for (int i = 0; i < nz; ++i)
      for (int j = 0; j < np; ++j) {
        double p = 0;
        for (int a = 0; a < sub; ++a)
          for (int b = 0; b < sub; ++b) {
            const double z = -1 + 2 * (i + (a + 0.5) / sub) / nz;
            const double phi = kTau * (j + (b + 0.5) / sub) / np;
            p += chiang_pdf(m, c.h, wo, sphere_dir(z, phi));
          }
        p *= (2 * kTau) / (double(nz) * np * sub * sub);
        expected[size_t(i * np + j)] = p * n;
        total += p;
      }
    EXPECT_NEAR(total, 1.0, 5e-3) << "the pdf integrates to 1";
    Rng rng(23);
    for (int k = 0; k < n; ++k) {
      const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
      const Vec3 w = chiang_sample(m, c.h, wo, u).wi;
      double phi = std::atan2(double(w.z), double(w.y));
      if (phi < 0) phi += kTau;
      const int i = std::clamp(int((w.x + 1) / 2 * nz), 0, nz - 1);
      const int j = std::clamp(int(phi / (kTau)*np), 0, np - 1);
      observed[size_t(i * np + j)] += 1;
    }
    double chi2 = 0, pool_e = 0, pool_o = 0;
    int dof = -1;
    for (size_t b = 0; b < expected.size(); ++b) {
      if (expected[b] < 5) {
        pool_e += expected[b], pool_o += observed[b];
        continue;
      }
      chi2 += (observed[b] - expected[b]) * (observed[b] - expected[b]) / expected[b];
      ++dof;
    }
    if (pool_e > 5) chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e, ++dof;
    // Wilson-Hilferty: chi2 / dof is about normal in its cube root; z > 4 is p < 3e-5.
    const double k = dof,
                 zscore = (std::cbrt(chi2 / k) - (1 - 2 / (9 * k))) / std::sqrt(2 / (9 * k));
    EXPECT_LT(zscore, 4.0) << "chi2 " << chi2 << " with " << dof << " dof, beta_m " << c.beta_m
                           << " beta_n " << c.beta_n;
    EXPECT_GT(dof, 50);
  }
}

TEST(Chiang, SampledDirectionsDetectAWrongPdf) {
  // The chi-square statistic sees a pdf that is off: sampling with beta_n 0.3
  // against bins expected from beta_n 0.4 must fail badly.
  const Chiang m = chiang_material(1.55f, 0.3f, 0.3f, 2.0f, Vec3(0.2f));
  const Chiang wrong = chiang_material(1.55f, 0.3f, 0.4f, 2.0f, Vec3(0.2f));
  const Vec3 wo = sphere_dir(0.2, 0.7);
  const int nz = 16, np = 32, sub = 8, n = 100000;
  std::vector<double> e(size_t(nz * np), 0.0), o(size_t(nz * np), 0.0);
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < np; ++j)
      for (int a = 0; a < sub; ++a)
        for (int b = 0; b < sub; ++b)
          e[size_t(i * np + j)] += chiang_pdf(wrong, 0.3f, wo,
                                              sphere_dir(-1 + 2 * (i + (a + 0.5) / sub) / nz,
                                                         kTau * (j + (b + 0.5) / sub) / np)) *
                                   (2 * kTau) / (double(nz) * np * sub * sub) * n;
  Rng rng(29);
  for (int k = 0; k < n; ++k) {
    const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
    const Vec3 w = chiang_sample(m, 0.3f, wo, u).wi;
    double phi = std::atan2(double(w.z), double(w.y));
    if (phi < 0) phi += kTau;
    o[size_t(std::clamp(int((w.x + 1) / 2 * nz), 0, nz - 1) * np +
             std::clamp(int(phi / (kTau)*np), 0, np - 1))] += 1;
  }
  double chi2 = 0;
  int dof = 0;
  for (size_t b = 0; b < e.size(); ++b)
    if (e[b] >= 5) chi2 += (o[b] - e[b]) * (o[b] - e[b]) / e[b], ++dof;
  EXPECT_GT(chi2, 3.0 * dof);
}

TEST(Chiang, AbsorptionRoutes) {
  // pbrt-v4's melanin coefficients; the reflectance inversion is 0 for white and grows
  // as the colour darkens.
  const Vec3 eu = sigma_a_from_melanin(1, 0), ph = sigma_a_from_melanin(0, 1);
  EXPECT_NEAR(eu.x, 0.419f, 1e-6f);
  EXPECT_NEAR(eu.z, 1.37f, 1e-6f);
  EXPECT_NEAR(ph.y, 0.4f, 1e-6f);
  EXPECT_NEAR(sigma_a_from_reflectance(Vec3(1), 0.3f).x, 0.0f, 1e-6f);
  const Vec3 s = sigma_a_from_reflectance(Vec3(0.8f, 0.4f, 0.1f), 0.3f);
  EXPECT_LT(s.x, s.y);
  EXPECT_LT(s.y, s.z);
  scene::ChiangHair c;
  c.absorption = scene::Absorption::sigma_a, c.sigma_a = Vec3(1, 2, 3);
  EXPECT_EQ(chiang_sigma_a(c), Vec3(1, 2, 3));
}

TEST(Chiang, FibreFrameOffset) {
  // A fibre along x seen from +z: the hit's normal turned toward +y by gamma gives
  // h = sin(gamma) measured along the frame's y = z x x.
  const Vec3 T(1, 0, 0), wo(0, 0, 1);
  const float g = 0.4f;
  const FibreFrame fr = fibre_frame(T, wo, Vec3(0, std::sin(g), std::cos(g)));
  EXPECT_NEAR(std::fabs(fr.h), std::sin(g), 1e-6f);
  EXPECT_NEAR(fr.to_local(wo).z, 1.0f, 1e-6f);
  // The normal's azimuth is phi_o - gamma_o: the mirror of wo about it is the R peak.
  const Vec3 n_local = fr.to_local(glm::normalize(Vec3(0, std::sin(g), std::cos(g))));
  const float phi_n = std::atan2(n_local.z, n_local.y);
  EXPECT_NEAR(phi_n, float(kTau / 4) - std::asin(fr.h), 1e-5f);
  // An inward normal gives the same frame.
  EXPECT_NEAR(fibre_frame(T, wo, -Vec3(0, std::sin(g), std::cos(g))).h, fr.h, 1e-6f);
}
