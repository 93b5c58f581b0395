// The OpenImageIO side of the image module (image/plugin.h), built as the shared
// module libtressel_oiio.so: linear EXR, PNG, reading, and comparison metrics.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

#include "image/plugin.h"

namespace tressel::image {

namespace OIIO = OIIO_NAMESPACE;

namespace {

/// Runs `f`, turning an exception into false and its message (nothing may be
/// thrown across the module boundary).
template <class F>
bool guarded(std::string& error, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown error";
  }
  return false;
}

bool write(const std::string& file, const char* format, const OIIO::ImageSpec& spec,
           OIIO::TypeDesc type, const void* pixels, std::string& error) {
  auto out = OIIO::ImageOutput::create(format);
  if (!out) {
    error = "OpenImageIO: no writer for " + std::string(format) + ": " + OIIO::geterror();
    return false;
  }
  if (!out->open(file, spec)) {
    error = out->geterror();
    return false;
  }
  bool ok = out->write_image(type, pixels);
  error = ok ? "" : out->geterror();
  ok = out->close() && ok;
  if (!ok && error.empty()) error = out->geterror();
  return ok;
}

bool write_exr(const std::string& file, const Image& img, std::string& error) {
  return guarded(error, [&] {
    OIIO::ImageSpec spec(img.width, img.height, img.nchannels(), OIIO::TypeDesc::FLOAT);
    // A tile's data window is its region; the display window is the whole frame, so
    // oiiotool --over / --paste puts tiles back together.
    spec.x = img.x, spec.y = img.y;
    spec.full_x = 0, spec.full_y = 0;
    spec.full_width = img.frame_width(), spec.full_height = img.frame_height();
    spec.channelnames = img.channels;
    spec.alpha_channel = img.channel("A");
    spec.z_channel = img.channel("Z");
    spec.attribute("compression", "zip");
    spec.attribute("Software", "Tressel");
    // OpenEXR gets a DateTime unless one is given: a fixed one keeps the same
    // image byte-identical from run to run.
    spec.attribute("DateTime", "2000:01:01 00:00:00");
    for (const auto& [name, text] : img.attributes) spec.attribute(name, text);
    return write(file, "openexr", spec, OIIO::TypeDesc::FLOAT, img.data.data(), error);
  });
}

bool write_png(const std::string& file, int width, int height, int channels,
               const unsigned char* pixels, std::string& error) {
  return guarded(error, [&] {
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    return write(file, "png", spec, OIIO::TypeDesc::UINT8, pixels, error);
  });
}

bool read_image(const std::string& path, Image& img, std::string& error) {
  return guarded(error, [&] {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
      error = OIIO::geterror();
      return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    img = Image(spec.width, spec.height, spec.channelnames);
    img.x = spec.x - spec.full_x, img.y = spec.y - spec.full_y;
    img.full_width = spec.full_width, img.full_height = spec.full_height;
    for (const auto& a : spec.extra_attribs) {  // Tressel's and Cryptomatte's attributes
      const std::string name = a.name().string();
      if ((name.rfind("tressel/", 0) == 0 || name.rfind("cryptomatte/", 0) == 0) &&
          a.type() == OIIO::TypeDesc::STRING)
        img.attributes.push_back({name, a.get_string()});
    }
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.data.data())) {
      error = in->geterror();
      return false;
    }
    return true;
  });
}

OIIO::ImageBuf to_buf(const Image& img, int channels) {
  OIIO::ImageSpec spec(img.width, img.height, channels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec);
  std::vector<float> px(size_t(img.width) * img.height * channels);
  for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
    for (int c = 0; c < channels; ++c) px[i * channels + c] = img.data[i * img.channels.size() + c];
  buf.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, px.data());
  return buf;
}

/// Both images' first `channels` as buffers, blurred by a Gaussian of `blur_radius` px.
std::pair<OIIO::ImageBuf, OIIO::ImageBuf> blurred(const Image& a, const Image& b, int channels,
                                                  float blur_radius) {
  OIIO::ImageBuf A = to_buf(a, channels), B = to_buf(b, channels);
  if (blur_radius > 0) {
    OIIO::ImageBuf k =
        OIIO::ImageBufAlgo::make_kernel("gaussian", 2 * blur_radius, 2 * blur_radius);
    A = OIIO::ImageBufAlgo::convolve(A, k);
    B = OIIO::ImageBufAlgo::convolve(B, k);
  }
  return {std::move(A), std::move(B)};
}

bool compare_tiles(const Image& a, const Image& b, float blur_radius, int tile, double threshold,
                   TileComparison& t, std::string& error) {
  return guarded(error, [&] {
    auto [A, B] = blurred(a, b, 3, blur_radius);
    t = {};
    // Tiles of tile x tile pixels from the top left; those at the right and bottom
    // edges are clipped to the image (each tile's mean is over its own pixels).
    const int tx = (a.width + tile - 1) / tile, ty = (a.height + tile - 1) / tile;
    std::vector<float> pa(size_t(tile) * tile * 3), pb(pa.size());
    for (int j = 0; j < ty; ++j)
      for (int i = 0; i < tx; ++i) {
        const int x1 = std::min((i + 1) * tile, a.width), y1 = std::min((j + 1) * tile, a.height);
        OIIO::ROI roi(i * tile, x1, j * tile, y1, 0, 1, 0, 3);
        const size_t n = size_t(x1 - i * tile) * size_t(y1 - j * tile) * 3;
        A.get_pixels(roi, OIIO::TypeDesc::FLOAT, pa.data());
        B.get_pixels(roi, OIIO::TypeDesc::FLOAT, pb.data());
        double sum = 0, signed_sum = 0;
        for (size_t k = 0; k < n; ++k)
          sum += std::fabs(double(pa[k]) - pb[k]), signed_sum += double(pa[k]) - pb[k];
        const double mean = sum / double(n);
        const double mean_signed = signed_sum / double(n);
        ++t.tiles;
        if (mean > threshold) t.over_tiles.push_back({i * tile, j * tile, mean, mean_signed});
        if (mean > t.worst)
          t.worst = mean, t.worst_signed = mean_signed, t.worst_x = i * tile, t.worst_y = j * tile;
      }
    t.over = int(t.over_tiles.size());
    std::stable_sort(t.over_tiles.begin(), t.over_tiles.end(),
                     [](const TileComparison::Tile& p, const TileComparison::Tile& q) {
                       return p.mean > q.mean;
                     });
    return true;
  });
}

bool compare(const Image& a, const Image& b, int channels, float threshold, float blur_radius,
             Comparison& c, std::string& error) {
  return guarded(error, [&] {
    auto [A, B] = blurred(a, b, channels, blur_radius);
    auto r = OIIO::ImageBufAlgo::compare(A, B, threshold, threshold);
    c.mean_error = r.meanerror;
    c.max_error = r.maxerror;
    c.rmse = r.rms_error;
    c.psnr = r.PSNR;
    c.fraction_over = double(r.nfail) / double(size_t(a.width) * a.height);
    return true;
  });
}

const Plugin kPlugin{kPluginVersion, write_exr, write_png, read_image, compare, compare_tiles};

}  // namespace

}  // namespace tressel::image

extern "C" __attribute__((visibility("default"))) const tressel::image::Plugin*
tressel_image_plugin() {
  return &tressel::image::kPlugin;
}
