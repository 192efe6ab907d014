// PNG plots (learning curves, evaluation figures) and the drawing primitives of the renders, drawn
// with OpenCV (imgproc: anti-aliased lines and Hershey text, mixed case; imgcodecs: PNG).
//
// Line plots have axes with numbered ticks, one polyline with point markers per series, a title,
// axis labels and a legend; bar charts and box plots share their frame. Images stay a plain RGB
// buffer (RgbImage), so that callers need no OpenCV header. Files are written atomically.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gf {

struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;  // same size as x; non-finite points are skipped
  uint32_t rgb = 0x1f77b4;
};

struct LinePlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<PlotSeries> series;
  // Axis ranges; when min ≥ max the range is taken from the data (with a margin).
  double x_min = 0.0, x_max = 0.0;
  double y_min = 0.0, y_max = 0.0;
  int width = 800;
  int height = 500;
};

// An RGB image, row-major, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
};

RgbImage RenderLinePlot(const LinePlot& plot);

// One bar per category, labelled with its value.
struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> categories;
  std::vector<double> values;  // one per category
  double y_max = 0.0;          // 0: from the data
  uint32_t rgb = 0x1f77b4;
  int width = 800;
  int height = 500;
};

// Box plots side by side: median, quartiles, whiskers to the extremes within 1.5 IQR, outliers as
// dots, and the group's count under its name.
struct BoxGroup {
  std::string name;
  std::vector<double> values;  // non-finite values are skipped
};
struct BoxPlot {
  std::string title;
  std::string y_label;
  std::vector<BoxGroup> groups;
  double reference_line = NAN;  // a dashed horizontal line (e.g. 1 for ratios), NaN: none
  uint32_t rgb = 0x1f77b4;
  int width = 800;
  int height = 500;
};

RgbImage RenderBarChart(const BarChart& chart);

// Drawing primitives for renderings, clipped to the image.
RgbImage BlankImage(int width, int height, uint32_t rgb = 0xffffff);
void FillRect(RgbImage* image, int x0, int y0, int x1, int y1, uint32_t rgb);
void DrawLine(
    RgbImage* image, double x0, double y0, double x1, double y1, uint32_t rgb, int thickness = 1);
// Text in OpenCV's sans-serif Hershey font, anti-aliased; `scale` 1 is 11 px capitals, 2 is
// twice that; (x, y) the top-left corner. Returns the width drawn, in pixels.
int DrawText(RgbImage* image, int x, int y, const std::string& text, uint32_t rgb, int scale = 1);
// The width DrawText would draw `text` with.
int TextWidth(const std::string& text, int scale = 1);
// A filled convex polygon blended over the image with `opacity` in [0, 1], then outlined
// (anti-aliased, `outline` colour, 1 px).
void FillPolygon(RgbImage* image,
                 const std::vector<std::pair<double, double>>& points,
                 uint32_t rgb,
                 double opacity,
                 uint32_t outline);
// A filled disc.
void FillCircle(RgbImage* image, double x, double y, double radius, uint32_t rgb);
RgbImage RenderBoxPlot(const BoxPlot& plot);
// Writes an 8-bit RGB PNG atomically; throws std::runtime_error naming the file on failure.
void WritePng(const std::string& path, const RgbImage& image);
void WriteLinePlotPng(const std::string& path, const LinePlot& plot);

}  // namespace gf
