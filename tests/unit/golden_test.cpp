// Golden images: each tests/golden/<case>/ holds scene.json, reference.exr and
// tolerance.json. A failing case writes actual.exr and diff.exr under
// <build>/golden/<case>/ and names them. References are regenerated only on
// purpose, by tools/update-golden (TRESSEL_UPDATE_GOLDEN=1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {

Image render_case(const fs::path& scene_file) {
  scene::Scene sc = scene::load_scene(scene_file.string());
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  return still::render(sc, m, device, false).image;  // in the case's render.mode
}

std::vector<fs::path> cases() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(TRESSEL_SOURCE_DIR) / "tests" / "golden"))
    if (e.is_directory()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

class Golden : public ::testing::TestWithParam<fs::path> {};

TEST_P(Golden, MatchesReference) {
  const fs::path dir = GetParam();
  Image actual = render_case(dir / "scene.json");
  const char* update = std::getenv("TRESSEL_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    image::write_exr((dir / "reference.exr").string(), actual);
    image::write_png_preview((dir / "reference.png").string(), actual, 1.0f);
    GTEST_SKIP() << "regenerated " << (dir / "reference.exr");
  }
  ASSERT_TRUE(fs::exists(dir / "reference.exr")) << "no reference: run tools/update-golden";
  std::ifstream tin(dir / "tolerance.json");
  auto tol = nlohmann::json::parse(tin);
  Image ref = image::read_image((dir / "reference.exr").string());
  // A blank render would pass a loose metric against a blank reference: insist on content.
  double coverage = 0;
  const int cov = actual.channel("coverage");
  ASSERT_GE(cov, 0);
  for (int y = 0; y < actual.height; ++y)
    for (int x = 0; x < actual.width; ++x) coverage += actual.pixel(x, y)[cov];
  EXPECT_GT(coverage, 0.05 * actual.width * actual.height) << "the render shows almost no hair";

  image::Comparison c = image::compare(actual, ref, 3, tol["threshold"].get<float>());
  bool ok = c.rmse <= tol["rmse"].get<double>() &&
            c.fraction_over <= tol["max_fraction_over"].get<double>();
  if (!ok) {
    fs::path out = fs::path(TRESSEL_BUILD_DIR) / "golden" / dir.filename();
    fs::create_directories(out);
    image::write_exr((out / "actual.exr").string(), actual);
    Image diff(actual.width, actual.height, {"R", "G", "B"});
    for (int y = 0; y < actual.height; ++y)
      for (int x = 0; x < actual.width; ++x)
        for (int k = 0; k < 3; ++k)
          diff.pixel(x, y)[k] = std::fabs(actual.pixel(x, y)[k] - ref.pixel(x, y)[k]);
    image::write_exr((out / "diff.exr").string(), diff);
    ADD_FAILURE() << dir.filename() << ": rmse " << c.rmse << " (tolerance " << tol["rmse"] << "), "
                  << 100 * c.fraction_over << "% of pixels over " << tol["threshold"]
                  << " (tolerance " << 100 * tol["max_fraction_over"].get<double>() << "%), PSNR "
                  << c.psnr << " dB; wrote " << (out / "actual.exr") << " and "
                  << (out / "diff.exr");
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Golden, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.filename().string(); });
