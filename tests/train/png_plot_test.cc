#include "core/png_plot.h"

#include "core/file_utils.h"

#include <gtest/gtest.h>
#include <unistd.h>

namespace gf {
namespace {

TEST(PngPlot, DrawsSeriesAndWritesAValidPng) {
  LinePlot plot;
  plot.title = "Test 1";
  plot.x_label = "epoch";
  plot.y_label = "value";
  plot.series.push_back({"red", {0, 1, 2}, {0.2, 0.8, 0.5}, 0xff0000});
  const RgbImage image = RenderLinePlot(plot);
  ASSERT_EQ(image.pixels.size(), size_t(image.width) * image.height * 3);
  size_t red = 0;
  for (size_t i = 0; i < image.pixels.size(); i += 3)
    red += image.pixels[i] == 255 && image.pixels[i + 1] == 0 && image.pixels[i + 2] == 0;
  EXPECT_GT(red, 300u);  // the polyline, markers and legend swatch
  const std::string path =
      ::testing::TempDir() + "/gf_png_plot_" + std::to_string(getpid()) + "/curve.png";
  WriteLinePlotPng(path, plot);
  const std::string bytes = ReadFileToString(path);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

TEST(PngPlot, RejectsInconsistentImage) {
  RgbImage image;
  image.width = 4;
  image.height = 4;
  image.pixels.resize(5);
  EXPECT_THROW(WritePng(::testing::TempDir() + "/bad.png", image), std::runtime_error);
}

}  // namespace
}  // namespace gf
