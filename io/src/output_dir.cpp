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

namespace {

// The folders of `dir` that do not exist yet, outermost first ("a/b/c" with "a" existing: a/b, a/b/c).
std::vector<std::string> missing_folders(const std::string& dir) {
  std::vector<std::string> missing;
  std::error_code ec;
  fs::path start = fs::path(dir).lexically_normal();
  if (start.has_relative_path() && start.filename().empty()) start = start.parent_path();  // "out/run/"
  for (fs::path p = start; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.insert(missing.begin(), p.string());
    if (p == p.parent_path() || !p.has_relative_path()) break;
  }
  return missing;
}

std::vector<std::string> prepare(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint);

}  // namespace

void prepare_output_dir(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint) {
  prepare(dir, kind, force, force_hint);
}

OutputDir::OutputDir(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint)
    : created_(prepare(dir, kind, force, force_hint)) {}

OutputDir::~OutputDir() {
  std::error_code ec;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it)
    if (!fs::is_directory(*it, ec) || !fs::is_empty(*it, ec) || !fs::remove(*it, ec)) break;
}

namespace {

// Returns the folders it created (outermost first).
std::vector<std::string> prepare(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    std::vector<std::string> created = missing_folders(dir);
    fs::create_directories(dir, ec);
    if (ec) throw OutputError(dir, "cannot create the folder: " + ec.message());
    return created;
  }
  if (!fs::is_directory(dir, ec)) throw OutputError(dir, "exists and is not a folder");
  std::vector<std::string> dataset, run, other;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    (belongs(name, dataset_file_names()) ? dataset : belongs(name, run_file_names()) ? run : other).push_back(name);
  }
  if (ec) throw OutputError(dir, "cannot list the folder: " + ec.message());
  for (auto* v : {&dataset, &run, &other}) std::sort(v->begin(), v->end());
  if (dataset.empty() && run.empty() && other.empty()) return {};
  if (!force) {
    std::string holds;
    if (!dataset.empty()) holds = "a dataset (" + listed(dataset) + ")";
    if (!run.empty()) holds += (holds.empty() ? "" : " and ") + std::string("a run's files (") + listed(run) + ")";
    if (!other.empty()) holds += (holds.empty() ? "" : " and ") + std::string("other files (") + listed(other) + ")";
    throw OutputError(dir, "already holds " + holds + "; pass " + force_hint + " to write into it (the " +
                               (kind == OutputKind::dataset ? "dataset" : "run") + "'s own files are replaced, others kept)");
  }
  // Forced: the files of the kind being written go, so that what is left of them is this write's.
  for (const auto& name : kind == OutputKind::dataset ? dataset : run) {
    fs::remove(fs::path(dir) / name, ec);
    if (ec) throw OutputError((fs::path(dir) / name).string(), "cannot remove: " + ec.message());
  }
  return {};
}

}  // namespace

void check_output_file(const std::string& path, bool force, const std::string& force_hint) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw OutputError(path, "is a folder, not a file");
  if (!force && fs::exists(path, ec)) throw OutputError(path, "already exists; pass " + force_hint + " to replace it");
}

}  // namespace imunav::io
