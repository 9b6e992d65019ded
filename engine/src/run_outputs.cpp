// The output directory of a fuse run: trajectory.csv (streamed while fusing), summary.json,
// events.csv, innovations.csv and the map files.
#include <filesystem>
#include <string>
#include <vector>

#include "imunav/base/files.hpp"
#include "imunav/base/version.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/geojson_writer.hpp"
#include "imunav/io/kml_writer.hpp"
#include "imunav/io/run_csv.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace imunav::engine {

FuseSummary fuse_to_directory(const std::string& dataset_dir, const imunav::Config& config, const std::string& out_dir,
                              const Progress& progress) {
  return fuse_dataset_to_directory(io::read_dataset(dataset_dir), dataset_dir, config, out_dir, progress);
}

FuseSummary fuse_dataset_to_directory(const imunav::Dataset& data, const std::string& source, const imunav::Config& config,
                                      const std::string& out_dir, const Progress& progress,
                                      const std::string& command_line) {
  const std::string& dataset_dir = source;
  const std::filesystem::path out(out_dir);
  std::filesystem::create_directories(out_dir);
  const std::string traj_path = (out / "trajectory.csv").string();
  const std::string events_path = (out / "events.csv").string();
  const std::string innovations_path = (out / "innovations.csv").string();
  io::TrajectoryWriter writer(traj_path, config.output.extra_columns);
  std::vector<io::GeoPoint> track;  // for the map files
  FuseSummary s = fuse(
      data, config,
      [&](const imunav::TrajectoryRow& r) {
        writer.write(r);
        track.push_back({r.t, r.lat, r.lon, r.alt});
      },
      progress);
  writer.close();
  nlohmann::json j = summary_to_json(s);
  j["dataset"] = dataset_dir;
  j["trajectory"] = traj_path;
  j["events"] = events_path;
  j["innovations"] = innovations_path;
  if (!command_line.empty()) j["command_line"] = command_line;
  j["imunav_version"] = imunav::version();
  j["config"] = io::config_to_json(config);
  imunav::write_file_atomic((out / "summary.json").string(), j.dump(2) + "\n");
  io::write_events_csv(s.events, events_path);
  io::write_innovations_csv(s.innovations, innovations_path);
  const io::MapTracks map = io::map_tracks(data.info.name.empty() ? dataset_dir : data.info.name, track, data.gnss, data.truth);
  io::write_geojson(map, (out / "trajectory.geojson").string());
  io::write_kml(map, (out / "trajectory.kml").string());
  return s;
}

}  // namespace imunav::engine
