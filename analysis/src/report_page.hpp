// The building blocks of the HTML report (analysis internal): the page body grown section by
// section, the summary tables of summary.json and the document around the body (head, inline
// CSS, title). What the sections show is report.cpp's.
#pragma once

#include <imunav/analysis/svg_plot.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace imunav::analysis::detail {

// v with `prec` decimals ("%.*f").
std::string fmt(double v, int prec = 3);

// The page body: headings, notes, raw HTML and plots, in the order they are added.
class Page {
 public:
  void section(const std::string& title);
  // A note on the page about what was left out, also kept in `notes` (Report::notes).
  void note(const std::string& text, std::vector<std::string>& notes);
  void html(const std::string& h) { body_ += h; }
  void plot(const Plot& p);
  std::size_t plots() const { return plots_; }
  const std::string& body() const { return body_; }

 private:
  std::string body_;
  std::size_t plots_ = 0;
};

// summary.json as tables: the per-stream counts as one table, everything else flattened to
// key / value rows, except what reproduce_section() shows.
std::string summary_tables(const nlohmann::json& summary);

// The page's last section, what reproduces the run: summary.json's command line, imunav version
// and the configuration used (as JSON, collapsed in a <details>), or that the run did not record them.
void reproduce_section(Page& page, const nlohmann::json& summary);

// The self-contained document: the title as <title> and <h1>, then the paragraph `header`
// (HTML), then `body` (HTML).
std::string html_document(const std::string& title, const std::string& header, const std::string& body);

}  // namespace imunav::analysis::detail
