#include "imunav/engine/batch.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "imunav/base/files.hpp"
#include "imunav/io/imunav_log.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace imunav::engine {

namespace fs = std::filesystem;

const char* to_string(RecordingKind k) { return k == RecordingKind::dataset ? "dataset" : "log"; }

imunav::Dataset read_recording(const std::string& path) { return io::open_input(path).dataset; }

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A *.bin file (IMUnav logger), a *.ulg (PX4 ULog), a *.db3 outside a bag directory (a ROS 2 bag
// of one file), or a *.csv starting with the IMUnav logger header.
bool is_log_file(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  if (ext == ".bin" || ext == ".ulg" || ext == ".db3") return true;
  if (ext != ".csv") return false;
  std::ifstream is(p, std::ios::binary);
  std::string head(4096, '\0');
  is.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(is.gcount()));
  return io::looks_like_imunav_csv(head);
}

bool is_dataset_dir(const fs::path& p) { return fs::is_regular_file(p / "imu.csv"); }

void collect(const fs::path& dir, const fs::path& exclude, std::vector<BatchInput>& out) {
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& p : entries) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      if (!exclude.empty() && fs::equivalent(p, exclude, ec)) continue;
      if (is_dataset_dir(p))
        out.push_back({p.string(), RecordingKind::dataset});
      // A Sensor Logger export, or a ROS 2 bag directory (its .db3 files in order): one recording,
      // decoded as a log is.
      else if (io::is_phone_export(p.string()) || io::is_ros2_bag_dir(p.string()))
        out.push_back({p.string(), RecordingKind::imunav_log});
      else
        collect(p, exclude, out);
    } else if (fs::is_regular_file(p, ec) && is_log_file(p)) {
      out.push_back({p.string(), RecordingKind::imunav_log});
    }
  }
}

// RFC 4180 cell: quoted when it holds a comma, quote or line break.
std::string cell(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string num(double v, int decimals) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

BatchResult run_one(const BatchInput& in, const imunav::Config& config, const std::string& out_dir) {
  BatchResult r;
  r.input = in;
  r.out_dir = out_dir;
  const auto wall = std::chrono::steady_clock::now();
  try {
    const imunav::Dataset data = read_recording(in.path);
    r.summary = fuse_dataset_to_directory(data, in.path, config, out_dir);
    if (!data.truth.empty()) {
      r.has_truth = true;
      r.errors = analysis::evaluate(io::read_trajectory((fs::path(out_dir) / "trajectory.csv").string()), data.truth);
    }
    r.ok = true;
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
  }
  r.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  return r;
}

}  // namespace

std::vector<BatchInput> find_batch_inputs(const std::vector<std::string>& roots, const std::string& exclude) {
  std::vector<BatchInput> out;
  const fs::path ex = exclude.empty() || !fs::exists(exclude) ? fs::path() : fs::path(exclude);
  for (const std::string& root : roots) {
    const fs::path p(root);
    if (fs::is_directory(p)) {
      if (is_dataset_dir(p))
        out.push_back({root, RecordingKind::dataset});
      else if (io::is_phone_export(root) || io::is_ros2_bag_dir(root))
        out.push_back({root, RecordingKind::imunav_log});
      else
        collect(p, ex, out);
    } else if (fs::is_regular_file(p)) {
      out.push_back({root, RecordingKind::imunav_log});  // given explicitly: read_recording() tells if it is not a log
    } else {
      throw std::invalid_argument(root + ": no such file or directory");
    }
  }
  return out;
}

std::vector<std::string> batch_output_names(const std::vector<BatchInput>& inputs) {
  std::vector<std::string> names;
  std::set<std::string> taken;
  for (const BatchInput& in : inputs) {
    const fs::path p = fs::path(in.path).lexically_normal();
    const bool folder = in.kind == RecordingKind::dataset || fs::is_directory(p);  // a dataset or a phone export
    std::string base = folder ? (p.filename().empty() ? p.parent_path().filename() : p.filename()).string()
                              : p.stem().string();
    if (base.empty() || base == "." || base == "..") base = "input";
    std::string name = base;
    for (int k = 2; taken.count(name); ++k) name = base + "-" + std::to_string(k);
    taken.insert(name);
    names.push_back(name);
  }
  return names;
}

std::vector<BatchResult> run_batch(const std::vector<BatchInput>& inputs, const imunav::Config& config,
                                   const std::string& out_dir, const BatchOptions& options) {
  const std::vector<std::string> names = batch_output_names(inputs);
  std::vector<BatchResult> results(inputs.size());
  int jobs = options.jobs > 0 ? options.jobs : static_cast<int>(std::thread::hardware_concurrency());
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(std::max<std::size_t>(1, inputs.size()))));
  imunav::Config run_config = config;
  if (jobs > 1) run_config.second_thread = false;  // the recordings are already spread over the threads
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex m;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < inputs.size();) {
      // run_one() catches everything a fuse can throw; a bad_alloc in the callback is the caller's.
      results[i] = run_one(inputs[i], run_config, (fs::path(out_dir) / names[i]).string());
      std::lock_guard<std::mutex> lock(m);
      ++done;
      if (options.on_done) options.on_done(results[i], done, inputs.size());
    }
  };
  if (jobs == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < jobs; ++t) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
  }
  return results;
}

void write_batch_csv(const std::vector<BatchResult>& results, const std::string& path) {
  std::ostringstream os;
  os << "input,kind,status,error,out_dir,imu_samples,output_rows,gnss_position_fused,gnss_position_gated,"
        "gnss_velocity_fused,gnss_velocity_gated,mag_fused,mag_gated,warnings,run_time_s,truth_epochs,"
        "horizontal_rms_m,horizontal_p95_m,horizontal_max_m,vertical_rms_m\n";
  for (const BatchResult& r : results) {
    os << cell(r.input.path) << ',' << to_string(r.input.kind) << ',' << (r.ok ? "ok" : "failed") << ','
       << cell(r.error) << ',' << cell(r.out_dir) << ',';
    if (r.ok) {
      const FuseSummary& s = r.summary;
      os << s.imu.used << ',' << s.output_rows << ',' << s.gnss_position.fused << ',' << s.gnss_position.gated << ','
         << s.gnss_velocity.fused << ',' << s.gnss_velocity.gated << ',' << s.mag.fused << ',' << s.mag.gated << ','
         << s.warnings.size() << ',';
    } else {
      os << ",,,,,,,,,";
    }
    os << num(r.run_time_s, 3) << ',';
    if (r.has_truth)
      os << r.errors.epochs << ',' << num(r.errors.horizontal_rms_m, 4) << ',' << num(r.errors.horizontal_p95_m, 4) << ','
         << num(r.errors.horizontal_max_m, 4) << ',' << num(r.errors.vertical_rms_m, 4);
    else
      os << ",,,,";
    os << '\n';
  }
  imunav::write_file_atomic(path, os.str());
}

}  // namespace imunav::engine
