// The Chiang et al. 2016 hair fibre model ("A Practical and Controllable Hair
// and Fur Model for Production Path Tracing"; as pbrt-v4's HairBxDF and
// Mitsuba 3's `hair`): R, TT, TRT and a residual lobe, each a longitudinal
// term M_p (d'Eon et al. 2011) times an attenuation A_p (Fresnel and the
// absorption sigma_a along the path inside a round fibre) times an azimuthal
// term N_p (a logistic around the perfect-specular exit angle), plus the
// paper's importance sampling. Plain functions over a small struct of values
// computed once per material.
//
// Directions are in the fibre's local frame: x along the fibre (the tangent),
// y and z spanning the normal plane; a direction w has sin(theta) = w.x and
// phi = atan2(w.z, w.y). h in [-1, 1] is the offset across the fibre of the
// point the eye ray hits: sin(gamma_o), gamma_o the angle between the fibre's
// surface normal there and wo projected into the normal plane. wo points to
// the eye, wi to the light; both are unit vectors.
//
// chiang_f returns S = sum_p M_p A_p N_p, the scattering function in the
// measure of solid angle: pbrt's f times |cos| of its shading frame, Mitsuba's
// eval. A directional light of irradiance E (on a plane facing it) gives the
// radiance E * S; with sigma_a = 0 the integral of S over the sphere is 1.
#pragma once

#include "core/math.h"
#include "scene/scene.h"

namespace tressel::render {

/// The lobes: R (p = 0), TT, TRT and the residual (p >= 3, azimuthally uniform).
constexpr int kChiangLobes = 4;

/// A material's values, computed once (chiang_material).
struct Chiang {
  float eta = 1.55f;
  Vec3 sigma_a{0};                           ///< absorption per unit of fibre radius
  float v[kChiangLobes] = {};                ///< longitudinal variances
  float s = 0;                               ///< logistic scale of N_p
  float sin_tilt[3] = {}, cos_tilt[3] = {};  ///< of alpha, 2 alpha, 4 alpha
};

/// eta (index of refraction), beta_m and beta_n (longitudinal and azimuthal
/// roughness, in (0, 1]), alpha (cuticle tilt in degrees), sigma_a.
Chiang chiang_material(float eta, float beta_m, float beta_n, float alpha_deg, const Vec3& sigma_a);

/// Absorption from melanin concentrations (pbrt-v4's RGB coefficients of
/// eumelanin and pheomelanin per unit concentration).
Vec3 sigma_a_from_melanin(float eumelanin, float pheomelanin);
/// Absorption that gives roughly the reflectance colour c (each channel in
/// (0, 1]) after multiple scattering (Chiang et al. 2016's fit in beta_n).
Vec3 sigma_a_from_reflectance(const Vec3& c, float beta_n);

/// The absorption a scene's chiang parameters name (melanin, sigma_a or reflectance).
Vec3 chiang_sigma_a(const scene::ChiangHair& c);
/// chiang_material of a scene's chiang parameters.
Chiang chiang_material(const scene::ChiangHair& c);
/// The fibre's single-scattering albedo: the integral of S over the sphere, averaged
/// over h and over wo uniform on the sphere (a fixed, deterministic estimate of 4096
/// importance samples). The chiang model's ambient term is render.ambient times this.
Vec3 chiang_albedo(const Chiang& m);

/// Each lobe's share of S (R, TT, TRT, residual); their sum is chiang_f.
void chiang_lobes(const Chiang& m, float h, const Vec3& wo, const Vec3& wi,
                  Vec3 lobes[kChiangLobes]);
/// S(wo, wi) at offset h (see the header comment).
Vec3 chiang_f(const Chiang& m, float h, const Vec3& wo, const Vec3& wi);
/// The solid-angle density of chiang_sample's directions.
float chiang_pdf(const Chiang& m, float h, const Vec3& wo, const Vec3& wi);

struct ChiangSample {
  Vec3 wi{0};
  Vec3 weight{0};  ///< S / pdf
  float pdf = 0;
  int lobe = 0;
};
/// A direction wi drawn for wo: a lobe by its share of A_p (luminance), theta_i
/// from M_p, phi_i from N_p, from four uniform numbers in [0, 1).
ChiangSample chiang_sample(const Chiang& m, float h, const Vec3& wo, const float u[4]);

/// The local frame of a fibre hit: x = tangent, z = wo projected into the
/// normal plane, y = z x x; and h from the outward surface normal n.
struct FibreFrame {
  Vec3 x, y, z;
  float h = 0;
  Vec3 to_local(const Vec3& w) const {
    return Vec3(glm::dot(w, x), glm::dot(w, y), glm::dot(w, z));
  }
  Vec3 to_world(const Vec3& w) const { return w.x * x + w.y * y + w.z * z; }
};
/// The frame for unit tangent T, unit direction to the eye wo and the surface
/// normal n at the hit (any length; flipped toward wo if it faces away).
FibreFrame fibre_frame(const Vec3& T, const Vec3& wo, const Vec3& n);

}  // namespace tressel::render
