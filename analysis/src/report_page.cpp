#include "report_page.hpp"

#include <imunav/io/xml_escape.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace imunav::analysis::detail {
namespace {

using io::xml_escape;

// summary.json's keys that reproduce_section() shows, not the summary table.
constexpr const char* kReproduceKeys[] = {"command_line", "imunav_version", "config"};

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

namespace {

// A column name that may wrap after its underscores ("below_min_fix"), so that a table of
// counts stays narrow.
std::string wrapping(const std::string& name) {
  std::string s;
  for (char c : xml_escape(name)) s += c == '_' ? std::string("_<wbr>") : std::string(1, c);
  return s;
}

// One table per kind of stream (the IMU's counts differ from the updates'): streams with the same
// scalar keys share a table, its columns the preferred ones first, then the others in file order.
std::string counts_tables(const nlohmann::json& c) {
  static const std::vector<std::string> kFirst = {"input", "used", "fused", "gated", "failed", "mean_nis"};
  std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> tables;  // columns, streams
  for (auto it = c.begin(); it != c.end(); ++it) {
    if (!it.value().is_object()) continue;
    std::vector<std::string> cols;
    for (const auto& k : kFirst)
      if (it.value().contains(k)) cols.push_back(k);
    for (auto k = it.value().begin(); k != it.value().end(); ++k)
      if (!k.value().is_structured() && std::find(cols.begin(), cols.end(), k.key()) == cols.end()) cols.push_back(k.key());
    auto t = std::find_if(tables.begin(), tables.end(), [&](const auto& e) { return e.first == cols; });
    if (t == tables.end()) tables.push_back({cols, {it.key()}});
    else t->second.push_back(it.key());
  }
  std::string h;
  for (const auto& [cols, streams] : tables) {
    h += "<table class=\"counts\"><tr><th>stream</th>";
    for (const auto& k : cols) h += "<th>" + wrapping(k) + "</th>";
    h += "</tr>\n";
    for (const auto& name : streams) {
      h += "<tr><td>" + xml_escape(name) + "</td>";
      for (const auto& k : cols) h += "<td>" + xml_escape(json_scalar(c[name][k])) + "</td>";
      h += "</tr>\n";
    }
    h += "</table>\n";
  }
  return h;
}

// The receiver latency decision (summary gnss_time_offset_estimate) in one sentence.
std::string latency_line(const nlohmann::json& j) {
  if (!j.contains("gnss_time_offset_estimate") || !j["gnss_time_offset_estimate"].is_object()) return "";
  const nlohmann::json& e = j["gnss_time_offset_estimate"];
  const auto num = [&](const char* k) { return e.contains(k) && e[k].is_number() ? e[k].get<double>() : NAN; };
  const auto f = [](double v, int prec) { return std::isfinite(v) ? fmt(v, prec) : std::string("-"); };
  const auto text = [&](const char* k) {
    return e.contains(k) && e[k].is_string() ? e[k].get<std::string>() : std::string();
  };
  const std::string status = text("status");
  std::string h = "<p>GNSS receiver latency: ";
  if (status == "applied" || status == "not_applied") {
    h += "estimated " + f(num("value_s"), 3) + " s (1-sigma " + f(num("sigma_s"), 3) + " s, likelihood gain " +
         f(num("nll_gain"), 1) + " for a threshold of " + f(num("threshold"), 1) + "), " +
         (status == "applied" ? std::string("<b>applied</b>") : "not applied: " + xml_escape(text("reason")));
  } else if (status == "known") {
    h += "configured (gnss.time_offset_s)";
  } else {
    h += "not estimated (" + xml_escape(status) + ")";
  }
  if (j.contains("gnss_time_offset_s") && j["gnss_time_offset_s"].is_number())
    h += "; offset applied to the fixes " + fmt(j["gnss_time_offset_s"].get<double>(), 3) + " s";
  return h + "</p>\n";
}

// The platform decision (summary platform) in one sentence: the aid applied, whether it was
// detected or configured, and why.
std::string platform_line(const nlohmann::json& j) {
  if (!j.contains("platform") || !j["platform"].is_object()) return "";
  const nlohmann::json& p = j["platform"];
  const auto text = [&](const char* k) { return p.contains(k) && p[k].is_string() ? p[k].get<std::string>() : std::string(); };
  std::string h = "<p>Platform: motion aid <b>" + xml_escape(text("mode")) + "</b> (" + xml_escape(text("source")) + ")";
  if (p.contains("mount") && p["mount"].is_object() && p["mount"].value("estimated", false) &&
      p["mount"]["rpy_deg"].is_array() && p["mount"]["rpy_deg"].size() == 3 && p["mount"]["rpy_deg"][1].is_number() &&
      p["mount"]["rpy_deg"][2].is_number())
    h += ", mounting estimated: pitch " + fmt(p["mount"]["rpy_deg"][1].get<double>(), 1) + " deg, yaw " +
         fmt(p["mount"]["rpy_deg"][2].get<double>(), 1) + " deg";
  return h + ": " + xml_escape(text("reason")) + "</p>\n";
}

}  // namespace

std::string summary_tables(const nlohmann::json& j) {
  std::string h;
  if (j.contains("counts") && j["counts"].is_object()) h += counts_tables(j["counts"]);
  h += platform_line(j);
  h += latency_line(j);
  nlohmann::json rest = j;
  for (const char* k : kReproduceKeys) rest.erase(k);
  rest.erase("counts");
  std::vector<std::pair<std::string, std::string>> kv;
  flatten(rest, "", kv);
  h += "<table class=\"kv\">\n";
  for (const auto& [k, v] : kv) h += "<tr><td>" + xml_escape(k) + "</td><td>" + xml_escape(v) + "</td></tr>\n";
  h += "</table>\n";
  return h;
}

void reproduce_section(Page& page, const nlohmann::json& summary) {
  page.section("How this run was made");
  auto text = [&](const char* key) -> std::string {
    return summary.is_object() && summary.contains(key) && summary[key].is_string() ? summary[key].get<std::string>() : "";
  };
  const std::string cmd = text("command_line"), version = text("imunav_version");
  std::string h = "<p>command line: " +
                  (cmd.empty() ? std::string("not recorded (the run was not made by 'imunav fuse')")
                               : "<code class=\"cmd\">" + xml_escape(cmd) + "</code>") +
                  "</p>\n<p>imunav version: " + (version.empty() ? std::string("not recorded") : xml_escape(version)) +
                  "</p>\n";
  if (summary.is_object() && summary.contains("config") && summary["config"].is_object())
    h += "<details class=\"config\"><summary>configuration used (JSON, as for --config)</summary>\n<pre>" +
         xml_escape(summary["config"].dump(2)) + "</pre>\n</details>\n";
  else
    h += "<p>configuration: not recorded in summary.json</p>\n";
  page.html(h);
}

std::string html_document(const std::string& title, const std::string& header, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + xml_escape(title) +
         "</title>\n<style>\n"
         "body{font-family:sans-serif;margin:1em 2em;color:#222;max-width:960px}\n"
         "h2{border-bottom:1px solid #ccc;margin-top:1.6em}\n"
         "table{border-collapse:collapse;margin:0.5em 0;font-size:13px;display:block;overflow-x:auto}\n"
         "td,th{border:1px solid #ddd;padding:2px 6px;text-align:left}\n"
         "table.counts td{text-align:right}table.counts td:first-child{text-align:left}table.counts th{vertical-align:bottom}\n"
         "figure{margin:0.6em 0}\n"
         "code.cmd{display:block;white-space:pre-wrap;word-break:break-all;background:#f4f4f4;padding:4px 8px}\n"
         "details.config pre{background:#f4f4f4;padding:4px 8px;font-size:12px;white-space:pre-wrap}\n" +
         std::string(kPlotCss) +
         ".note{color:#8a5a00;background:#fff6e0;padding:4px 8px}\n"
         ".verdict{font-size:1.15em;padding:6px 10px;border-left:6px solid #888}\n"
         ".verdict-ok{border-color:#2ca02c;background:#eef8ee}.verdict-degraded{border-color:#e0a000;background:#fff6e0}"
         ".verdict-failed{border-color:#d62728;background:#fdecec}\n"
         "</style>\n</head>\n<body>\n<h1>" +
         xml_escape(title) + "</h1>\n<p>" + header + "</p>\n" + body + "</body>\n</html>\n";
}

}  // namespace imunav::analysis::detail
