// imunav batch: every dataset directory and IMUnav log under some folders, fused on worker
// threads into one result folder each, plus batch.csv with their summaries.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "imunav/engine/batch.hpp"
#include "imunav/io/config_loader.hpp"

namespace imunav::cli {
namespace {

namespace fs = std::filesystem;

struct BatchArgs {
  std::vector<std::string> roots;
  std::string out, config_path;
  int jobs = 0;
  bool smooth = false, no_smooth = false, quiet = false;
};

int run_batch_command(const BatchArgs& a) {
  imunav::Config config = a.config_path.empty() ? io::default_config() : io::load_config(a.config_path);
  if (a.smooth || a.no_smooth) config.smoother.enabled = a.smooth;
  const std::vector<engine::BatchInput> inputs = engine::find_batch_inputs(a.roots, a.out);
  if (inputs.empty())
    throw std::invalid_argument("no dataset directory (with imu.csv) or IMUnav log (.BIN, logger CSV) found");
  fs::create_directories(a.out);
  engine::BatchOptions opt;
  opt.jobs = a.jobs;
  if (!a.quiet)
    opt.on_done = [](const engine::BatchResult& r, std::size_t done, std::size_t total) {
      if (r.ok)
        std::fprintf(stderr, "[%zu/%zu] ok      %s -> %s (%zu rows, %.2f s)\n", done, total, r.input.path.c_str(),
                     r.out_dir.c_str(), r.summary.output_rows, r.run_time_s);
      else
        std::fprintf(stderr, "[%zu/%zu] FAILED  %s: %s\n", done, total, r.input.path.c_str(), r.error.c_str());
    };
  const std::vector<engine::BatchResult> results = engine::run_batch(inputs, config, a.out, opt);
  const std::string table = (fs::path(a.out) / "batch.csv").string();
  engine::write_batch_csv(results, table);
  std::size_t failed = 0;
  for (const auto& r : results) failed += r.ok ? 0 : 1;
  std::printf("batch: %zu input(s), %zu ok, %zu failed; table: %s\n", results.size(), results.size() - failed, failed,
              table.c_str());
  for (const auto& r : results)
    if (!r.ok) std::printf("  failed: %s: %s\n", r.input.path.c_str(), r.error.c_str());
  return failed ? 1 : 0;
}

}  // namespace

void add_batch_command(CLI::App& app, Commands& out) {
  auto a = std::make_shared<BatchArgs>();
  auto* cmd = app.add_subcommand(
      "batch", "fuse every dataset directory and IMUnav log under folders on worker threads (one result folder each + batch.csv)");
  cmd->add_option("DIR", a->roots, "folders searched recursively (a dataset directory or a log may be given directly)")
      ->required();
  cmd->add_option("--out", a->out, "output folder: <out>/<name>/ per input and <out>/batch.csv")->required();
  cmd->add_option("--jobs,-j", a->jobs, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--config", a->config_path, "JSON configuration used for every input");
  cmd->add_flag("--smooth", a->smooth, "Rauch-Tung-Striebel smoothing (the default)");
  cmd->add_flag("--no-smooth", a->no_smooth, "forward filter only")->excludes("--smooth");
  cmd->add_flag("-q,--quiet", a->quiet, "no per-input progress on stderr");
  out.push_back({cmd, [a] { return run_batch_command(*a); }});
}

}  // namespace imunav::cli
