// Charts for the reports, drawn as SVG by the program itself: no plotting
// subprocess, milliseconds per chart, and files that both report.md (as
// images) and report.html (inlined) show. Axes with ticks, log scales where
// asked, a legend; colours fixed per series so that reports compare.
#pragma once

#include <string>
#include <vector>

namespace calib::svg {

struct Series {
  std::string label;
  std::vector<double> values;
};

// Histograms of several series over shared bins from 0 to the largest value.
std::string Histogram(const std::string& title, const std::string& x_label, const std::vector<Series>& series,
                      int bins = 40);

// Bars on a log axis; bars from `highlight_from` on are drawn in the second
// colour; a dashed line at `line` (<= 0: none) labelled `line_label`.
std::string LogBars(const std::string& title, const std::string& x_label, const std::string& y_label,
                    const std::vector<double>& values, int highlight_from, double line, const std::string& line_label);

// A matrix of values in [-1, 1] (correlations) with the names on both axes.
std::string Heatmap(const std::string& title, const std::vector<std::string>& names,
                    const std::vector<std::vector<double>>& matrix);

// Horizontal bars with a range (e.g. median and min..max times) per label.
struct RangeBar {
  std::string label;
  double value = 0, low = 0, high = 0;
  bool marked = false;  // drawn in the second colour
};
std::string RangeBars(const std::string& title, const std::string& x_label, const std::vector<RangeBar>& bars,
                      bool log_x);

// Lines through points (x, y) per series, optionally on log axes.
struct Line {
  std::string label;
  std::vector<double> x, y;
};
std::string Lines(const std::string& title, const std::string& x_label, const std::string& y_label,
                  const std::vector<Line>& lines, bool log_x, bool log_y);

}  // namespace calib::svg
