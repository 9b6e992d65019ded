#include "report_page.hpp"

#include <imunav/io/xml_escape.hpp>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace imunav::analysis::detail {
namespace {

using io::xml_escape;

std::string json_scalar(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

void flatten(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_array() && !j.empty() && !j.front().is_structured()) {
    std::string s;
    for (const auto& v : j) s += (s.empty() ? "" : ", ") + json_scalar(v);
    out.emplace_back(prefix, "[" + s + "]");
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], prefix + "[" + std::to_string(i) + "]", out);
  } else {
    out.emplace_back(prefix, json_scalar(j));
  }
}

}  // namespace

std::string fmt(double v, int prec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

void Page::section(const std::string& title) { body_ += "<h2>" + xml_escape(title) + "</h2>\n"; }

void Page::note(const std::string& text, std::vector<std::string>& notes) {
  body_ += "<p class=\"note\">" + xml_escape(text) + "</p>\n";
  notes.push_back(text);
}

void Page::plot(const Plot& p) {
  body_ += "<figure>" + render_svg(p) + "</figure>\n";
  ++plots_;
}

std::string summary_tables(const nlohmann::json& j) {
  std::string h;
  if (j.contains("counts") && j["counts"].is_object()) {
    const nlohmann::json& c = j["counts"];
    std::vector<std::string> cols = {"input", "used", "fused", "gated", "failed", "mean_nis"};
    for (auto it = c.begin(); it != c.end(); ++it)
      if (it.value().is_object())
        for (auto k = it.value().begin(); k != it.value().end(); ++k)
          if (!k.value().is_structured() && std::find(cols.begin(), cols.end(), k.key()) == cols.end())
            cols.push_back(k.key());
    // The preferred columns that some stream has, then the others in file order.
    cols.erase(std::remove_if(cols.begin(), cols.end(),
                              [&](const std::string& k) {
                                for (auto it = c.begin(); it != c.end(); ++it)
                                  if (it.value().is_object() && it.value().contains(k)) return false;
                                return true;
                              }),
               cols.end());
    h += "<table class=\"counts\"><tr><th>stream</th>";
    for (const auto& k : cols) h += "<th>" + xml_escape(k) + "</th>";
    h += "</tr>\n";
    for (auto it = c.begin(); it != c.end(); ++it) {
      if (!it.value().is_object()) continue;
      h += "<tr><td>" + xml_escape(it.key()) + "</td>";
      for (const auto& k : cols)
        h += "<td>" + (it.value().contains(k) && !it.value()[k].is_structured() ? xml_escape(json_scalar(it.value()[k])) : "") +
             "</td>";
      h += "</tr>\n";
    }
    h += "</table>\n";
  }
  nlohmann::json rest = j;
  rest.erase("counts");
  std::vector<std::pair<std::string, std::string>> kv;
  flatten(rest, "", kv);
  h += "<table class=\"kv\">\n";
  for (const auto& [k, v] : kv) h += "<tr><td>" + xml_escape(k) + "</td><td>" + xml_escape(v) + "</td></tr>\n";
  h += "</table>\n";
  return h;
}

std::string html_document(const std::string& title, const std::string& header, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + xml_escape(title) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;margin:1em 2em;color:#222;max-width:960px}\n"
         "h2{border-bottom:1px solid #ccc;margin-top:1.6em}\n"
         "table{border-collapse:collapse;margin:0.5em 0;font-size:13px;display:block;overflow-x:auto}\n"
         "td,th{border:1px solid #ddd;padding:2px 6px;text-align:left}\n"
         "table.counts td{text-align:right}table.counts td:first-child{text-align:left}\n"
         "figure{margin:0.6em 0}\n" +
         std::string(kPlotCss) +
         ".note{color:#8a5a00;background:#fff6e0;padding:4px 8px}\n"
         ".verdict{font-size:1.15em;padding:6px 10px;border-left:6px solid #888}\n"
         ".verdict-ok{border-color:#2ca02c;background:#eef8ee}.verdict-degraded{border-color:#e0a000;background:#fff6e0}"
         ".verdict-failed{border-color:#d62728;background:#fdecec}\n"
         "</style>\n</head>\n<body>\n<h1>" +
         xml_escape(title) + "</h1>\n<p>" + header + "</p>\n" + body + "</body>\n</html>\n";
}

}  // namespace imunav::analysis::detail
