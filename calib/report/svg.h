// Charts for the reports, drawn as SVG by the program itself: no plotting
// subprocess, milliseconds per chart, and files that both report.md (as
// images) and report.html (inlined) show. Axes with ticks, log scales where
// asked, a legend; colours fixed per series so that reports compare.
#pragma once

#include <string>
#include <vector>

namespace calib::svg {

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

// Histograms side by side, each panel with its own axis (and so its own
// unit): a before and an after 100 times smaller both stay readable, where one
// shared axis would show the after as a single bar. A dashed line at each
// panel's median.
struct HistogramPanel {
  std::string label;    // the panel's title
  std::string x_label;  // with the unit its values are in
  std::vector<double> values;
};
std::string HistogramPanels(const std::string& title, const std::vector<HistogramPanel>& panels, int bins = 30);

// Dots at (x, y), each coloured by its value on the panel's own colour scale
// (a bar at its right, labelled `value_label`), larger values drawn last (on
// top); grey dots at (back_x, back_y) beneath them (a skin patch's taxels).
// Both axes at one scale, so that a view keeps the workspace's shape. Sample
// dots are circles of class "s", the grey ones of class "b".
struct DotPanel {
  std::string title, x_label, y_label, value_label;
  std::vector<double> x, y, value;
  std::vector<double> back_x, back_y;
  bool diverging = false;  // values of either sign: blue, white at 0, red, symmetric
};
std::string DotPanels(const std::string& title, const std::vector<DotPanel>& panels, int columns);

// A stem per value at 1..n over a linear axis from 0 (lines of class "s"),
// and a dashed line at `line` (<= 0: none) labelled `line_label`.
std::string Stems(const std::string& title,
                  const std::string& x_label,
                  const std::string& y_label,
                  const std::vector<double>& values,
                  double line,
                  const std::string& line_label);

}  // namespace calib::svg
