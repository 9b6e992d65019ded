#include <imunav/base/files.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/temp_files.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <system_error>

namespace imunav {

namespace fs = std::filesystem;

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, 0, "", "is a directory, not a file", FieldKind::none);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, 0, "", std::string("cannot open file: ") + std::strerror(errno), FieldKind::none);
  std::string text;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > 0) {
    // Read straight into the string; fall through to the loop for anything appended meanwhile.
    text.resize(static_cast<std::size_t>(size));
    text.resize(std::fread(text.data(), 1, text.size(), f.get()));
  }
  char buf[1 << 16];
  while (!std::ferror(f.get()) && !std::feof(f.get())) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f.get());
    text.append(buf, n);
    if (n == 0) break;
  }
  if (std::ferror(f.get()))
    throw InputError(path, 0, "", std::string("cannot read file: ") + std::strerror(errno), FieldKind::none);
  return text;
}

void write_file_atomic(const std::string& path, std::string_view content) {
  const std::string tmp = path + ".tmp";
  const TempFileGuard guard(tmp);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(tmp.c_str(), "wb"), &std::fclose);
  if (!f) throw OutputError(tmp, std::string("cannot open for writing: ") + std::strerror(errno));
  const bool wrote = std::fwrite(content.data(), 1, content.size(), f.get()) == content.size();
  const bool flushed = std::fflush(f.get()) == 0;
  const int err = errno;
  const bool closed = std::fclose(f.release()) == 0;
  std::error_code ec;
  if (!wrote || !flushed || !closed) {
    fs::remove(tmp, ec);
    throw OutputError(tmp, std::string("write failed: ") + std::strerror(err));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw OutputError(tmp, "cannot rename to " + path + ": " + ec.message());
  }
}

}  // namespace imunav
