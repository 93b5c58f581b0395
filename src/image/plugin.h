// The interface between the image module and its OpenImageIO side, which is a
// shared module (libtressel_oiio.so) loaded on the first image read or written:
// Debian 12's OpenImageIO pulls in some 260 shared libraries (OpenCV, GDAL,
// OpenVDB, FFmpeg, ...), whose loading costs every process that links it about
// 0.7 s and 100 MB of resident memory before main, whether it touches an image
// or not. Internal to image/ and oiio/.
#pragma once

#include <string>

#include "core/image.h"
#include "image/image_io.h"

namespace tressel::image {

/// The OpenImageIO side. Each call returns false with `error` set on failure (it
/// throws nothing across the module boundary); files are written to the name
/// given, the caller owns the temporary-then-rename.
struct Plugin {
  int version;
  bool (*write_exr)(const std::string& file, const Image& img, std::string& error);
  /// 8-bit pixels, `channels` (3 or 4) interleaved.
  bool (*write_png)(const std::string& file, int width, int height, int channels,
                    const unsigned char* pixels, std::string& error);
  bool (*read_image)(const std::string& path, Image& out, std::string& error);
  /// The first `channels` of both images, blurred by a Gaussian of `blur_radius` px
  /// (0: none), compared with OpenImageIO's ImageBufAlgo::compare.
  bool (*compare)(const Image& a, const Image& b, int channels, float threshold, float blur_radius,
                  Comparison& out, std::string& error);
  bool (*compare_tiles)(const Image& a, const Image& b, float blur_radius, int tile,
                        double threshold, TileComparison& out, std::string& error);
};

constexpr int kPluginVersion = 1;
/// The module's one exported symbol: extern "C" const Plugin* tressel_image_plugin().
constexpr const char* kPluginEntry = "tressel_image_plugin";
constexpr const char* kPluginFile = "libtressel_oiio.so";

}  // namespace tressel::image
