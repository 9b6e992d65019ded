#include "imunav/io/output_dir.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "imunav/base/error.hpp"

namespace imunav::io {
namespace {

namespace fs = std::filesystem;

bool among(const std::string& name, const std::vector<std::string>& names) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// A file of the list, or its temporary twin left by an interrupted write ("trajectory.csv.tmp").
bool belongs(const std::string& name, const std::vector<std::string>& names) {
  const std::string tmp = ".tmp";
  if (name.size() > tmp.size() && name.compare(name.size() - tmp.size(), tmp.size(), tmp) == 0)
    return among(name.substr(0, name.size() - tmp.size()), names);
  return among(name, names);
}

std::string listed(const std::vector<std::string>& names) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(names.size(), 4);
  for (std::size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > shown) s += ", ... (" + std::to_string(names.size()) + " files)";
  return s;
}

}  // namespace

const std::vector<std::string>& dataset_file_names() {
  static const std::vector<std::string> k{"imu.csv", "mag.csv", "gnss.csv", "truth.csv", "dataset.json"};
  return k;
}

const std::vector<std::string>& run_file_names() {
  static const std::vector<std::string> k{"trajectory.csv",     "summary.json",   "events.csv",
                                          "innovations.csv",    "trajectory.geojson", "trajectory.kml",
                                          "report.html"};
  return k;
}

void prepare_output_dir(const std::string& dir, OutputKind kind, bool force) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw OutputError(dir, "cannot create the folder: " + ec.message());
    return;
  }
  if (!fs::is_directory(dir, ec)) throw OutputError(dir, "exists and is not a folder");
  std::vector<std::string> dataset, run, other;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    (belongs(name, dataset_file_names()) ? dataset : belongs(name, run_file_names()) ? run : other).push_back(name);
  }
  if (ec) throw OutputError(dir, "cannot list the folder: " + ec.message());
  for (auto* v : {&dataset, &run, &other}) std::sort(v->begin(), v->end());
  if (dataset.empty() && run.empty() && other.empty()) return;
  if (!force) {
    std::string holds;
    if (!dataset.empty()) holds = "a dataset (" + listed(dataset) + ")";
    if (!run.empty()) holds += (holds.empty() ? "" : " and ") + std::string("a run's files (") + listed(run) + ")";
    if (!other.empty()) holds += (holds.empty() ? "" : " and ") + std::string("other files (") + listed(other) + ")";
    throw OutputError(dir, "already holds " + holds + "; pass --force to write into it (the " +
                               (kind == OutputKind::dataset ? "dataset" : "run") + "'s own files are replaced, others kept)");
  }
  // Forced: the files of the kind being written go, so that what is left of them is this write's.
  for (const auto& name : kind == OutputKind::dataset ? dataset : run) {
    fs::remove(fs::path(dir) / name, ec);
    if (ec) throw OutputError((fs::path(dir) / name).string(), "cannot remove: " + ec.message());
  }
}

void check_output_file(const std::string& path, bool force) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw OutputError(path, "is a folder, not a file");
  if (!force && fs::exists(path, ec)) throw OutputError(path, "already exists; pass --force to replace it");
}

}  // namespace imunav::io
