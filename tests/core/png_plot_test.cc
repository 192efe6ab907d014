#include "core/png_plot.h"

#include "core/file_utils.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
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

// Pixels of exactly this colour.
size_t CountColor(const RgbImage& image, uint32_t rgb) {
  size_t n = 0;
  for (size_t i = 0; i < image.pixels.size(); i += 3) {
    n += image.pixels[i] == (rgb >> 16 & 0xff) && image.pixels[i + 1] == (rgb >> 8 & 0xff) &&
         image.pixels[i + 2] == (rgb & 0xff);
  }
  return n;
}

TEST(PngPlot, BarHeightsFollowTheValues) {
  BarChart chart;
  chart.categories = {"a", "b"};
  chart.values = {0.25, 0.75};
  chart.y_max = 1.0;
  chart.rgb = 0x00ff00;
  const RgbImage image = RenderBarChart(chart);
  // Column heights of the two bars, measured through their centres.
  int heights[2] = {0, 0};
  for (int b = 0; b < 2; ++b) {
    const int plot_left = 70, plot_right = image.width - 20;
    const int x = plot_left + (plot_right - plot_left) * (2 * b + 1) / 4;
    for (int y = 0; y < image.height; ++y) {
      const uint8_t* p = &image.pixels[(static_cast<size_t>(y) * image.width + x) * 3];
      heights[b] += p[0] == 0 && p[1] == 255 && p[2] == 0;
    }
  }
  ASSERT_GT(heights[0], 10);
  EXPECT_NEAR(static_cast<double>(heights[1]) / heights[0], 3.0, 0.1);
}

TEST(PngPlot, BoxPlotDrawsOneBoxPerGroupAndMarksOutliers) {
  BoxPlot plot;
  plot.groups = {{"x", {1, 2, 3, 4, 5}}, {"y", {1, 1.1, 1.2, 1.3, 9}}, {"empty", {}}};
  plot.rgb = 0x0000ff;
  const RgbImage image = RenderBoxPlot(plot);
  EXPECT_GT(CountColor(image, 0x0000ff), 500u);  // the boxes
  EXPECT_GT(CountColor(image, 0xd62728), 10u);   // 9 is an outlier of group y
  BoxPlot no_outliers = plot;
  no_outliers.groups.pop_back();
  no_outliers.groups[1].values.back() = 1.4;
  EXPECT_EQ(CountColor(RenderBoxPlot(no_outliers), 0xd62728), 0u);
}

// The file holds the image's own colours (OpenCV's encoder takes B, G, R; the image is R, G, B).
TEST(PngPlot, WritesThePixelsItWasGiven) {
  RgbImage image = BlankImage(40, 30, 0xffffff);
  FillRect(&image, 5, 5, 14, 14, 0xff0000);
  FillRect(&image, 20, 5, 29, 14, 0x0000ff);
  const std::string path =
      ::testing::TempDir() + "/gf_png_plot_" + std::to_string(getpid()) + "/pixels.png";
  WritePng(path, image);
  const cv::Mat read = cv::imread(path, cv::IMREAD_COLOR);  // B, G, R
  ASSERT_EQ(read.cols, 40);
  ASSERT_EQ(read.rows, 30);
  EXPECT_EQ(read.at<cv::Vec3b>(10, 10), cv::Vec3b(0, 0, 255));  // red
  EXPECT_EQ(read.at<cv::Vec3b>(10, 25), cv::Vec3b(255, 0, 0));  // blue
  EXPECT_EQ(read.at<cv::Vec3b>(25, 35), cv::Vec3b(255, 255, 255));
}

// Labels keep their case (the old 5×7 font drew everything in capitals), and text is measured.
TEST(PngPlot, TextIsMixedCaseAndMeasured) {
  const auto ink = [](const std::string& text) {
    RgbImage image = BlankImage(200, 40, 0xffffff);
    const int width = DrawText(&image, 5, 5, text, 0x000000);
    EXPECT_EQ(width, TextWidth(text));
    std::vector<uint8_t> dark;
    for (size_t i = 0; i < image.pixels.size(); i += 3) dark.push_back(image.pixels[i] < 128);
    return dark;
  };
  EXPECT_NE(ink("epoch"), ink("EPOCH"));
  EXPECT_GT(TextWidth("held-out accuracy"), TextWidth("acc"));
  EXPECT_GT(TextWidth("Title", 2), TextWidth("Title", 1));
}

// A half-transparent polygon mixes its colour with what is under it.
TEST(PngPlot, FillPolygonBlendsByOpacity) {
  RgbImage image = BlankImage(50, 50, 0xffffff);
  FillPolygon(&image, {{10, 10}, {40, 10}, {40, 40}, {10, 40}}, 0x000000, 0.5, 0x000000);
  const uint8_t* centre = &image.pixels[(25 * 50 + 25) * 3];
  EXPECT_NEAR(centre[0], 128, 2);
  const uint8_t* outside = &image.pixels[(45 * 50 + 45) * 3];
  EXPECT_EQ(outside[0], 255);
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
