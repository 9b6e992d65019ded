// Reading a whole file, and writing one so that no reader ever sees half of it.
#pragma once

#include <string>
#include <string_view>

namespace imunav {

// Reads a whole file into a string; InputError(path, 0, ...) if it cannot be opened or read.
std::string read_file(const std::string& path);

// Writes `content` to path + ".tmp", then renames it to `path`; OutputError naming the
// file on failure (the temporary file is removed).
void write_file_atomic(const std::string& path, std::string_view content);

}  // namespace imunav
