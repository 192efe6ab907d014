#include "core/png_plot.h"

#include "core/file_utils.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace gf {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// The image's pixels as an OpenCV matrix, shared, not copied. Its channels are R, G, B (OpenCV's
// own order is B, G, R: colours are given as (r, g, b) here and swapped only for the encoder).
cv::Mat View(RgbImage* image) {
  return cv::Mat(image->height, image->width, CV_8UC3, image->pixels.data());
}

cv::Scalar Colour(uint32_t rgb) {
  return cv::Scalar((rgb >> 16) & 0xff, (rgb >> 8) & 0xff, rgb & 0xff);
}

double FontScale(int scale) { return 0.4 * scale; }
int FontThickness(int scale) { return scale > 1 ? 2 : 1; }

// Drawing on one image, clipped to it: the plots' pen.
class Canvas {
 public:
  explicit Canvas(RgbImage* image) : image_(image), mat_(View(image)) {}

  void Rect(int x0, int y0, int x1, int y1, uint32_t rgb) {
    cv::rectangle(mat_, cv::Point(x0, y0), cv::Point(x1, y1), Colour(rgb), cv::FILLED);
  }
  void Line(double x0, double y0, double x1, double y1, uint32_t rgb, int thickness) {
    // Sub-pixel end points (4 fractional bits), anti-aliased.
    constexpr int kShift = 4;
    const auto fixed = [](double v) { return static_cast<int>(std::lround(v * (1 << kShift))); };
    cv::line(mat_,
             cv::Point(fixed(x0), fixed(y0)),
             cv::Point(fixed(x1), fixed(y1)),
             Colour(rgb),
             std::max(thickness, 1),
             cv::LINE_AA,
             kShift);
  }
  void Disc(double x, double y, double radius, uint32_t rgb) {
    cv::circle(mat_,
               cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))),
               std::max(1, static_cast<int>(std::lround(radius))),
               Colour(rgb),
               cv::FILLED,
               cv::LINE_AA);
  }
  // Text with its top-left corner at (x, y); returns the width drawn. Vertical text reads upwards,
  // (x, y) then being the top-left of its turned box's lower end.
  int Text(
      int x, int y, const std::string& text, uint32_t rgb, int scale = 1, bool vertical = false) {
    int baseline = 0;
    const cv::Size size =
        cv::getTextSize(text, kFont, FontScale(scale), FontThickness(scale), &baseline);
    if (text.empty()) return 0;
    if (!vertical) {
      cv::putText(mat_,
                  text,
                  cv::Point(x, y + size.height),
                  kFont,
                  FontScale(scale),
                  Colour(rgb),
                  FontThickness(scale),
                  cv::LINE_AA);
      return size.width;
    }
    // Drawn on white, turned a quarter left, and laid over the image keeping the darker pixel
    // (the plots' backgrounds are white).
    cv::Mat label(size.height + baseline + 2, size.width + 2, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label,
                text,
                cv::Point(1, size.height + 1),
                kFont,
                FontScale(scale),
                Colour(rgb),
                FontThickness(scale),
                cv::LINE_AA);
    cv::Mat turned;
    cv::rotate(label, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
    const cv::Rect target = cv::Rect(x, y - turned.rows, turned.cols, turned.rows) &
                            cv::Rect(0, 0, mat_.cols, mat_.rows);
    if (target.area() > 0) {
      const cv::Rect source(
          target.x - x, target.y - (y - turned.rows), target.width, target.height);
      cv::Mat region = mat_(target);
      cv::min(region, turned(source), region);
    }
    return size.width;
  }

 private:
  RgbImage* image_;
  cv::Mat mat_;
};

}  // namespace

int TextWidth(const std::string& text, int scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, FontScale(scale), FontThickness(scale), &baseline).width;
}

namespace {

// A "nice" tick step (1, 2 or 5 × 10^k) giving about `target` ticks over [lo, hi].
double TickStep(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(target, 1);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw) return m * power;
  return 10.0 * power;
}

std::string TickLabel(double value, double step) {
  char buffer[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(
      buffer, sizeof(buffer), "%.*f", decimals, std::abs(value) < step * 1e-6 ? 0.0 : value);
  return buffer;
}

void DataRange(const LinePlot& plot, bool x_axis, double* lo, double* hi) {
  const double given_lo = x_axis ? plot.x_min : plot.y_min;
  const double given_hi = x_axis ? plot.x_max : plot.y_max;
  if (given_lo < given_hi) {
    *lo = given_lo;
    *hi = given_hi;
    return;
  }
  *lo = INFINITY;
  *hi = -INFINITY;
  for (const PlotSeries& s : plot.series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double v = x_axis ? s.x[i] : s.y[i];
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      *lo = std::min(*lo, v);
      *hi = std::max(*hi, v);
    }
  if (!(*lo <= *hi)) {
    *lo = 0.0;
    *hi = 1.0;
  }
  if (*hi - *lo < 1e-12) {
    *lo -= 0.5;
    *hi += 0.5;
  } else if (!x_axis) {
    const double margin = 0.05 * (*hi - *lo);
    *lo -= margin;
    *hi += margin;
  }
}

}  // namespace

RgbImage RenderLinePlot(const LinePlot& plot) {
  RgbImage image;
  image.width = std::max(plot.width, 200);
  image.height = std::max(plot.height, 150);
  image.pixels.assign(static_cast<size_t>(image.width) * image.height * 3, 255);
  Canvas canvas(&image);
  const uint32_t kInk = 0x202020, kGrid = 0xe0e0e0;
  const int left = 70, right = image.width - 20, top = 40, bottom = image.height - 50;
  double x_lo, x_hi, y_lo, y_hi;
  DataRange(plot, true, &x_lo, &x_hi);
  DataRange(plot, false, &y_lo, &y_hi);
  auto px = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * (right - left); };
  auto py = [&](double y) { return bottom - (y - y_lo) / (y_hi - y_lo) * (bottom - top); };
  // Grid and tick labels.
  const double x_step = TickStep(x_lo, x_hi, 8), y_step = TickStep(y_lo, y_hi, 6);
  for (double x = std::ceil(x_lo / x_step - 1e-9) * x_step; x <= x_hi + 1e-9 * x_step;
       x += x_step) {
    const int u = static_cast<int>(std::lround(px(x)));
    canvas.Rect(u, top, u, bottom, kGrid);
    const std::string label = TickLabel(x, x_step);
    canvas.Text(u - TextWidth(label) / 2, bottom + 6, label, kInk);
  }
  for (double y = std::ceil(y_lo / y_step - 1e-9) * y_step; y <= y_hi + 1e-9 * y_step;
       y += y_step) {
    const int v = static_cast<int>(std::lround(py(y)));
    canvas.Rect(left, v, right, v, kGrid);
    const std::string label = TickLabel(y, y_step);
    canvas.Text(left - 6 - TextWidth(label), v - 5, label, kInk);
  }
  canvas.Rect(left, top, left, bottom, kInk);
  canvas.Rect(left, bottom, right, bottom, kInk);
  canvas.Rect(right, top, right, bottom, kInk);
  canvas.Rect(left, top, right, top, kInk);
  // Series.
  for (const PlotSeries& s : plot.series) {
    bool have_last = false;
    double lu = 0, lv = 0;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have_last = false;
        continue;
      }
      const double u = px(s.x[i]), v = py(std::clamp(s.y[i], y_lo, y_hi));
      if (have_last) canvas.Line(lu, lv, u, v, s.rgb, 2);
      canvas.Rect(int(std::lround(u)) - 2,
                  int(std::lround(v)) - 2,
                  int(std::lround(u)) + 2,
                  int(std::lround(v)) + 2,
                  s.rgb);
      lu = u;
      lv = v;
      have_last = true;
    }
  }
  // Title, labels, legend.
  canvas.Text((image.width - TextWidth(plot.title, 2)) / 2, 10, plot.title, kInk, 2);
  canvas.Text((left + right - TextWidth(plot.x_label)) / 2, bottom + 24, plot.x_label, kInk);
  canvas.Text(12, (top + bottom + TextWidth(plot.y_label)) / 2, plot.y_label, kInk, 1, true);
  // Legend in the lower right corner, on a white box with a thin border.
  constexpr int kRow = 17;
  int widest = 0;
  for (const PlotSeries& s : plot.series) widest = std::max(widest, TextWidth(s.name));
  if (!plot.series.empty()) {
    const int box_top = bottom - 8 - kRow * static_cast<int>(plot.series.size());
    const int box_left = right - 16 - widest - 34;
    canvas.Rect(box_left, box_top, right - 6, bottom - 4, 0xffffff);
    int legend_y = box_top + 5;
    for (const PlotSeries& s : plot.series) {
      canvas.Rect(box_left + 6, legend_y + 4, box_left + 24, legend_y + 6, s.rgb);
      canvas.Text(box_left + 30, legend_y, s.name, kInk);
      legend_y += kRow;
    }
  }
  return image;
}

namespace {

// Axes, a y grid with tick labels, the title and the y label for the category charts; returns
// the y-to-pixel map through lo/hi and the plot box.
struct CategoryFrame {
  int left = 70, right = 0, top = 40, bottom = 0;
  double lo = 0.0, hi = 1.0;
  double Y(double y) const { return bottom - (y - lo) / (hi - lo) * (bottom - top); }
};

CategoryFrame DrawCategoryFrame(Canvas& canvas,
                                const RgbImage& image,
                                const std::string& title,
                                const std::string& y_label,
                                double lo,
                                double hi) {
  const uint32_t kInk = 0x202020, kGrid = 0xe0e0e0;
  CategoryFrame f;
  f.right = image.width - 20;
  f.bottom = image.height - 60;
  f.lo = lo;
  f.hi = hi > lo ? hi : lo + 1.0;
  const double step = TickStep(f.lo, f.hi, 6);
  for (double y = std::ceil(f.lo / step - 1e-9) * step; y <= f.hi + 1e-9 * step; y += step) {
    const int v = static_cast<int>(std::lround(f.Y(y)));
    canvas.Rect(f.left, v, f.right, v, kGrid);
    const std::string label = TickLabel(y, step);
    canvas.Text(f.left - 6 - TextWidth(label), v - 5, label, kInk);
  }
  canvas.Rect(f.left, f.top, f.left, f.bottom, kInk);
  canvas.Rect(f.left, f.bottom, f.right, f.bottom, kInk);
  canvas.Text((image.width - TextWidth(title, 2)) / 2, 10, title, kInk, 2);
  canvas.Text(12, (f.top + f.bottom + TextWidth(y_label)) / 2, y_label, kInk, 1, true);
  return f;
}

}  // namespace

RgbImage RenderBarChart(const BarChart& chart) {
  RgbImage image = BlankImage(std::max(chart.width, 200), std::max(chart.height, 150));
  Canvas canvas(&image);
  double hi = chart.y_max;
  if (!(hi > 0)) {
    for (double v : chart.values) hi = std::isfinite(v) ? std::max(hi, v) : hi;
    hi = hi > 0 ? hi * 1.1 : 1.0;
  }
  const CategoryFrame f = DrawCategoryFrame(canvas, image, chart.title, chart.y_label, 0.0, hi);
  const size_t n = chart.categories.size();
  const double slot = n ? double(f.right - f.left) / n : 0.0;
  for (size_t i = 0; i < n; ++i) {
    const int center = static_cast<int>(f.left + (i + 0.5) * slot);
    const int half = static_cast<int>(slot * 0.3);
    const double v = i < chart.values.size() ? chart.values[i] : NAN;
    if (std::isfinite(v)) {
      const int top = static_cast<int>(std::lround(f.Y(std::min(v, f.hi))));
      canvas.Rect(center - half, top, center + half, f.bottom - 1, chart.rgb);
      char text[32];
      std::snprintf(text, sizeof(text), "%.3g", v);
      canvas.Text(center - TextWidth(text) / 2, top - 12, text, 0x202020);
    }
    canvas.Text(
        center - TextWidth(chart.categories[i]) / 2, f.bottom + 8, chart.categories[i], 0x202020);
  }
  return image;
}

RgbImage RenderBoxPlot(const BoxPlot& plot) {
  RgbImage image = BlankImage(std::max(plot.width, 200), std::max(plot.height, 150));
  Canvas canvas(&image);
  std::vector<std::vector<double>> groups;
  double lo = INFINITY, hi = -INFINITY;
  for (const BoxGroup& g : plot.groups) {
    std::vector<double> v;
    for (double x : g.values)
      if (std::isfinite(x)) v.push_back(x);
    std::sort(v.begin(), v.end());
    if (!v.empty()) lo = std::min(lo, v.front()), hi = std::max(hi, v.back());
    groups.push_back(v);
  }
  if (std::isfinite(plot.reference_line)) {
    lo = std::min(lo, plot.reference_line);
    hi = std::max(hi, plot.reference_line);
  }
  if (!(lo <= hi)) lo = 0.0, hi = 1.0;
  const double margin = hi > lo ? 0.08 * (hi - lo) : 0.5;
  const CategoryFrame f =
      DrawCategoryFrame(canvas, image, plot.title, plot.y_label, lo - margin, hi + margin);
  if (std::isfinite(plot.reference_line)) {
    const int v = static_cast<int>(std::lround(f.Y(plot.reference_line)));
    for (int x = f.left; x < f.right; x += 8) canvas.Rect(x, v, x + 3, v, 0x909090);
  }
  const auto quantile = [](const std::vector<double>& v, double q) {
    const double pos = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(pos);
    return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v[i];
  };
  const size_t n = groups.size();
  const double slot = n ? double(f.right - f.left) / n : 0.0;
  for (size_t i = 0; i < n; ++i) {
    const int center = static_cast<int>(f.left + (i + 0.5) * slot);
    const int half = static_cast<int>(slot * 0.25);
    const std::vector<double>& v = groups[i];
    const std::string label = plot.groups[i].name + " (" + std::to_string(v.size()) + ")";
    canvas.Text(center - TextWidth(label) / 2, f.bottom + 8, label, 0x202020);
    if (v.empty()) continue;
    const double q1 = quantile(v, 0.25), q2 = quantile(v, 0.5), q3 = quantile(v, 0.75);
    const double iqr = q3 - q1;
    double w_lo = q1, w_hi = q3;
    for (double x : v) {
      if (x >= q1 - 1.5 * iqr) w_lo = std::min(w_lo, x);
      if (x <= q3 + 1.5 * iqr) w_hi = std::max(w_hi, x);
    }
    const auto y = [&](double value) { return static_cast<int>(std::lround(f.Y(value))); };
    canvas.Rect(center, y(w_hi), center, y(q3), 0x202020);
    canvas.Rect(center, y(q1), center, y(w_lo), 0x202020);
    canvas.Rect(center - half / 2, y(w_hi), center + half / 2, y(w_hi), 0x202020);
    canvas.Rect(center - half / 2, y(w_lo), center + half / 2, y(w_lo), 0x202020);
    canvas.Rect(center - half, y(q3), center + half, y(q1), plot.rgb);
    canvas.Rect(center - half, y(q2) - 1, center + half, y(q2) + 1, 0x202020);
    for (double x : v) {
      if (x < w_lo || x > w_hi) canvas.Rect(center - 2, y(x) - 2, center + 2, y(x) + 2, 0xd62728);
    }
  }
  return image;
}

RgbImage BlankImage(int width, int height, uint32_t rgb) {
  RgbImage image;
  image.width = std::max(width, 1);
  image.height = std::max(height, 1);
  image.pixels.resize(static_cast<size_t>(image.width) * image.height * 3);
  for (size_t i = 0; i < image.pixels.size(); i += 3) {
    image.pixels[i] = static_cast<uint8_t>(rgb >> 16);
    image.pixels[i + 1] = static_cast<uint8_t>(rgb >> 8);
    image.pixels[i + 2] = static_cast<uint8_t>(rgb);
  }
  return image;
}

void FillRect(RgbImage* image, int x0, int y0, int x1, int y1, uint32_t rgb) {
  Canvas(image).Rect(x0, y0, x1, y1, rgb);
}

void DrawLine(
    RgbImage* image, double x0, double y0, double x1, double y1, uint32_t rgb, int thickness) {
  Canvas(image).Line(x0, y0, x1, y1, rgb, thickness);
}

int DrawText(RgbImage* image, int x, int y, const std::string& text, uint32_t rgb, int scale) {
  return Canvas(image).Text(x, y, text, rgb, scale);
}

void FillPolygon(RgbImage* image,
                 const std::vector<std::pair<double, double>>& points,
                 uint32_t rgb,
                 double opacity,
                 uint32_t outline) {
  if (points.size() < 3) return;
  constexpr int kShift = 4;
  std::vector<cv::Point> polygon;
  for (const auto& [x, y] : points) {
    polygon.emplace_back(static_cast<int>(std::lround(x * (1 << kShift))),
                         static_cast<int>(std::lround(y * (1 << kShift))));
  }
  cv::Mat mat = View(image);
  const cv::Rect box = cv::boundingRect(polygon);
  const cv::Rect area =
      cv::Rect(
          box.x >> kShift, box.y >> kShift, (box.width >> kShift) + 2, (box.height >> kShift) + 2) &
      cv::Rect(0, 0, mat.cols, mat.rows);
  if (area.area() == 0) return;
  // Blend only the polygon's bounding box: the fill is drawn on a copy of it.
  cv::Mat region = mat(area);
  cv::Mat filled = region.clone();
  std::vector<cv::Point> local;
  for (const cv::Point& p : polygon) {
    local.emplace_back(p.x - (area.x << kShift), p.y - (area.y << kShift));
  }
  cv::fillConvexPoly(filled, local, Colour(rgb), cv::LINE_AA, kShift);
  const double a = std::clamp(opacity, 0.0, 1.0);
  cv::addWeighted(filled, a, region, 1.0 - a, 0.0, region);
  cv::polylines(region, local, true, Colour(outline), 1, cv::LINE_AA, kShift);
}

void FillCircle(RgbImage* image, double x, double y, double radius, uint32_t rgb) {
  Canvas(image).Disc(x, y, radius, rgb);
}

void WritePng(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::runtime_error(path + ": image size does not match its pixels");
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);  // the encoder's channel order
  std::vector<uchar> encoded;
  if (!cv::imencode(".png", bgr, encoded)) {
    throw std::runtime_error(path + ": OpenCV could not encode the image as PNG");
  }
  WriteFileAtomically(path, std::string(encoded.begin(), encoded.end()));
}

void WriteLinePlotPng(const std::string& path, const LinePlot& plot) {
  WritePng(path, RenderLinePlot(plot));
}

}  // namespace gf
