#include <imunav/base/error.hpp>

#include <utility>

namespace imunav {

std::string InputError::format(const std::string& file, std::size_t line, const std::string& field,
                               const std::string& message, FieldKind kind) {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line > 0) s += ":" + std::to_string(line);
  s += ": ";
  if (!field.empty()) {
    if (kind == FieldKind::column) s += "column '" + field + "': ";
    else if (kind == FieldKind::key) s += "key '" + field + "': ";
  }
  s += message;
  return s;
}

InputError::InputError(std::string file, std::size_t line, std::string field, std::string message,
                       FieldKind kind)
    : std::runtime_error(format(file, line, field, message, kind)),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)),
      message_(std::move(message)),
      kind_(kind) {}

}  // namespace imunav
