// libFuzzer target: the scene reader (JSON scanning, parsing, every key's
// check) over the built-in default. Bad input must come out as InputError;
// anything else (another exception, a crash, a sanitizer report) is a bug.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "scene/scene.h"

using namespace tressel;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    scene::Scene s = scene::parse_scene(text, "fuzz.json", "/nonexistent");
    (void)s;
  } catch (const InputError&) {
  }
  return 0;
}
