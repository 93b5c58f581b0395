// libFuzzer target: the cyHair (.hair) reader and the conversion of its
// polylines to Bezier strands. Only InputError may come out.
#include <cstdint>

#include "core/error.h"
#include "fuzz_common.h"
#include "hair/export.h"

using namespace tressel;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::input_file(data, size, ".hair");
  try {
    hair::Polylines p = hair::read_cyhair(path);
    hair::Strands s = hair::strands_from_polylines(p, true);
    (void)s;
  } catch (const InputError&) {
  }
  return 0;
}
