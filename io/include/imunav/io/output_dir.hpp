// Where a command writes: a dataset directory (decode --dataset, simulate --out) or a run's
// directory (fuse --out). No command deletes or overwrites a user's files unless told to: a
// folder that already holds a dataset, a run or other files is refused (OutputError) unless
// `force`; with `force` only the files of the kind being written are removed, so that a run's
// folder holds that run's files alone, and files of any other name are left as they are.
#pragma once

#include <string>
#include <vector>

namespace imunav::io {

// The files of a dataset directory (docs/dataset-format.md) and of a run (imunav fuse).
const std::vector<std::string>& dataset_file_names();
const std::vector<std::string>& run_file_names();

enum class OutputKind { dataset, run };

// Creates `dir` if needed, or checks what it holds (see above). Throws OutputError naming the
// folder and what it holds; std::filesystem errors become OutputError too.
void prepare_output_dir(const std::string& dir, OutputKind kind, bool force);

// A single output file (decode --out): an existing file is refused (OutputError) unless `force`.
void check_output_file(const std::string& path, bool force);

}  // namespace imunav::io
