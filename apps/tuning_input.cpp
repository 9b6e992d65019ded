#include "tuning_input.hpp"

#include <filesystem>
#include <stdexcept>

#include "log_input.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/io/dataset_reader.hpp"

namespace imunav::cli {

imunav::Dataset read_dataset_or_log(const std::string& path, bool quiet) {
  namespace fs = std::filesystem;
  if (fs::is_directory(path)) return io::read_dataset(path);
  if (!fs::is_regular_file(path)) throw std::invalid_argument(path + ": no such dataset directory or log file");
  const std::string bytes = imunav::read_file(path);
  const io::LogType type = log_type_of(path, bytes);
  if (type != io::LogType::imunav_bin && type != io::LogType::imunav_csv)
    throw std::invalid_argument(path + ": a " + std::string(io::log_type_name(type)) +
                                " file has no IMU data; give a dataset directory or an IMUnav .BIN / logger CSV");
  imunav::Dataset d = imunav_dataset(decode_imunav(path, bytes, type, quiet), io::ImunavOptions{}, quiet);
  if (d.dir.empty()) d.dir = path;
  return d;
}

}  // namespace imunav::cli
