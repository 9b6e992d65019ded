#include "imunav/earth/data_dir.hpp"

#include <cstdlib>
#include <system_error>
#include <filesystem>

#ifndef IMUNAV_DEFAULT_DATA_DIR
#error "IMUNAV_DEFAULT_DATA_DIR must be defined by the build (see earth/CMakeLists.txt)"
#endif
#ifndef IMUNAV_INSTALL_DATA_DIR
#error "IMUNAV_INSTALL_DATA_DIR must be defined by the build (see earth/CMakeLists.txt)"
#endif

namespace imunav::earth {

namespace {

bool is_dir(const std::filesystem::path& p) {
  std::error_code ec;
  return !p.empty() && std::filesystem::is_directory(p, ec);
}

// <dir of the running executable>/../share/imunav (Linux /proc/self/exe), for a tree installed
// with `cmake --install --prefix P` into another prefix than the configured one, when the
// program itself lives in P/bin. Empty when unknown.
std::filesystem::path next_to_executable() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return {};
  return exe.parent_path().parent_path() / "share" / "imunav";
}

}  // namespace

std::string default_data_dir() {
  const char* env = std::getenv("IMUNAV_DATA_DIR");
  if (env != nullptr && *env != '\0') return env;
  if (is_dir(IMUNAV_DEFAULT_DATA_DIR)) return IMUNAV_DEFAULT_DATA_DIR;
  if (is_dir(IMUNAV_INSTALL_DATA_DIR)) return IMUNAV_INSTALL_DATA_DIR;
  const std::filesystem::path rel = next_to_executable();
  if (is_dir(rel)) return rel.string();
  // Nothing found: the source-tree path, so that the error names the built-in location.
  return IMUNAV_DEFAULT_DATA_DIR;
}

}  // namespace imunav::earth
