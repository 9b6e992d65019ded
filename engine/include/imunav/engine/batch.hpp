// Fleets of recordings: finding the inputs under folders, reading one (a dataset directory or an
// IMUnav device log) without printing, and fusing many of them on worker threads (imunav batch;
// the Python module's fuse() uses read_recording() too).
//
// Thread safety: engine::fuse() keeps no mutable static state (every run builds its own filter,
// earth and magnetic models), so independent runs may go on in parallel; tuning::tune() already
// relies on that.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {

enum class RecordingKind { dataset, imunav_log };
const char* to_string(RecordingKind k);  // "dataset" | "log"

// A Sensor Logger export folder: decoded as `imunav fuse DIR` does (io::open_input). Another
// directory: io::read_dataset(). A regular file: an IMUnav .BIN or logger CSV, decoded exactly as
// `imunav fuse FILE` does (default ImunavOptions: ADIS16505, the logger's sensor-to-body rotation).
// Throws imunav::InputError / std::invalid_argument naming the path (no such path, empty file, not a
// known log, a GNSS-only log, no usable records, fewer than two IMU samples).
imunav::Dataset read_recording(const std::string& path);

struct BatchInput {
  std::string path;  // as found (root joined with the relative path)
  RecordingKind kind = RecordingKind::dataset;
};

// Every dataset directory (a directory holding imu.csv; not descended into), every Sensor Logger
// export folder (io::is_phone_export; kind imunav_log, "log"; not descended into) and every IMUnav
// log (a *.bin file of any case, or a *.csv whose first line is the logger header) under `roots`,
// sorted by path within each root, roots in the order given. A root may itself be a dataset
// directory or a log. A root that does not exist throws std::invalid_argument. Directories named
// `exclude` (e.g. the output folder) are skipped.
std::vector<BatchInput> find_batch_inputs(const std::vector<std::string>& roots, const std::string& exclude = "");

// One result folder name per input: the directory name (a dataset or a phone export), or the log's file name without its
// extension; a name already taken gets "-2", "-3", ... (in input order, so it is deterministic).
std::vector<std::string> batch_output_names(const std::vector<BatchInput>& inputs);

struct BatchResult {
  BatchInput input;
  std::string out_dir;
  bool ok = false;
  std::string error;    // what() of the failure, empty when ok
  FuseSummary summary;  // valid when ok
  double run_time_s = 0;  // wall time of read + fuse + write + evaluate
  bool has_truth = false;
  analysis::ErrorStats errors;    // of trajectory.csv against truth.csv, when has_truth
};

struct BatchOptions {
  int jobs = 0;  // worker threads; 0: std::thread::hardware_concurrency()
  // Called from the worker thread when an input is done (calls are serialised by a mutex).
  std::function<void(const BatchResult&, std::size_t done, std::size_t total)> on_done;
};

// Fuses every input with `config` into out_dir/<batch_output_names()[i]> (trajectory.csv,
// summary.json, events.csv, as `imunav fuse`). A failing input is recorded (ok = false, error)
// and does not stop the others. Results are in input order.
std::vector<BatchResult> run_batch(const std::vector<BatchInput>& inputs, const imunav::Config& config,
                                   const std::string& out_dir, const BatchOptions& options = {});

// batch.csv: one row per result: input,kind,status,error,out_dir,imu_samples,output_rows,
// gnss_position_fused,gnss_position_gated,gnss_velocity_fused,gnss_velocity_gated,mag_fused,mag_gated,
// warnings,run_time_s,truth_epochs,horizontal_rms_m,horizontal_p95_m,horizontal_max_m,vertical_rms_m
// (status ok | failed; cells quoted as RFC 4180 when needed; empty cells where there is no value).
// Written to PATH.tmp and renamed.
void write_batch_csv(const std::vector<BatchResult>& results, const std::string& path);

}  // namespace imunav::engine
