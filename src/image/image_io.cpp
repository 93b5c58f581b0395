#include "image/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"

namespace tressel::image {

namespace OIIO = OIIO_NAMESPACE;

namespace {

/// Writes `spec`/`pixels` with the plugin `format` to a temporary file of
/// `outputs` (renamed by its commit), or of its own set when there is none.
void write_atomically(const std::string& path, const char* format, const OIIO::ImageSpec& spec,
                      OIIO::TypeDesc type, const void* pixels, AtomicOutputs* outputs) {
  AtomicOutputs own;
  AtomicOutputs& set = outputs ? *outputs : own;
  std::string tmp = set.add(path);
  auto out = OIIO::ImageOutput::create(format);
  if (!out)
    throw ExternalError("OpenImageIO: no writer for " + std::string(format) + ": " +
                        OIIO::geterror());
  if (!out->open(tmp, spec)) {
    std::string err = out->geterror();
    throw ExternalError("cannot write " + path + ": " + err);
  }
  bool ok = out->write_image(type, pixels);
  std::string err = ok ? "" : out->geterror();
  ok = out->close() && ok;
  if (!ok)
    throw ExternalError("cannot write " + path + ": " + (err.empty() ? out->geterror() : err));
  if (!outputs) own.commit();
}

float srgb_encode(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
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

}  // namespace

std::string preview_path(const std::string& exr_path) {
  std::string p = exr_path;
  auto dot = p.find_last_of('.');
  auto slash = p.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) p = p.substr(0, dot);
  return p + ".png";
}

void write_exr(const std::string& path, const Image& img, AtomicOutputs* outputs) {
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
  write_atomically(path, "openexr", spec, OIIO::TypeDesc::FLOAT, img.data.data(), outputs);
}

void write_png_preview(const std::string& path, const Image& img, float exposure,
                       AtomicOutputs* outputs) {
  const int a = img.channel("A");
  const int nc = a >= 0 ? 4 : 3;
  std::vector<uint8_t> px(size_t(img.width) * img.height * nc);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.pixel(x, y);
      uint8_t* q = &px[(size_t(y) * img.width + x) * nc];
      for (int c = 0; c < 3; ++c)
        q[c] = uint8_t(std::lround(255.0f * srgb_encode(p[c] * exposure)));
      // The background is part of the picture, so the preview stays opaque.
      if (nc == 4) q[3] = 255;
    }
  OIIO::ImageSpec spec(img.width, img.height, nc, OIIO::TypeDesc::UINT8);
  write_atomically(path, "png", spec, OIIO::TypeDesc::UINT8, px.data(), outputs);
}

Image read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image img(spec.width, spec.height, spec.channelnames);
  img.x = spec.x - spec.full_x, img.y = spec.y - spec.full_y;
  img.full_width = spec.full_width, img.full_height = spec.full_height;
  for (const auto& a : spec.extra_attribs) {  // Tressel's and Cryptomatte's attributes
    const std::string name = a.name().string();
    if ((name.rfind("tressel/", 0) == 0 || name.rfind("cryptomatte/", 0) == 0) &&
        a.type() == OIIO::TypeDesc::STRING)
      img.attributes.push_back({name, a.get_string()});
  }
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.data.data()))
    throw InputError(path + ": cannot read image: " + in->geterror());
  return img;
}

namespace {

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

}  // namespace

TileComparison compare_tiles(const Image& a, const Image& b, float blur_radius, int tile,
                             double threshold) {
  check_comparable(a, b, 3);
  auto [A, B] = blurred(a, b, 3, blur_radius);
  TileComparison t;
  const int tx = a.width / tile, ty = a.height / tile;
  std::vector<float> pa(size_t(tile) * tile * 3), pb(pa.size());
  for (int j = 0; j < ty; ++j)
    for (int i = 0; i < tx; ++i) {
      OIIO::ROI roi(i * tile, (i + 1) * tile, j * tile, (j + 1) * tile, 0, 1, 0, 3);
      A.get_pixels(roi, OIIO::TypeDesc::FLOAT, pa.data());
      B.get_pixels(roi, OIIO::TypeDesc::FLOAT, pb.data());
      double sum = 0, signed_sum = 0;
      for (size_t k = 0; k < pa.size(); ++k)
        sum += std::fabs(double(pa[k]) - pb[k]), signed_sum += double(pa[k]) - pb[k];
      const double mean = sum / double(pa.size());
      ++t.tiles;
      if (mean > threshold) ++t.over;
      if (mean > t.worst)
        t.worst = mean, t.worst_signed = signed_sum / double(pa.size()), t.worst_x = i * tile,
        t.worst_y = j * tile;
    }
  return t;
}

Comparison compare(const Image& a, const Image& b, int channels, float threshold,
                   float blur_radius) {
  check_comparable(a, b, channels);
  auto [A, B] = blurred(a, b, channels, blur_radius);
  auto r = OIIO::ImageBufAlgo::compare(A, B, threshold, threshold);
  Comparison c;
  c.mean_error = r.meanerror;
  c.max_error = r.maxerror;
  c.rmse = r.rms_error;
  c.psnr = r.PSNR;
  c.fraction_over = double(r.nfail) / double(size_t(a.width) * a.height);
  return c;
}

}  // namespace tressel::image
