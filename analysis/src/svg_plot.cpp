#include <imunav/analysis/svg_plot.hpp>

#include <imunav/io/xml_escape.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>

namespace imunav::analysis {
namespace {

constexpr std::size_t kBuckets = 700;  // per series: at most ~1400 points

std::string num(double v, int prec = 1) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

// Tick step of 1, 2 or 5 times a power of ten giving about `n` intervals over `span`.
double nice_step(double span, int n) {
  if (!(span > 0)) return 1;
  const double raw = span / n, p = std::pow(10.0, std::floor(std::log10(raw))), f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < step * 1e-6) return "0";
  const int prec = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char buf[48];
  if (std::abs(v) >= 1e6 || (v != 0 && std::abs(v) < 1e-4)) std::snprintf(buf, sizeof buf, "%.3g", v);
  else std::snprintf(buf, sizeof buf, "%.*f", std::min(prec, 8), v);
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool ok() const { return lo <= hi; }
};

}  // namespace

const char kPlotCss[] =
    "svg.plot{font-family:sans-serif;font-size:11px;background:#fff}\n"
    "svg .title{font-size:13px;font-weight:bold}\n"
    "svg .frame{fill:none;stroke:#888}\nsvg .grid{stroke:#eee}\nsvg .tick text{fill:#444}\n";

void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, std::size_t buckets,
                      std::vector<double>& x_out, std::vector<double>& y_out) {
  x_out.clear();
  y_out.clear();
  const std::size_t n = std::min(x.size(), y.size());
  if (n <= 2 * buckets || buckets == 0) {
    x_out.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    y_out.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return;
  }
  const double x0 = x.front(), w = (x[n - 1] - x0) / static_cast<double>(buckets);
  std::size_t i = 0;
  while (i < n) {
    const std::size_t b = w > 0 ? std::min(buckets - 1, static_cast<std::size_t>((x[i] - x0) / w)) : 0;
    std::size_t imin = i, imax = i, j = i;
    bool gap = false;
    for (; j < n && (w > 0 ? std::min(buckets - 1, static_cast<std::size_t>((x[j] - x0) / w)) : 0) == b; ++j) {
      if (std::isnan(y[j])) gap = true;
      if (std::isnan(y[imin]) || y[j] < y[imin]) imin = j;
      if (std::isnan(y[imax]) || y[j] > y[imax]) imax = j;
    }
    const std::size_t a = std::min(imin, imax), c = std::max(imin, imax);
    x_out.push_back(x[a]);
    y_out.push_back(y[a]);
    if (c != a) {
      x_out.push_back(x[c]);
      y_out.push_back(y[c]);
    }
    if (gap) {  // keep the break in the line
      x_out.push_back(x[c]);
      y_out.push_back(std::numeric_limits<double>::quiet_NaN());
    }
    i = j;
  }
}

namespace {

// The plot's <svg> element; `standalone`: with its own style rules and background.
std::string render(const Plot& p, bool standalone) {
  const double ml = 64, mr = 12, mt = p.note.empty() ? 24 : 38, mb = 36;  // margins
  const double W = p.width, H = p.height, pw = W - ml - mr, ph = H - mt - mb;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  auto tx = [&](double v) { return p.log_x ? (v > 0 ? std::log10(v) : kNaN) : v; };
  auto ty = [&](double v) { return p.log_y ? (v > 0 ? std::log10(v) : kNaN) : v; };
  Range rx, ry;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(ty(s.y[i]))) {
        rx.add(tx(s.x[i]));
        ry.add(ty(s.y[i]));
      }
  for (const auto& b : p.bands)
    for (std::size_t i = 0; i < b.x.size(); ++i) {
      rx.add(tx(b.x[i]));
      ry.add(ty(b.lo[i]));
      ry.add(ty(b.hi[i]));
    }
  for (double h : p.h_lines) ry.add(ty(h));
  std::string s = standalone ? "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" : "";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) +
       "\" viewBox=\"0 0 " + num(W, 0) + " " + num(H, 0) + "\">\n";
  if (standalone)
    s += "<style>\n" + std::string(kPlotCss) + "</style>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
  s += "<text x=\"" + num(ml) + "\" y=\"16\" class=\"title\">" + io::xml_escape(p.title) + "</text>\n";
  if (!p.note.empty()) s += "<text x=\"" + num(ml) + "\" y=\"30\">" + io::xml_escape(p.note) + "</text>\n";
  if (!rx.ok() || !ry.ok()) {
    s += "<text x=\"" + num(W / 2) + "\" y=\"" + num(H / 2) + "\" text-anchor=\"middle\">no data</text>\n</svg>\n";
    return s;
  }
  const bool fixed_x = tx(p.x_max) > tx(p.x_min), fixed_y = ty(p.y_max) > ty(p.y_min);
  if (fixed_x) rx = {tx(p.x_min), tx(p.x_max)};
  else if (rx.hi - rx.lo < 1e-9) { rx.lo -= 0.5; rx.hi += 0.5; }
  if (fixed_y) {
    ry = {ty(p.y_min), ty(p.y_max)};
  } else {
    if (ry.hi - ry.lo < 1e-9 * std::max(1.0, std::abs(ry.hi))) {
      const double d = ry.hi != 0 ? 0.05 * std::abs(ry.hi) : 1.0;  // a constant: a band about it
      ry.lo -= d;
      ry.hi += d;
    }
    const double pad = 0.04 * (ry.hi - ry.lo);
    ry.lo -= pad;
    ry.hi += pad;
  }
  if (p.equal_aspect) {  // widen the smaller span so that one unit is as long on both axes
    const double sx = (rx.hi - rx.lo) / pw, sy = (ry.hi - ry.lo) / ph, sc = std::max(sx, sy);
    const double cx = 0.5 * (rx.lo + rx.hi), cy = 0.5 * (ry.lo + ry.hi);
    rx = {cx - 0.5 * sc * pw, cx + 0.5 * sc * pw};
    ry = {cy - 0.5 * sc * ph, cy + 0.5 * sc * ph};
  }
  auto X = [&](double v) { return ml + (tx(v) - rx.lo) / (rx.hi - rx.lo) * pw; };
  auto Xt = [&](double v) { return ml + (v - rx.lo) / (rx.hi - rx.lo) * pw; };  // v already transformed
  auto Y = [&](double v) { return mt + (ry.hi - ty(v)) / (ry.hi - ry.lo) * ph; };
  auto Yt = [&](double v) { return mt + (ry.hi - v) / (ry.hi - ry.lo) * ph; };  // v already transformed
  // Axes, grid and ticks.
  s += "<rect x=\"" + num(ml) + "\" y=\"" + num(mt) + "\" width=\"" + num(pw) + "\" height=\"" + num(ph) +
       "\" class=\"frame\"/>\n<g class=\"tick\">";
  // A log axis has a tick per decade, labelled with the value itself.
  auto log_tick = [](double v) { return tick_label(std::pow(10.0, v), std::pow(10.0, std::min(v, 0.0))); };
  const double sx = p.log_x ? 1.0 : nice_step(rx.hi - rx.lo, 8);
  for (double v = std::ceil(rx.lo / sx) * sx; v <= rx.hi; v += sx)
    s += "<line x1=\"" + num(Xt(v)) + "\" y1=\"" + num(mt) + "\" x2=\"" + num(Xt(v)) + "\" y2=\"" + num(mt + ph) +
         "\" class=\"grid\"/><text x=\"" + num(Xt(v)) + "\" y=\"" + num(mt + ph + 14) + "\" text-anchor=\"middle\">" +
         (p.log_x ? log_tick(v) : tick_label(v, sx)) + "</text>";
  const double sy = p.log_y ? 1.0 : nice_step(ry.hi - ry.lo, 5);
  for (double v = std::ceil(ry.lo / sy) * sy; v <= ry.hi; v += sy)
    s += "<line x1=\"" + num(ml) + "\" y1=\"" + num(Yt(v)) + "\" x2=\"" + num(ml + pw) + "\" y2=\"" + num(Yt(v)) +
         "\" class=\"grid\"/><text x=\"" + num(ml - 4) + "\" y=\"" + num(Yt(v) + 4) + "\" text-anchor=\"end\">" +
         (p.log_y ? log_tick(v) : tick_label(v, sy)) + "</text>";
  s += "</g>\n<text x=\"" + num(ml + pw / 2) + "\" y=\"" + num(H - 4) + "\" text-anchor=\"middle\" class=\"label\">" +
       io::xml_escape(p.x_label) + "</text>\n<text transform=\"translate(12," + num(mt + ph / 2) +
       ") rotate(-90)\" text-anchor=\"middle\" class=\"label\">" + io::xml_escape(p.y_label) + "</text>\n";
  s += "<svg x=\"" + num(ml) + "\" y=\"" + num(mt) + "\" width=\"" + num(pw) + "\" height=\"" + num(ph) +
       "\" viewBox=\"" + num(ml) + " " + num(mt) + " " + num(pw) + " " + num(ph) + "\" overflow=\"hidden\">\n";
  for (const auto& sp : p.spans)
    for (std::size_t i = 0; i < sp.x0.size() && i < sp.x1.size(); ++i) {
      const double a = std::max(ml, X(sp.x0[i])), b = std::min(ml + pw, X(sp.x1[i]));
      if (std::isfinite(a) && std::isfinite(b) && b > a)
        s += "<rect x=\"" + num(a) + "\" y=\"" + num(mt) + "\" width=\"" + num(b - a) + "\" height=\"" + num(ph) +
             "\" fill=\"" + sp.color + "\" fill-opacity=\"0.25\"/>\n";
    }
  for (const auto& b : p.bands) {
    std::vector<double> xl, lo, xh, hi;
    decimate_min_max(b.x, b.lo, kBuckets, xl, lo);
    decimate_min_max(b.x, b.hi, kBuckets, xh, hi);
    std::string d;
    // One closed polygon per run of finite values: along hi, back along lo.
    std::size_t i = 0;
    while (i < xh.size()) {
      while (i < xh.size() && !std::isfinite(ty(hi[i]))) ++i;
      const std::size_t a = i;
      while (i < xh.size() && std::isfinite(ty(hi[i]))) ++i;
      if (i - a < 2) continue;
      const double x0 = xh[a], x1 = xh[i - 1];
      d += "M" + num(X(xh[a])) + "," + num(Y(hi[a]));
      for (std::size_t k = a + 1; k < i; ++k) d += "L" + num(X(xh[k])) + "," + num(Y(hi[k]));
      for (std::size_t k = xl.size(); k-- > 0;)
        if (xl[k] >= x0 && xl[k] <= x1 && std::isfinite(ty(lo[k]))) d += "L" + num(X(xl[k])) + "," + num(Y(lo[k]));
      d += "Z";
    }
    if (!d.empty())
      s += "<path d=\"" + d + "\" fill=\"" + b.color + "\" fill-opacity=\"0.18\" stroke=\"none\"/>\n";
  }
  for (double h : p.h_lines)
    if (std::isfinite(ty(h)))
      s += "<line x1=\"" + num(ml) + "\" y1=\"" + num(Y(h)) + "\" x2=\"" + num(ml + pw) + "\" y2=\"" + num(Y(h)) +
           "\" stroke=\"#c00\" stroke-dasharray=\"6 4\" stroke-width=\"1\"/>\n";
  for (const auto& se : p.series) {
    std::vector<double> xs, ys;
    if (p.x_is_time && (se.style == PlotSeries::Style::Line || se.style == PlotSeries::Style::Dashed))
      decimate_min_max(se.x, se.y, kBuckets, xs, ys);
    else {
      xs = se.x;
      ys = se.y;
    }
    std::string d;
    bool pen = false;
    for (std::size_t i = 0; i < xs.size() && i < ys.size(); ++i) {
      if (!std::isfinite(ty(ys[i])) || !std::isfinite(tx(xs[i]))) {
        pen = false;
        continue;
      }
      const std::string px = num(X(xs[i])), py = num(Y(ys[i]));
      switch (se.style) {
        case PlotSeries::Style::Line:
        case PlotSeries::Style::Dashed:
          d += (pen ? "L" : "M") + px + "," + py;
          pen = true;
          break;
        case PlotSeries::Style::Dots: d += "M" + px + "," + py + "h0"; break;
        case PlotSeries::Style::Crosses:
          d += "M" + num(X(xs[i]) - 3) + "," + num(Y(ys[i]) - 3) + "l6,6m0,-6l-6,6";
          break;
        case PlotSeries::Style::Circles:  // radius 4, as two arcs
          d += "M" + num(X(xs[i]) - 4) + "," + py + "a4,4 0 1,0 8,0a4,4 0 1,0 -8,0";
          break;
      }
    }
    if (d.empty()) continue;
    s += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + se.color + "\"";
    if (se.style == PlotSeries::Style::Dots) s += " stroke-width=\"3\" stroke-linecap=\"round\"";
    else if (se.style == PlotSeries::Style::Crosses || se.style == PlotSeries::Style::Circles) s += " stroke-width=\"1.5\"";
    else s += " stroke-width=\"1.3\" stroke-linejoin=\"round\"";
    if (se.style == PlotSeries::Style::Dashed) s += " stroke-dasharray=\"5 3\"";
    s += "/>\n";
  }
  for (const auto& m : p.marks) {
    std::string d;
    double last = -1;
    const double len = m.height_px > 0 ? std::min(m.height_px, ph) : ph;
    for (double x : m.x) {
      const double px = std::round(X(x));
      if (!std::isfinite(px) || px < ml || px > ml + pw || px == last) continue;
      last = px;
      d += "M" + num(px, 0) + "," + num(mt) + "v" + num(len);
    }
    if (!d.empty()) s += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + m.color + "\" stroke-width=\"1.5\"/>\n";
  }
  s += "</svg>\n";
  // Legend, top right.
  double lx = ml + pw - 8;
  std::string legend;
  auto entry = [&](const std::string& label, const std::string& color, bool band) {
    if (label.empty()) return;
    const double w = 7.0 * static_cast<double>(label.size()) + 22;
    lx -= w;
    legend += band ? "<rect x=\"" + num(lx) + "\" y=\"" + num(mt + 5) + "\" width=\"14\" height=\"8\" fill=\"" + color +
                         "\" fill-opacity=\"0.3\"/>"
                   : "<line x1=\"" + num(lx) + "\" y1=\"" + num(mt + 9) + "\" x2=\"" + num(lx + 14) + "\" y2=\"" +
                         num(mt + 9) + "\" stroke=\"" + color + "\" stroke-width=\"3\"/>";
    legend += "<text x=\"" + num(lx + 18) + "\" y=\"" + num(mt + 13) + "\">" + io::xml_escape(label) + "</text>";
  };
  for (auto it = p.series.rbegin(); it != p.series.rend(); ++it) entry(it->label, it->color, false);
  for (auto it = p.bands.rbegin(); it != p.bands.rend(); ++it) entry(it->label, it->color, true);
  for (auto it = p.marks.rbegin(); it != p.marks.rend(); ++it) entry(it->label, it->color, false);
  for (auto it = p.spans.rbegin(); it != p.spans.rend(); ++it) entry(it->label, it->color, true);
  s += "<g class=\"legend\">" + legend + "</g>\n</svg>\n";
  return s;
}

}  // namespace

std::string render_svg(const Plot& p) { return render(p, false); }

std::string render_svg_document(const Plot& p) { return render(p, true); }

}  // namespace imunav::analysis
