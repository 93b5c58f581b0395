// A float image with named channels: the film the integrators write and image/ saves.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace tressel {

/// Interleaved float pixels, row 0 at the top. Colour is linear (scene-referred).
/// An image may be a region of a larger frame (a tile): its pixels are the
/// frame's [x, x + width) x [y, y + height) (OpenEXR's data window), and the
/// frame is full_width x full_height (its display window; 0: the image itself).
struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;  ///< e.g. R G B A Z coverage
  std::vector<float> data;            ///< width * height * channels.size()
  int x = 0, y = 0;                   ///< where pixel (0, 0) lies in the frame
  int full_width = 0, full_height = 0;
  /// Header attributes (name, text) written with the pixels, e.g. the group id table.
  std::vector<std::pair<std::string, std::string>> attributes;

  Image() = default;
  Image(int w, int h, std::vector<std::string> names)
      : width(w),
        height(h),
        channels(std::move(names)),
        data(size_t(w) * h * channels.size(), 0.0f) {}
  int nchannels() const { return int(channels.size()); }
  float* pixel(int x, int y) { return data.data() + (size_t(y) * width + x) * channels.size(); }
  const float* pixel(int x, int y) const {
    return data.data() + (size_t(y) * width + x) * channels.size();
  }
  int frame_width() const { return full_width > 0 ? full_width : width; }
  int frame_height() const { return full_height > 0 ? full_height : height; }
  /// Index of a channel by name, or -1.
  int channel(const std::string& name) const {
    for (size_t i = 0; i < channels.size(); ++i)
      if (channels[i] == name) return int(i);
    return -1;
  }
};

}  // namespace tressel
