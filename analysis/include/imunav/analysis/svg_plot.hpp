// Static SVG line / point plots for the HTML report (report.hpp): no scripts, no fonts, no
// external resources. Long series are decimated by time buckets keeping each bucket's minimum
// and maximum, so spikes survive and a plot stays a few tens of kB whatever the length.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace imunav::analysis {

struct PlotSeries {
  std::string label;
  std::string color;                // CSS colour
  std::vector<double> x, y;         // same length; a NaN y breaks the line
  enum class Style { Line, Dashed, Dots, Crosses, Circles } style = Style::Line;
};

// A filled band between lo and hi (e.g. estimate -/+ 3 sigma).
struct PlotBand {
  std::string label;
  std::string color;
  std::vector<double> x, lo, hi;
};

// Shaded x intervals [x0[i], x1[i]] across the plot's height (e.g. GNSS gaps), drawn first.
struct PlotSpans {
  std::string label;
  std::string color;
  std::vector<double> x0, x1;
};

// Vertical marks at x (e.g. gated updates, filter resets): a tick of `height_px` down from the
// top of the plot area, or a line across it when 0. Marks closer than a pixel are drawn once.
struct PlotMarks {
  std::string label;
  std::string color;
  std::vector<double> x;
  double height_px = 0;
};

struct Plot {
  std::string title, x_label, y_label;
  std::string note;                 // a second, smaller title line (e.g. what the markers mean)
  std::vector<PlotBand> bands;      // drawn first
  std::vector<PlotSeries> series;
  std::vector<double> h_lines;      // horizontal reference lines (e.g. a chi-square gate)
  std::vector<PlotSpans> spans;     // drawn before the bands; do not widen the x range
  std::vector<PlotMarks> marks;     // drawn after the series; do not widen the x range
  bool equal_aspect = false;        // same metres per pixel on both axes (tracks)
  bool log_x = false, log_y = false;  // log10 axes, ticks at the decades (values <= 0 left out)
  // The axis ranges in data units; NaN: from the data (y padded). What lies outside is clipped.
  double x_min = NAN, x_max = NAN, y_min = NAN, y_max = NAN;
  bool x_is_time = true;            // x increases along each series: lines are min/max decimated
                                    // (false, e.g. a track: drawn as given, the caller decimates)
  int width = 900, height = 240;    // the SVG's size in pixels
};

// Decimates (x, y) to at most about 2 * buckets points: per bucket of equal x width the first
// point's x with the minimum and the maximum y, in x order. Shorter series are returned as they are.
void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, std::size_t buckets,
                      std::vector<double>& x_out, std::vector<double>& y_out);

// The plot as an <svg> element (with a legend and axis ticks at 1-2-5 steps). Its look comes
// from the style rules kPlotCss, which the page around it carries.
std::string render_svg(const Plot& p);

// The plot as a standalone SVG file: the XML declaration, then the <svg> element with its own
// copy of kPlotCss and a white background.
std::string render_svg_document(const Plot& p);

// The style rules of the plots' classes (plot, title, frame, grid, tick), one per line.
extern const char kPlotCss[];

}  // namespace imunav::analysis
