// A float image with named channels: the film the integrators write and image/ saves.
#pragma once

#include <string>
#include <vector>

namespace tressel {

/// Interleaved float pixels, row 0 at the top. Colour is linear (scene-referred).
struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;  ///< e.g. R G B A Z coverage
  std::vector<float> data;            ///< width * height * channels.size()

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
  /// Index of a channel by name, or -1.
  int channel(const std::string& name) const {
    for (size_t i = 0; i < channels.size(); ++i)
      if (channels[i] == name) return int(i);
    return -1;
  }
};

}  // namespace tressel
