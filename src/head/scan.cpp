// The Lee Perry-Smith head scan ("Infinite, 3D Head Scan" by Lee Perry-Smith, CC-BY 3.0,
// www.triplegangers.com; data/heads/lee_perry_smith.obj and its licence beside it),
// built into the binary so that the default scene needs no file.
#include <string>

#include "head/head.h"

// The OBJ's bytes, assembled in from the file (the path comes from CMake, which also
// rebuilds this file when the OBJ changes).
__asm__(
    ".section .rodata\n"
    ".balign 16\n"
    "tressel_scan_obj_begin:\n"
    ".incbin \"" TRESSEL_SCAN_OBJ
    "\"\n"
    "tressel_scan_obj_end:\n"
    ".balign 16\n"
    ".previous\n");
extern "C" const char tressel_scan_obj_begin[];
extern "C" const char tressel_scan_obj_end[];

namespace tressel::head {

const std::string& scan_obj_text() {
  static const std::string text(tressel_scan_obj_begin,
                                size_t(tressel_scan_obj_end - tressel_scan_obj_begin));
  return text;
}

TriMesh load_scan(const MeshTransform& xf) {
  // The scan's own placement, then xf: the file is in metres; scale 7 (not the 10 of
  // true size in 10 cm units) brings its cranium to the procedural head's, whose size
  // the built-in scalp sphere and groups were made for, and z + 0.55 puts its ear line
  // on the origin (the hand fit of scenes/short_hair_scanned.json).
  TriMesh m = load_obj_text(scan_obj_text(), kScanName, {7.0f, Vec3(0), Vec3(0, 0, 0.55f)});
  const MeshTransform identity;
  if (xf.scale != identity.scale || xf.rotation_deg != identity.rotation_deg ||
      xf.translation != identity.translation)
    place_mesh(m, xf, kScanName, "/head/transform");
  return m;
}

}  // namespace tressel::head
