// Image files through OpenImageIO (only this module includes it): linear EXR,
// a tone-mapped sRGB PNG preview, reading, and comparison metrics.
#pragma once

#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/image.h"

namespace tressel::image {

/// Writes all channels as 32-bit float OpenEXR (ZIP). Written to a temporary
/// name beside `path` and renamed, so a failure never leaves a partial file;
/// with `outputs`, the rename waits for outputs->commit() (all or nothing).
void write_exr(const std::string& path, const Image& img, AtomicOutputs* outputs = nullptr);

/// Writes R G B (and A if present) as an 8-bit sRGB PNG: colour * exposure,
/// clamped, sRGB-encoded. Same temporary-then-rename rule.
void write_png_preview(const std::string& path, const Image& img, float exposure,
                       AtomicOutputs* outputs = nullptr);

/// Reads any image OpenImageIO can read, as float.
Image read_image(const std::string& path);

/// Comparison of the first `channels` channels of two same-sized images, after
/// an optional Gaussian blur of `blur_radius` pixels (0 = none).
struct Comparison {
  double mean_error = 0, max_error = 0, rmse = 0, psnr = 0;
  double fraction_over = 0;  ///< fraction of pixels with any channel over `threshold`
};
Comparison compare(const Image& a, const Image& b, int channels, float threshold,
                   float blur_radius = 0);

/// Tile-wise agreement of R G B after a Gaussian blur of `blur_radius` px: per tile of
/// tile x tile pixels from the top left (those at the right and bottom edges clipped to
/// the image), the mean absolute difference over its pixels and channels.
struct TileComparison {
  int tiles = 0, over = 0;  ///< tiles compared, tiles whose mean is over the threshold
  double worst = 0;         ///< the largest tile mean
  double worst_signed = 0;  ///< that tile's mean of a - b (negative: a darker)
  int worst_x = 0, worst_y = 0;
  /// One tile: its top left pixel, its mean |a - b| and its mean a - b.
  struct Tile {
    int x = 0, y = 0;
    double mean = 0, mean_signed = 0;
  };
  /// The tiles over the threshold, the largest mean first (ties: in row order).
  std::vector<Tile> over_tiles;
};
TileComparison compare_tiles(const Image& a, const Image& b, float blur_radius, int tile,
                             double threshold);

/// Throws ExternalError (saying where it looked) unless Tressel's OpenImageIO
/// module can be found; does not load it. Commands that will read or write
/// images call it before their work, so that a missing module fails them early.
void check_available();

/// The preview path for an output path: "x.exr" -> "x.png".
std::string preview_path(const std::string& exr_path);

}  // namespace tressel::image
