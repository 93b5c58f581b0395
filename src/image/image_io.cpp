// The image module: the temporary-then-rename rule, the PNG's tone mapping and the
// comparisons' checks here; the OpenImageIO work in libtressel_oiio.so
// (image/plugin.h), loaded on the first image read or written.
#include "image/image_io.h"

#include <dlfcn.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "image/plugin.h"

namespace tressel::image {

namespace {

/// The directory of the running executable, or "" if unknown.
std::string executable_dir() {
  std::vector<char> buf(4096);
  const ssize_t n = readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (n <= 0) return "";
  std::string path(buf.data(), size_t(n));
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

/// Where the module may be: $TRESSEL_IMAGE_PLUGIN if set; else beside the
/// executable, or one folder up (the tests and tools live in subfolders of the
/// build tree); else the build tree's.
std::vector<std::string> plugin_candidates() {
  std::vector<std::string> tried;
  if (const char* env = std::getenv("TRESSEL_IMAGE_PLUGIN"); env && *env) {
    tried.push_back(env);
  } else {
    const std::string dir = executable_dir();
    if (!dir.empty())
      tried.push_back(dir + "/" + kPluginFile), tried.push_back(dir + "/../" + kPluginFile);
    tried.push_back(std::string(TRESSEL_PLUGIN_DIR) + "/" + kPluginFile);
  }
  return tried;
}

[[noreturn]] void not_loaded(const std::vector<std::string>& tried, const std::string& errors) {
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw ExternalError(std::string("cannot load Tressel's OpenImageIO module ") + kPluginFile +
                      " (looked for " + list + ")" + errors +
                      "; build it with the rest (cmake --build), or point TRESSEL_IMAGE_PLUGIN "
                      "at it");
}

const Plugin* load_plugin() {
  const std::vector<std::string> tried = plugin_candidates();
  std::string errors;
  for (const std::string& path : tried) {
    if (access(path.c_str(), F_OK) != 0) continue;
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      errors += std::string("; ") + dlerror();
      continue;
    }
    using Entry = const Plugin* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, kPluginEntry));
    const Plugin* p = entry ? entry() : nullptr;
    if (p && p->version == kPluginVersion) return p;  // kept loaded for the process
    errors += "; " + path + ": not Tressel's image module of this version";
    dlclose(handle);
  }
  not_loaded(tried, errors);
}

const Plugin& plugin() {
  // Once per process (thread-safe). OpenImageIO's libraries add about 100 MB of
  // resident pages: the heap that the render freed goes back to the system first,
  // so that they do not come on top of it in the peak.
  static const Plugin* p = (malloc_trim(0), load_plugin());
  return *p;
}

/// Writes through `write(tmp, error)` to a temporary file of `outputs` (renamed by
/// its commit), or of its own set when there is none.
template <class Write>
void write_atomically(const std::string& path, AtomicOutputs* outputs, Write&& write) {
  const Plugin& p = plugin();  // before a temporary name exists
  AtomicOutputs own;
  AtomicOutputs& set = outputs ? *outputs : own;
  const std::string tmp = set.add(path);
  std::string error;
  if (!write(p, tmp, error)) throw ExternalError("cannot write " + path + ": " + error);
  if (!outputs) own.commit();
}

float srgb_encode(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

void check_comparable(const Image& a, const Image& b, int channels) {
  auto window = [](const Image& i) {
    std::string s = std::to_string(i.width) + "x" + std::to_string(i.height);
    if (i.x || i.y) s += " at " + std::to_string(i.x) + "," + std::to_string(i.y);
    return s;
  };
  if (a.width != b.width || a.height != b.height || a.x != b.x || a.y != b.y ||
      a.nchannels() < channels || b.nchannels() < channels)
    throw InputError("images differ in size, data window or channels: " + window(a) + " (" +
                     std::to_string(a.nchannels()) + " channels) vs " + window(b) + " (" +
                     std::to_string(b.nchannels()) + " channels)");
}

}  // namespace

void check_available() {
  const std::vector<std::string> tried = plugin_candidates();
  for (const std::string& path : tried)
    if (access(path.c_str(), R_OK) == 0) return;
  not_loaded(tried, "");
}

std::string preview_path(const std::string& exr_path) {
  std::string p = exr_path;
  auto dot = p.find_last_of('.');
  auto slash = p.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) p = p.substr(0, dot);
  return p + ".png";
}

void write_exr(const std::string& path, const Image& img, AtomicOutputs* outputs) {
  write_atomically(path, outputs, [&](const Plugin& p, const std::string& tmp, std::string& e) {
    return p.write_exr(tmp, img, e);
  });
}

void write_png_preview(const std::string& path, const Image& img, float exposure,
                       AtomicOutputs* outputs) {
  const int a = img.channel("A");
  const int nc = a >= 0 ? 4 : 3;
  std::vector<unsigned char> px(size_t(img.width) * img.height * nc);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.pixel(x, y);
      unsigned char* q = &px[(size_t(y) * img.width + x) * nc];
      for (int c = 0; c < 3; ++c)
        q[c] = static_cast<unsigned char>(std::lround(255.0f * srgb_encode(p[c] * exposure)));
      // The background is part of the picture, so the preview stays opaque.
      if (nc == 4) q[3] = 255;
    }
  write_atomically(path, outputs, [&](const Plugin& p, const std::string& tmp, std::string& e) {
    return p.write_png(tmp, img.width, img.height, nc, px.data(), e);
  });
}

Image read_image(const std::string& path) {
  Image img;
  std::string error;
  if (!plugin().read_image(path, img, error))
    throw InputError(path + ": cannot read image: " + error);
  return img;
}

TileComparison compare_tiles(const Image& a, const Image& b, float blur_radius, int tile,
                             double threshold) {
  check_comparable(a, b, 3);
  TileComparison t;
  std::string error;
  if (!plugin().compare_tiles(a, b, blur_radius, tile, threshold, t, error))
    throw ExternalError("OpenImageIO: comparing images: " + error);
  return t;
}

Comparison compare(const Image& a, const Image& b, int channels, float threshold,
                   float blur_radius) {
  check_comparable(a, b, channels);
  Comparison c;
  std::string error;
  if (!plugin().compare(a, b, channels, threshold, blur_radius, c, error))
    throw ExternalError("OpenImageIO: comparing images: " + error);
  return c;
}

}  // namespace tressel::image
