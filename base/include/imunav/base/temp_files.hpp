// Temporary files that must not outlive an interrupted run. A writer registers its "<file>.tmp"
// while it exists (TempFileGuard); install_temp_file_cleanup() makes SIGINT and SIGTERM remove
// every registered file before the process ends with that signal. Failures and exceptions are
// handled by the writers themselves (they remove their temporary file).
#pragma once

#include <string>

namespace imunav {

// Registers `path` for removal on SIGINT / SIGTERM for the guard's lifetime. Thread-safe. When
// more files are open at once than the registry holds, the extra ones are not registered.
class TempFileGuard {
 public:
  explicit TempFileGuard(const std::string& path) noexcept;
  ~TempFileGuard();
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;

 private:
  int slot_;
};

// Installs the SIGINT / SIGTERM handlers (for programs: the CLI calls it once at start).
void install_temp_file_cleanup();

// Removes every registered file now (async-signal-safe: what the handler calls).
void remove_registered_temp_files() noexcept;

}  // namespace imunav
