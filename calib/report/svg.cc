#include "calib/report/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "models/base/quantity.h"

namespace calib::svg {
namespace {

const char* kColours[] = {"#c0504d", "#4f81bd", "#9bbb59", "#8064a2", "#f79646", "#4bacc6"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", x);
  return buf;
}

std::string Label(double x) {
  char buf[32];
  if (x != 0 && (std::abs(x) >= 1e4 || std::abs(x) < 1e-3)) {
    std::snprintf(buf, sizeof buf, "%.0e", x);
  } else {
    std::snprintf(buf, sizeof buf, "%g", x);
  }
  return buf;
}

// Round tick positions covering [lo, hi].
std::vector<double> Ticks(double lo, double hi) {
  if (!(hi > lo)) hi = lo + 1;
  const double raw = (hi - lo) / 5;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0 : v);
  return t;
}

// A plot area of width x height with margins, and the mapping of values.
class Canvas {
 public:
  Canvas(int width, int height, int left, int bottom, const std::string& title, int right = 20)
      : width_(width), height_(height), left_(left), bottom_(bottom), right_(right) {
    out_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
         << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
         << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
         << "<text x=\"" << width / 2 << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">" << Escape(title)
         << "</text>\n";
  }
  double x0() const { return left_; }
  double x1() const { return width_ - right_; }
  double y0() const { return height_ - bottom_; }  // bottom of the plot area
  double y1() const { return 28; }
  void SetX(double lo, double hi, bool log) { SetRange(lo, hi, log, &xlo_, &xhi_, &xlog_); }
  void SetY(double lo, double hi, bool log) { SetRange(lo, hi, log, &ylo_, &yhi_, &ylog_); }
  double X(double v) const { return x0() + (x1() - x0()) * Frac(v, xlo_, xhi_, xlog_); }
  double Y(double v) const { return y0() - (y0() - y1()) * Frac(v, ylo_, yhi_, ylog_); }
  std::ostringstream& out() { return out_; }

  void Axes(const std::string& x_label, const std::string& y_label, bool x_ticks = true) {
    out_ << "<rect x=\"" << x0() << "\" y=\"" << y1() << "\" width=\"" << x1() - x0() << "\" height=\"" << y0() - y1()
         << "\" fill=\"none\" stroke=\"#444\"/>\n";
    if (x_ticks) {
      for (double t : AxisTicks(xlo_, xhi_, xlog_)) {
        out_ << "<line x1=\"" << Num(X(t)) << "\" y1=\"" << y0() << "\" x2=\"" << Num(X(t)) << "\" y2=\"" << y0() + 4
             << "\" stroke=\"#444\"/><text x=\"" << Num(X(t)) << "\" y=\"" << y0() + 16 << "\" text-anchor=\"middle\">"
             << Label(t) << "</text>\n";
      }
    }
    for (double t : AxisTicks(ylo_, yhi_, ylog_)) {
      out_ << "<line x1=\"" << x0() - 4 << "\" y1=\"" << Num(Y(t)) << "\" x2=\"" << x1() << "\" y2=\"" << Num(Y(t))
           << "\" stroke=\"#ddd\"/><text x=\"" << x0() - 6 << "\" y=\"" << Num(Y(t) + 4) << "\" text-anchor=\"end\">"
           << Label(t) << "</text>\n";
    }
    out_ << "<text x=\"" << (x0() + x1()) / 2 << "\" y=\"" << height_ - 6 << "\" text-anchor=\"middle\">"
         << Escape(x_label) << "</text>\n";
    if (!y_label.empty()) {
      out_ << "<text transform=\"translate(12," << (y0() + y1()) / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
           << Escape(y_label) << "</text>\n";
    }
  }

  void Legend(const std::vector<std::string>& labels) {
    for (size_t i = 0; i < labels.size(); ++i) {
      const double y = y1() + 8 + 15 * static_cast<double>(i);
      out_ << "<rect x=\"" << x1() - 150 << "\" y=\"" << y << "\" width=\"10\" height=\"10\" fill=\"" << kColours[i % 6]
           << "\"/><text x=\"" << x1() - 135 << "\" y=\"" << y + 9 << "\">" << Escape(labels[i]) << "</text>\n";
    }
  }

  std::string Finish() {
    out_ << "</svg>\n";
    return out_.str();
  }

 private:
  static void SetRange(double lo, double hi, bool log, double* a, double* b, bool* l) {
    *l = log;
    if (log) {
      lo = std::pow(10.0, std::floor(std::log10(std::max(lo, 1e-300))));
      hi = std::pow(10.0, std::ceil(std::log10(std::max(hi, lo * 10))));
    } else if (!(hi > lo)) {
      hi = lo + 1;
    }
    *a = lo;
    *b = hi;
  }
  static double Frac(double v, double lo, double hi, bool log) {
    if (log) return (std::log10(std::max(v, lo)) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
    return (v - lo) / (hi - lo);
  }
  static std::vector<double> AxisTicks(double lo, double hi, bool log) {
    if (!log) return Ticks(lo, hi);
    std::vector<double> t;
    const int decades = static_cast<int>(std::round(std::log10(hi / lo)));
    const int every = std::max(1, decades / 6);
    for (int d = 0; d <= decades; d += every) t.push_back(lo * std::pow(10.0, d));
    return t;
  }
  int width_, height_, left_, bottom_, right_;
  double xlo_ = 0, xhi_ = 1, ylo_ = 0, yhi_ = 1;
  bool xlog_ = false, ylog_ = false;
  std::ostringstream out_;
};

// Panels (each a whole <svg> of `width` x `height`) in a grid of `columns`
// under a title: one image.
std::string Compose(const std::string& title, const std::vector<std::string>& panels, int width, int height,
                    int columns) {
  columns = std::max(1, std::min(columns, static_cast<int>(panels.size())));
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  const int top = 26, w = width * columns, h = top + height * rows;
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
      << " " << h << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" "
      << "fill=\"white\"/>\n<text x=\"" << w / 2 << "\" y=\"18\" text-anchor=\"middle\" font-size=\"14\" "
      << "font-weight=\"bold\">" << Escape(title) << "</text>\n";
  for (size_t i = 0; i < panels.size(); ++i) {
    out << "<g transform=\"translate(" << width * (static_cast<int>(i) % columns) << ","
        << top + height * (static_cast<int>(i) / columns) << ")\">\n" << panels[i] << "</g>\n";
  }
  out << "</svg>\n";
  return out.str();
}

// One histogram panel: counts over bins from 0 to the largest value, in one colour.
std::string HistogramPanelSvg(const HistogramPanel& p, int bins, const char* colour) {
  double top = 0;
  for (double v : p.values) top = std::max(top, v);
  if (!(top > 0)) top = 1;
  std::vector<int> counts(bins, 0);
  int most = 1;
  for (double v : p.values) most = std::max(most, ++counts[std::min(bins - 1, std::max(0, static_cast<int>(v / top * bins)))]);
  Canvas c(420, 300, 50, 40, p.label);
  c.SetX(0, top, false);
  c.SetY(0, most * 1.05, false);
  c.Axes(p.x_label, "samples");
  for (int b = 0; b < bins; ++b) {
    if (counts[b] == 0) continue;
    const double xa = c.X(top * b / bins), xb = c.X(top * (b + 1) / bins);
    c.out() << "<rect class=\"s\" x=\"" << Num(xa) << "\" y=\"" << Num(c.Y(counts[b])) << "\" width=\"" << Num(xb - xa)
            << "\" height=\"" << Num(c.y0() - c.Y(counts[b])) << "\" fill=\"" << colour << "\"/>\n";
  }
  std::vector<double> sorted = p.values;
  std::sort(sorted.begin(), sorted.end());
  if (!sorted.empty()) {
    const double median = sorted[sorted.size() / 2];
    c.out() << "<line x1=\"" << Num(c.X(median)) << "\" y1=\"" << c.y1() << "\" x2=\"" << Num(c.X(median)) << "\" y2=\""
            << c.y0() << "\" stroke=\"black\" stroke-dasharray=\"5,4\"/><text x=\"" << Num(c.X(median) + 4) << "\" y=\""
            << c.y1() + 12 << "\">median " << SignificantDigits(median) << "</text>\n";
  }
  return c.Finish();
}

// Viridis at t in [0, 1] (five stops, linear between them); a diverging
// blue-white-red at t in [-1, 1].
std::string Colour(double t, bool diverging) {
  static const double kViridis[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  static const double kDiverging[3][3] = {{33, 102, 172}, {247, 247, 247}, {178, 24, 43}};
  const int stops = diverging ? 3 : 5;
  const double (*map)[3] = diverging ? kDiverging : kViridis;
  double u = diverging ? (std::max(-1.0, std::min(1.0, t)) + 1) / 2 : std::max(0.0, std::min(1.0, t));
  u *= stops - 1;
  const int k = std::min(stops - 2, static_cast<int>(u));
  const double f = u - k;
  char buf[24];
  std::snprintf(buf, sizeof buf, "rgb(%d,%d,%d)", static_cast<int>(map[k][0] + f * (map[k + 1][0] - map[k][0])),
                static_cast<int>(map[k][1] + f * (map[k + 1][1] - map[k][1])),
                static_cast<int>(map[k][2] + f * (map[k + 1][2] - map[k][2])));
  return buf;
}

// The colour bar of [lo, hi] right of a dot panel's plot area.
void ColourBar(Canvas& c, double lo, double hi, bool diverging, const std::string& label) {
  const int steps = 24;
  const double x = c.x1() + 10, h = (c.y0() - c.y1()) / steps;
  for (int i = 0; i < steps; ++i) {
    const double t = (i + 0.5) / steps;
    c.out() << "<rect x=\"" << Num(x) << "\" y=\"" << Num(c.y0() - (i + 1) * h) << "\" width=\"12\" height=\""
            << Num(h + 0.5) << "\" fill=\"" << Colour(diverging ? 2 * t - 1 : t, diverging) << "\"/>\n";
  }
  for (double v : Ticks(lo, hi)) {
    const double y = c.y0() - (c.y0() - c.y1()) * (v - lo) / (hi - lo);
    c.out() << "<text x=\"" << Num(x + 15) << "\" y=\"" << Num(y + 4) << "\">" << Label(v) << "</text>\n";
  }
  c.out() << "<text transform=\"translate(" << Num(x + 58) << "," << (c.y0() + c.y1()) / 2
          << ") rotate(-90)\" text-anchor=\"middle\">" << Escape(label) << "</text>\n";
}

// [lo, hi] widened about its middle to `span`.
void Widen(double* lo, double* hi, double span) {
  const double mid = (*lo + *hi) / 2;
  *lo = mid - span / 2;
  *hi = mid + span / 2;
}

std::string DotPanelSvg(const DotPanel& p) {
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300, vlo = 1e300, vhi = -1e300;
  auto extend = [&](const std::vector<double>& x, const std::vector<double>& y) {
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
      xlo = std::min(xlo, x[i]), xhi = std::max(xhi, x[i]), ylo = std::min(ylo, y[i]), yhi = std::max(yhi, y[i]);
    }
  };
  extend(p.x, p.y);
  extend(p.back_x, p.back_y);
  for (double v : p.value) vlo = std::min(vlo, v), vhi = std::max(vhi, v);
  if (xlo > xhi) xlo = ylo = 0, xhi = yhi = 1;
  if (vlo > vhi) vlo = 0, vhi = 1;
  if (p.diverging) vhi = std::max(std::abs(vlo), std::abs(vhi)), vlo = -vhi;
  else vlo = std::min(vlo, 0.0);
  if (!(vhi > vlo)) vhi = vlo + 1;
  Canvas c(420, 360, 56, 40, p.title, 92);
  // One scale on both axes, with a margin of 5 %.
  const double pw = c.x1() - c.x0(), ph = c.y0() - c.y1();
  const double scale = std::min(pw / std::max(1.05 * (xhi - xlo), 1e-9), ph / std::max(1.05 * (yhi - ylo), 1e-9));
  Widen(&xlo, &xhi, pw / scale);
  Widen(&ylo, &yhi, ph / scale);
  c.SetX(xlo, xhi, false);
  c.SetY(ylo, yhi, false);
  c.Axes(p.x_label, p.y_label);
  for (size_t i = 0; i < p.back_x.size() && i < p.back_y.size(); ++i) {
    c.out() << "<circle class=\"b\" cx=\"" << Num(c.X(p.back_x[i])) << "\" cy=\"" << Num(c.Y(p.back_y[i]))
            << "\" r=\"1.5\" fill=\"#ccc\"/>\n";
  }
  std::vector<size_t> order(std::min(p.x.size(), std::min(p.y.size(), p.value.size())));
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return (p.diverging ? std::abs(p.value[a]) : p.value[a]) < (p.diverging ? std::abs(p.value[b]) : p.value[b]);
  });
  for (size_t i : order) {
    const double t = p.diverging ? p.value[i] / vhi : (p.value[i] - vlo) / (vhi - vlo);
    c.out() << "<circle class=\"s\" cx=\"" << Num(c.X(p.x[i])) << "\" cy=\"" << Num(c.Y(p.y[i]))
            << "\" r=\"3.5\" fill=\"" << Colour(t, p.diverging) << "\" stroke=\"#333\" stroke-width=\"0.4\"/>\n";
  }
  ColourBar(c, vlo, vhi, p.diverging, p.value_label);
  return c.Finish();
}

}  // namespace

std::string LogBars(const std::string& title, const std::string& x_label, const std::string& y_label,
                    const std::vector<double>& values, int highlight_from, double line, const std::string& line_label) {
  double lo = 1e300, hi = 0;
  for (double v : values) {
    if (v > 0) lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (line > 0) lo = std::min(lo, line * 0.1);
  if (!(hi > 0)) hi = lo = 1;
  const double floor = lo;  // zero values drawn down to the axis
  Canvas c(640, 360, 64, 40, title);
  const int n = static_cast<int>(values.size());
  c.SetX(0.5, n + 0.5, false);
  c.SetY(floor, hi, true);
  c.Axes(x_label, y_label);
  const double w = 0.8 * (c.X(1.5) - c.X(0.5));
  for (int i = 0; i < n; ++i) {
    const double v = std::max(values[i], floor);
    c.out() << "<rect x=\"" << Num(c.X(i + 1) - w / 2) << "\" y=\"" << Num(c.Y(v)) << "\" width=\"" << Num(w)
            << "\" height=\"" << Num(c.y0() - c.Y(v)) << "\" fill=\"" << (i >= highlight_from ? kColours[0] : kColours[1])
            << "\"/>\n";
  }
  if (line > 0) {
    c.out() << "<line x1=\"" << c.x0() << "\" y1=\"" << Num(c.Y(line)) << "\" x2=\"" << c.x1() << "\" y2=\""
            << Num(c.Y(line)) << "\" stroke=\"black\" stroke-dasharray=\"5,4\"/><text x=\"" << c.x1() - 4 << "\" y=\""
            << Num(c.Y(line) - 4) << "\" text-anchor=\"end\">" << Escape(line_label) << "</text>\n";
  }
  return c.Finish();
}

std::string Heatmap(const std::string& title, const std::vector<std::string>& names,
                    const std::vector<std::vector<double>>& matrix) {
  const int n = static_cast<int>(names.size());
  const int cell = std::max(6, std::min(18, 600 / std::max(n, 1)));
  const int label = 130, size = label + cell * n + 70;
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size << "\" height=\"" << size << "\" viewBox=\"0 0 "
      << size << " " << size << "\" font-family=\"sans-serif\" font-size=\"" << std::max(5, cell - 4) << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"" << size / 2
      << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">" << Escape(title) << "</text>\n";
  const int top = 30;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double v = std::max(-1.0, std::min(1.0, matrix[i][j]));
      // Blue for -1, white for 0, red for +1.
      const int r = static_cast<int>(v > 0 ? 255 : 255 * (1 + v)), b = static_cast<int>(v < 0 ? 255 : 255 * (1 - v));
      const int g = static_cast<int>(255 * (1 - std::abs(v)));
      out << "<rect x=\"" << label + j * cell << "\" y=\"" << top + i * cell << "\" width=\"" << cell << "\" height=\""
          << cell << "\" fill=\"rgb(" << r << "," << g << "," << b << ")\"><title>" << Escape(names[i]) << " / "
          << Escape(names[j]) << ": " << Label(matrix[i][j]) << "</title></rect>\n";
    }
    out << "<text x=\"" << label - 4 << "\" y=\"" << top + i * cell + cell - 2 << "\" text-anchor=\"end\">"
        << Escape(names[i]) << "</text>\n";
  }
  out << "<text x=\"" << label << "\" y=\"" << top + n * cell + 16
      << "\" font-size=\"11\">blue -1, white 0, red +1 (hover a cell for its value)</text>\n</svg>\n";
  return out.str();
}

std::string RangeBars(const std::string& title, const std::string& x_label, const std::vector<RangeBar>& bars,
                      bool log_x) {
  double lo = 1e300, hi = 0;
  for (const RangeBar& b : bars) {
    lo = std::min(lo, b.low > 0 ? b.low : b.value);
    hi = std::max(hi, b.high);
  }
  if (!(hi > 0)) hi = 1, lo = 0.1;
  const int row = 18, left = 300;
  const int height = 60 + row * static_cast<int>(bars.size());
  Canvas c(780, height, left, 36, title);
  c.SetX(log_x ? lo : 0, hi, log_x);
  c.SetY(0, static_cast<double>(bars.size()), false);
  c.out() << "<rect x=\"" << c.x0() << "\" y=\"" << c.y1() << "\" width=\"" << c.x1() - c.x0() << "\" height=\""
          << c.y0() - c.y1() << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (size_t i = 0; i < bars.size(); ++i) {
    const RangeBar& b = bars[i];
    const double y = c.Y(static_cast<double>(bars.size() - i) - 0.5);
    const double from = log_x ? c.X(lo) : c.X(0);
    c.out() << "<rect x=\"" << Num(from) << "\" y=\"" << Num(y - 6) << "\" width=\"" << Num(c.X(b.value) - from)
            << "\" height=\"12\" fill=\"" << (b.marked ? kColours[0] : kColours[1]) << "\"/>\n<line x1=\""
            << Num(c.X(b.low)) << "\" y1=\"" << Num(y) << "\" x2=\"" << Num(c.X(b.high)) << "\" y2=\"" << Num(y)
            << "\" stroke=\"black\"/>\n<text x=\"" << c.x0() - 6 << "\" y=\"" << Num(y + 4)
            << "\" text-anchor=\"end\">" << Escape(b.label) << "</text>\n";
  }
  c.SetY(0, 1, false);
  std::ostringstream& o = c.out();
  for (double t : log_x ? std::vector<double>() : Ticks(0, hi)) {
    o << "<text x=\"" << Num(c.X(t)) << "\" y=\"" << c.y0() + 14 << "\" text-anchor=\"middle\">" << Label(t) << "</text>\n";
  }
  if (log_x) {
    for (double t = c.X(lo) > 0 ? std::pow(10.0, std::floor(std::log10(lo))) : 1; t <= hi * 10; t *= 10) {
      if (t < lo || t > std::pow(10.0, std::ceil(std::log10(hi)))) continue;
      o << "<text x=\"" << Num(c.X(t)) << "\" y=\"" << c.y0() + 14 << "\" text-anchor=\"middle\">" << Label(t)
        << "</text>\n";
    }
  }
  o << "<text x=\"" << (c.x0() + c.x1()) / 2 << "\" y=\"" << height - 6 << "\" text-anchor=\"middle\">"
    << Escape(x_label) << "</text>\n";
  return c.Finish();
}

std::string Lines(const std::string& title, const std::string& x_label, const std::string& y_label,
                  const std::vector<Line>& lines, bool log_x, bool log_y) {
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  for (const Line& l : lines) {
    for (size_t i = 0; i < l.x.size(); ++i) {
      xlo = std::min(xlo, l.x[i]);
      xhi = std::max(xhi, l.x[i]);
      ylo = std::min(ylo, l.y[i]);
      yhi = std::max(yhi, l.y[i]);
    }
  }
  if (xlo > xhi) xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  Canvas c(640, 380, 64, 40, title);
  c.SetX(xlo, xhi, log_x);
  c.SetY(log_y ? ylo : std::min(0.0, ylo), yhi * (log_y ? 1 : 1.05), log_y);
  c.Axes(x_label, y_label);
  std::vector<std::string> labels;
  for (size_t k = 0; k < lines.size(); ++k) {
    const Line& l = lines[k];
    labels.push_back(l.label);
    std::string points;
    for (size_t i = 0; i < l.x.size(); ++i) points += Num(c.X(l.x[i])) + "," + Num(c.Y(l.y[i])) + " ";
    c.out() << "<polyline points=\"" << points << "\" fill=\"none\" stroke=\"" << kColours[k % 6]
            << "\" stroke-width=\"2\"/>\n";
    for (size_t i = 0; i < l.x.size(); ++i) {
      c.out() << "<circle cx=\"" << Num(c.X(l.x[i])) << "\" cy=\"" << Num(c.Y(l.y[i])) << "\" r=\"3\" fill=\""
              << kColours[k % 6] << "\"/>\n";
    }
  }
  c.Legend(labels);
  return c.Finish();
}

std::string HistogramPanels(const std::string& title, const std::vector<HistogramPanel>& panels, int bins) {
  std::vector<std::string> svgs;
  for (size_t k = 0; k < panels.size(); ++k) svgs.push_back(HistogramPanelSvg(panels[k], bins, kColours[k % 6]));
  return Compose(title, svgs, 420, 300, static_cast<int>(panels.size()));
}

std::string DotPanels(const std::string& title, const std::vector<DotPanel>& panels, int columns) {
  std::vector<std::string> svgs;
  for (const DotPanel& p : panels) svgs.push_back(DotPanelSvg(p));
  return Compose(title, svgs, 420, 360, columns);
}

std::string Stems(const std::string& title,
                  const std::string& x_label,
                  const std::string& y_label,
                  const std::vector<double>& values,
                  double line,
                  const std::string& line_label) {
  double hi = line;
  for (double v : values) hi = std::max(hi, v);
  if (!(hi > 0)) hi = 1;
  Canvas c(840, 320, 56, 40, title);
  const int n = static_cast<int>(values.size());
  c.SetX(0.5, n + 0.5, false);
  c.SetY(0, hi * 1.05, false);
  c.Axes(x_label, y_label);
  const double w = std::max(0.6, 0.8 * (c.X(1.5) - c.X(0.5)));
  for (int i = 0; i < n; ++i) {
    c.out() << "<line class=\"s\" x1=\"" << Num(c.X(i + 1)) << "\" y1=\"" << c.y0() << "\" x2=\"" << Num(c.X(i + 1))
            << "\" y2=\"" << Num(c.Y(std::max(values[i], 0.0))) << "\" stroke=\"" << kColours[1] << "\" stroke-width=\""
            << Num(w) << "\"/>\n";
  }
  if (line > 0) {
    c.out() << "<line x1=\"" << c.x0() << "\" y1=\"" << Num(c.Y(line)) << "\" x2=\"" << c.x1() << "\" y2=\""
            << Num(c.Y(line)) << "\" stroke=\"black\" stroke-dasharray=\"5,4\"/><text x=\"" << c.x1() - 4 << "\" y=\""
            << c.y1() + 14 << "\" text-anchor=\"end\">dashed: " << Escape(line_label) << "</text>\n";
  }
  return c.Finish();
}

}  // namespace calib::svg
