// libFuzzer target: the head OBJ reader (line checks, tinyobjloader,
// triangulation, transform, normals). Only InputError may come out.
#include <cstdint>

#include "core/error.h"
#include "fuzz_common.h"
#include "head/head.h"

using namespace tressel;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::input_file(data, size, ".obj");
  try {
    TriMesh m = head::load_obj(path, {2.0f, Vec3(10, 0, 0), Vec3(1, 2, 3)});
    (void)m;
  } catch (const InputError&) {
  }
  return 0;
}
