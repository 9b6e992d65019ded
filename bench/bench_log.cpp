// Whole-log throughput on the generated one-hour drive (drive_log.hpp), output at 10 Hz:
//   BM_LogThroughput   the `imunav fuse` path: engine::fuse_to_directory (read and validate
//                      the dataset, fuse, write trajectory.csv and summary.json)
//   BM_LogParse        io::read_dataset alone
//   BM_LogFuseInMemory engine::fuse on the parsed dataset, rows built but not written
// Counters: imu_samples_per_s (IMU samples per second of wall time), realtime_x (hours of
// log per hour of wall time), and the row counts.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "drive_log.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/dataset_reader.hpp"

namespace {

using namespace imunav;

const bench::DriveLogInfo& drive() {
  static const bench::DriveLogInfo info = [] {
    bench::DriveLogInfo i = bench::drive_log();
    if (i.generate_s > 0)
      std::fprintf(stderr, "bench: generated the one-hour drive in %s (%.1f s)\n", i.dir.c_str(), i.generate_s);
    return i;
  }();
  return info;
}

void set_counters(benchmark::State& state, double log_s, std::size_t output_rows) {
  const double n = static_cast<double>(drive().imu_rows);
  state.counters["imu_samples_per_s"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["realtime_x"] = benchmark::Counter(log_s, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["imu_rows"] = n;
  if (output_rows) state.counters["output_rows"] = static_cast<double>(output_rows);
}

// state.range(0): 0 forward filter (the real-time path), 1 with the RTS smoother (the default);
// state.range(1): 1 the forward pass through the batch engine's pass (forward_engine "host")
// instead of the online engine's (the default).
void BM_LogThroughput(benchmark::State& state) {
  const std::string dir = drive().dir;
  imunav::Config config = bench::drive_config(state.range(0) == 1);
  if (state.range(1) == 1) config.forward_engine = "host";
  const std::string out = dir + "-out-" + std::to_string(::getpid());
  std::size_t rows = 0;
  double log_s = 0;
  for (auto _ : state) {
    const engine::FuseSummary s = engine::fuse_to_directory(dir, config, out);
    rows = s.output_rows;
    log_s = static_cast<double>(s.imu.input - 1) / s.imu_sample_rate_hz;
    if (s.mag.fused < s.mag.input * 9 / 10 || s.gnss_position.fused < s.gnss_position.input * 9 / 10) {
      state.SkipWithError("the drive did not fuse cleanly (see summary.json)");
      return;
    }
  }
  std::filesystem::remove_all(out);
  set_counters(state, log_s, rows);
}

void BM_LogParse(benchmark::State& state) {
  const std::string dir = drive().dir;
  for (auto _ : state) {
    const imunav::Dataset d = io::read_dataset(dir);
    benchmark::DoNotOptimize(d.imu.data());
  }
  set_counters(state, static_cast<double>(drive().imu_rows - 1) / 400.0, 0);
}

void BM_LogFuseInMemory(benchmark::State& state) {
  const imunav::Dataset data = io::read_dataset(drive().dir);
  const imunav::Config config = bench::drive_config();
  std::size_t rows = 0;
  double sink_sum = 0;
  for (auto _ : state) {
    const engine::FuseSummary s = engine::fuse(data, config, [&](const imunav::TrajectoryRow& r) { sink_sum += r.t; });
    rows = s.output_rows;
  }
  benchmark::DoNotOptimize(sink_sum);
  set_counters(state, static_cast<double>(data.imu.size() - 1) / 400.0, rows);
}

}  // namespace

BENCHMARK(BM_LogThroughput)
    ->ArgNames({"smooth", "host"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_LogParse)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_LogFuseInMemory)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
