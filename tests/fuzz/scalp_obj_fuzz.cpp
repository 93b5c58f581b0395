// libFuzzer target: a scalp OBJ read back over a small procedural head, as
// `scalp.obj` does: the line checks, tinyobjloader, closest points on the
// head, the groups' reorganization into arrays, NoHair, the hair-quad checks.
// Only InputError may come out.
#include <cstdint>

#include "accel/accel.h"
#include "core/error.h"
#include "fuzz_common.h"
#include "head/head.h"
#include "scalp/scalp.h"

using namespace tressel;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static accel::Device device(1);
  static TriMesh head = head::make_procedural_head({24});
  static accel::MeshQuery query(device, head);
  scalp::ScalpParams params;
  params.obj = fuzz::input_file(data, size, ".obj");
  try {
    scalp::Scalp s = scalp::build_scalp(params, query);
    (void)s;
  } catch (const InputError&) {
  }
  return 0;
}
