// tools/mitsuba-chiang's probe: Tressel's chiang_f for direction pairs given in
// Mitsuba's hair frame (y along the fibre, z the surface normal; wi to the eye,
// wo to the light, as Mitsuba's eval takes them). Reads lines "wi.x wi.y wi.z
// wo.x wo.y wo.z" from stdin, prints "r g b" per line. Arguments: beta_m beta_n
// alpha_deg eta sigma_a.r sigma_a.g sigma_a.b.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "render/chiang.h"

using namespace tressel;

int main(int argc, char** argv) {
  if (argc != 8) {
    std::fprintf(stderr, "usage: %s beta_m beta_n alpha eta sa_r sa_g sa_b < pairs\n", argv[0]);
    return 2;
  }
  const render::Chiang m = render::chiang_material(
      std::atof(argv[4]), std::atof(argv[1]), std::atof(argv[2]), std::atof(argv[3]),
      Vec3(std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7])));
  float a[6];
  while (std::scanf("%f %f %f %f %f %f", a, a + 1, a + 2, a + 3, a + 4, a + 5) == 6) {
    // Tressel's frame: x along the fibre, phi = atan2(z, y); Mitsuba's: y along it,
    // phi = atan2(z, x). The same azimuths with (x, y) swapped.
    const Vec3 wo(a[1], a[0], a[2]), wi(a[4], a[3], a[5]);
    // h = sin(gamma): gamma between the eye direction's normal-plane projection and
    // the normal (z), positive where that projection leans toward -x (Mitsuba's sign).
    const float proj = std::sqrt(a[0] * a[0] + a[2] * a[2]);
    float g = std::acos(std::fmin(1.0f, a[2] / proj));
    if (!(a[0] < 0)) g = -g;
    const Vec3 f = render::chiang_f(m, std::sin(g), wo, wi);
    std::printf("%.9g %.9g %.9g\n", f.x, f.y, f.z);
  }
  return 0;
}
