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
// folder and what it holds, and how to force it (`force_hint`: the CLI's "--force", Python's
// "force=True"); std::filesystem errors become OutputError too.
void prepare_output_dir(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint = "--force");

// A command's output folder for its lifetime: prepare_output_dir() in the constructor, and in the
// destructor the folders it created (the output folder and any missing parents) are removed again
// while they are empty. A command that stops on bad input or a refusal leaves no trace; one that
// wrote its files leaves them (and the folders holding them) as they are. Folders that existed
// before are never removed.
class OutputDir {
 public:
  OutputDir(const std::string& dir, OutputKind kind, bool force, const std::string& force_hint = "--force");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  const std::vector<std::string>& created() const noexcept { return created_; }  // outermost first

 private:
  std::vector<std::string> created_;
};

// A single output file (decode --out): an existing file is refused (OutputError) unless `force`.
void check_output_file(const std::string& path, bool force, const std::string& force_hint = "--force");

}  // namespace imunav::io
