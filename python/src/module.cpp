// imunav._imunav: the Python bindings (pybind11). The pure-Python package python/imunav/
// re-exports these and documents them; the conversions between the C++ structures and numpy
// arrays / dicts live in convert.hpp.
//
// Errors, the CLI's classes (README "exit codes"): imunav::InputError becomes imunav.InputError (a
// ValueError; exit code 3) whose message is what() of the C++ error ("<file>:<line>: column 'x':
// ...") and whose attributes file, line, field, message carry the location; imunav::OutputError
// becomes imunav.OutputError (an OSError; exit code 4) with attribute path; std::invalid_argument
// becomes ValueError (usage, exit code 2), other std::exception RuntimeError.
// Long calls (reading, decoding, fusing, simulating, tuning) release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "convert.hpp"
#include "imunav/base/version.hpp"
#include "imunav/engine/batch.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/insfilter_marg.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/base/error.hpp"
#include "imunav/base/files.hpp"
#include "imunav/io/imunav_log.hpp"
#include "imunav/io/log_type.hpp"
#include "imunav/io/nmea.hpp"
#include "imunav/io/open_input.hpp"
#include "imunav/io/output_dir.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "imunav/io/ubx.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"
#include "imunav/io/calibration.hpp"
#include "imunav/tuning/tune.hpp"

namespace py = pybind11;
using namespace imunav;
using namespace imunav::pybind;

namespace {

// ---- Configuration -------------------------------------------------------------------------

// None: the defaults; str / os.PathLike: a JSON file (io::load_config); dict: the same keys.
imunav::Config config_from_object(const py::object& config) {
  if (config.is_none()) return io::default_config();
  if (py::isinstance<py::dict>(config)) return io::config_from_json(to_json(config), "config");
  return io::load_config(path_string(config));
}

// ---- Recordings ------------------------------------------------------------------------------

// A path (dataset directory or IMUnav log) or a dataset dict (read_dataset(), decode()["dataset"]).
imunav::Dataset recording_from_object(const py::object& input, std::string* source) {
  if (py::isinstance<py::dict>(input)) {
    imunav::Dataset d = dataset_from_dict(input.cast<py::dict>());
    *source = d.dir.empty() ? std::string("<dataset dict>") : d.dir;
    return d;
  }
  *source = path_string(input);
  py::gil_scoped_release nogil;
  return engine::read_recording(*source);
}

// A dataset written as `imunav simulate --out` / `decode --dataset` write it: a folder holding a
// dataset, a run or other files is refused (OutputError) unless `force`.
void write_dataset_dir(const imunav::Dataset& d, const std::string& dir, bool force) {
  io::prepare_output_dir(dir, io::OutputKind::dataset, force, "force=True");
  io::write_dataset(d, dir);
}

io::LogType log_type_option(const std::string& s) {
  if (const std::optional<io::LogType> t = io::log_type_from_option(s)) return *t;
  throw std::invalid_argument("type: expected 'auto', 'bin', 'csv', 'ulog', 'ros2', 'ubx' or 'nmea', got '" + s + "'");
}

py::dict report_dict(const io::DecodeReport& r) {
  py::dict d;
  d["problems"] = r.problems;
  d["messages"] = r.messages;
  return d;
}

bool is_imunav(io::LogType t) { return t == io::LogType::imunav_bin || t == io::LogType::imunav_csv; }

py::dict decode(const py::object& path_obj, const std::string& type_name, const std::string& imu,
                const py::object& rpy, bool allow_no_checksum, double uere) {
  const std::string path = path_string(path_obj);
  if (imu != "adis" && imu != "mpu") throw std::invalid_argument("imu: expected 'adis' or 'mpu', got '" + imu + "'");
  io::InputOptions options;
  options.take = io::InputTake::device_log;
  options.type = log_type_option(type_name);
  options.make_dataset = false;  // made below without the CLI's check for two IMU samples
  options.nmea.allow_missing_checksum = allow_no_checksum;
  options.nmea.uere_m = uere;
  options.messages.unknown_type =
      "not a known device log: expected an IMUnav .BIN, an IMUnav logger CSV, a PX4 ULog, a ROS 2 bag, UBX, NMEA or a "
      "Sensor Logger export folder; force a type with type=";
  io::ImunavOptions opt;
  opt.imu = imu == "mpu" ? io::ImunavImu::mpu : io::ImunavImu::adis;
  const bool has_rpy = !rpy.is_none();
  // Called without the GIL; the rotation is read (and may fail) before the log is decoded.
  options.events.type_known = [&](const io::OpenedInput& in, const io::InputOptions&) {
    if (!is_imunav(in.type)) {
      if (imu != "adis" || has_rpy)
        throw std::invalid_argument("imu and sensor_to_body_rpy apply to IMUnav logs only (" + path + " is " +
                                    io::log_type_name(in.type) + ")");
      return;
    }
    if (has_rpy) {
      py::gil_scoped_acquire gil;
      const Eigen::Vector3d a = rpy.cast<Eigen::Vector3d>();
      opt.R_body_sensor = imunav::rotation_from_rpy_deg(a.x(), a.y(), a.z());
    }
  };
  io::OpenedInput in;
  imunav::Dataset ds;
  {
    py::gil_scoped_release nogil;
    in = io::open_input(path, options);
    if (is_imunav(in.type)) ds = io::imunav_to_dataset(in.imunav, opt, &in.conversion);
    if (in.type == io::LogType::ulog) ds = io::ulog_to_dataset(in.ulog, {}, &in.ulog_conversion);
    if (in.type == io::LogType::phone) ds = io::phone_to_dataset(in.phone, {}, &in.phone_conversion);
    if (in.type == io::LogType::ros2_bag) ds = io::ros2_to_dataset(in.ros2, {}, &in.ros2_conversion);
  }
  py::dict out;
  out["path"] = path;
  out["type"] = io::log_type_name(in.type);
  if (is_imunav(in.type)) {
    const io::ImunavLog& log = in.imunav;
    const io::ImunavConversion& conv = in.conversion;
    out["records"] = imunav_records_dict(log);
    py::dict rep = report_dict(log.report);
    rep["records"] = log.report.records;
    rep["bad_records"] = log.report.bad_records;
    rep["rejected_blocks"] = std::vector<std::size_t>(log.report.rejected_blocks.begin(), log.report.rejected_blocks.end());
    rep["garbage_bytes"] = log.report.garbage_bytes;
    rep["truncated_bytes"] = log.report.truncated_bytes;
    out["report"] = rep;
    py::dict c;
    c["imu_samples"] = conv.imu_samples;
    c["mag_samples"] = conv.mag_samples;
    c["gnss_fixes"] = conv.gnss_fixes;
    c["gnss_no_fix"] = conv.gnss_no_fix;
    c["wraps"] = conv.wraps;
    c["gaps"] = conv.gaps;
    c["missing_samples"] = conv.missing_samples;
    c["t_first"] = conv.t_first;
    c["t_last"] = conv.t_last;
    c["first_fix_utc"] = conv.first_fix_utc;
    out["conversion"] = c;
    out["dataset"] = dataset_dict(ds);
    return out;
  }
  if (in.type == io::LogType::ulog) {
    const io::UlogReport& r = in.ulog.report;
    py::dict rep = report_dict(r);
    rep["message_count"] = r.messages;
    rep["data_messages"] = r.data_messages;
    rep["skipped_messages"] = r.skipped_messages;
    rep["unknown_types"] = r.unknown_types;
    rep["resyncs"] = r.resyncs;
    rep["garbage_bytes"] = r.garbage_bytes;
    rep["truncated_bytes"] = r.truncated_bytes;
    rep["truncated_at"] = r.truncated_at;
    rep["dropouts"] = r.dropouts;
    rep["dropout_ms"] = r.dropout_ms;
    out["report"] = rep;
    const io::UlogConversion& conv = in.ulog_conversion;
    py::dict c;
    c["imu_topic"] = conv.imu_topic;
    c["mag_topic"] = conv.mag_topic;
    c["mag_instance"] = conv.mag_instance;
    c["mag_candidates"] = conv.mag_candidates;
    c["gnss_topic"] = conv.gnss_topic;
    c["truth_topic"] = conv.truth_topic;
    c["unused_topics"] = conv.unused_topics;
    out["conversion"] = c;
    out["dataset"] = dataset_dict(ds);
    out["warnings"] = ds.warnings;
    return out;
  }
  if (in.type == io::LogType::phone) {
    const io::PhoneConversion& conv = in.phone_conversion;
    out["report"] = report_dict(conv.report);
    py::dict c;
    c["platform"] = conv.platform;
    c["device"] = conv.device;
    c["accel_source"] = conv.accel_source;
    c["accel_negated"] = conv.accel_negated;
    c["imu_samples"] = conv.imu_samples;
    c["mag_samples"] = conv.mag_samples;
    c["gnss_fixes"] = conv.gnss_fixes;
    c["gnss_velocities"] = conv.gnss_velocities;
    c["imu_outside_accel"] = conv.imu_outside_accel;
    c["imu_in_accel_gap"] = conv.imu_in_accel_gap;
    c["gnss_invalid"] = conv.gnss_invalid;
    c["median_h_acc_radius_m"] = conv.median_h_acc_radius_m;
    c["start_utc"] = conv.start_utc;
    c["unused_files"] = in.phone.unused_files;
    out["conversion"] = c;
    out["dataset"] = dataset_dict(ds);
    out["warnings"] = ds.warnings;
    return out;
  }
  if (in.type == io::LogType::ros2_bag) {
    const io::RosBagReport& r = in.ros2.report;
    py::dict rep = report_dict(r);
    rep["files"] = in.ros2.files;
    rep["message_count"] = r.total_messages;
    rep["decoded"] = r.decoded;
    rep["bad_messages"] = r.bad_messages;
    rep["skipped_topics"] = r.skipped_topics;
    rep["other_messages"] = r.other_messages;
    out["report"] = rep;
    const io::RosConversion& conv = in.ros2_conversion;
    py::dict c;
    c["imu_topic"] = conv.imu_topic;
    c["mag_topic"] = conv.mag_topic;
    c["gnss_topic"] = conv.gnss_topic;
    c["reference_topic"] = conv.reference_topic;
    c["candidates"] = conv.candidates;
    c["unused_topics"] = conv.unused_topics;
    out["conversion"] = c;
    out["dataset"] = dataset_dict(ds);
    out["warnings"] = ds.warnings;
    return out;
  }
  if (in.type == io::LogType::ubx) {
    const io::UbxLog& log = in.ubx;
    py::dict rep = report_dict(log.report);
    rep["frames"] = log.report.frames;
    rep["nav_pvt"] = log.report.nav_pvt;
    rep["bad_checksum"] = log.report.bad_checksum;
    rep["bad_length"] = log.report.bad_length;
    rep["truncated"] = log.report.truncated;
    rep["garbage_bytes"] = log.report.garbage_bytes;
    rep["nmea_sentences"] = log.report.nmea_sentences;
    rep["epochs_dropped"] = in.ubx_dropped.problems;
    rep["conversion_messages"] = in.ubx_dropped.messages;
    out["report"] = rep;
    out["gnss"] = gnss_dict(in.ubx_gnss);
    out["time_origin"] = "GPS time of week (t = iTOW / 1000)";
    return out;
  }
  const io::NmeaLog& log = in.nmea;
  const io::NmeaGnss& g = in.nmea_gnss;
  py::dict rep = report_dict(log.report);
  rep["lines"] = log.report.lines;
  rep["sentences"] = log.report.sentences;
  rep["bad_checksum"] = log.report.bad_checksum;
  rep["missing_checksum"] = log.report.missing_checksum;
  rep["malformed"] = log.report.malformed;
  rep["not_sentences"] = log.report.not_sentences;
  rep["untimed"] = log.report.untimed;
  out["report"] = rep;
  out["gnss"] = gnss_dict(g.rows);
  out["time_origin"] = g.time_origin;
  out["warnings"] = g.warnings;
  return out;
}

// ---- Fusing ----------------------------------------------------------------------------------

py::tuple fuse(const py::object& input, const py::object& config_obj, const py::object& smooth,
               const py::object& output_rate, bool mag, bool gnss_velocity, const py::object& calibration) {
  imunav::Config config = config_from_object(config_obj);
  if (!smooth.is_none()) config.smoother.enabled = smooth.cast<bool>();
  if (!output_rate.is_none()) {
    const double r = output_rate.cast<double>();
    if (!(r >= 0)) throw std::invalid_argument("output_rate: must be >= 0 Hz, got " + std::to_string(r));
    config.output.rate_hz = r;
  }
  if (!mag) config.mag.enabled = false;
  if (!gnss_velocity) config.gnss.use_velocity = false;
  const std::string cal_path = calibration.is_none() ? std::string() : path_string(calibration);
  std::string source;
  imunav::Dataset data = recording_from_object(input, &source);
  std::vector<imunav::TrajectoryRow> rows;
  engine::FuseSummary s;
  {
    py::gil_scoped_release nogil;
    if (!cal_path.empty()) io::apply_calibration(data, io::load_calibration(cal_path));
    s = engine::fuse(data, config, [&](const imunav::TrajectoryRow& r) { rows.push_back(r); });
  }
  nlohmann::json j = engine::summary_to_json(s);
  j["dataset"] = source;
  j["imunav_version"] = imunav::version();  // what reproduces the run, as in a run's summary.json
  j["config"] = io::config_to_json(config);
  return py::make_tuple(trajectory_dict(rows, config.output.extra_columns), from_json(j));
}

py::dict simulate(const py::object& scenario, const py::object& seed, const py::object& out,
                  const std::vector<std::string>& sensor_dirs, bool force) {
  const std::string path = path_string(scenario);
  const std::string out_dir = out.is_none() ? std::string() : path_string(out);
  const bool has_seed = !seed.is_none();
  const long long seed_value = has_seed ? seed.cast<long long>() : 0;
  if (has_seed && seed_value < 0) throw std::invalid_argument("seed: must be >= 0");
  imunav::Dataset d;
  sim::SimulationReport r;
  std::uint64_t used_seed = 0;
  {
    py::gil_scoped_release nogil;
    const sim::Scenario sc = sim::load_scenario(path, sim::PresetDirs{sensor_dirs});
    used_seed = has_seed ? static_cast<std::uint64_t>(seed_value) : sc.seed;
    d = sim::simulate(sc, used_seed, &r);
    if (!out_dir.empty()) write_dataset_dir(d, out_dir, force);
  }
  py::dict ds = dataset_dict(d);
  py::dict rep;
  rep["seed"] = used_seed;
  rep["duration_s"] = r.duration_s;
  rep["imu_samples"] = r.imu_samples;
  rep["imu_dropped"] = r.imu_dropped;
  rep["mag_samples"] = r.mag_samples;
  rep["gnss_fixes"] = r.gnss_fixes;
  rep["gnss_outage_slots"] = r.gnss_outage_slots;
  rep["gnss_outlier_t"] = to_array(r.gnss_outlier_t);
  rep["truth_samples"] = r.truth_samples;
  rep["gyro_turn_on_bias"] = Eigen::Vector3d(r.gyro_turn_on_bias);
  rep["accel_turn_on_bias"] = Eigen::Vector3d(r.accel_turn_on_bias);
  rep["gravity_m_s2"] = r.gravity_m_s2;
  ds["simulation"] = rep;
  return ds;
}

// A path or an iterable of paths / dataset dicts -> a list.
py::list path_list(const py::object& o) {
  if (py::isinstance<py::str>(o) || py::hasattr(o, "__fspath__") || py::isinstance<py::dict>(o)) {
    py::list l;
    l.append(o);
    return l;
  }
  return py::list(o);
}

py::dict tune(const py::object& inputs_obj, const py::object& config_obj, const std::vector<std::string>& params,
              bool truth_free, int max_iterations, int threads, double prior_decades, const py::object& out,
              const std::string& objective, bool force) {
  // Refused before the (long) tuning, not after it.
  if (!out.is_none()) io::check_output_file(path_string(out), force, "force=True");
  const imunav::Config base = config_from_object(config_obj);
  std::vector<imunav::Dataset> data;
  std::vector<std::string> names;
  const py::list inputs = path_list(inputs_obj);
  for (const py::handle h : inputs) {
    std::string source;
    data.push_back(recording_from_object(py::reinterpret_borrow<py::object>(h), &source));
    if (data.back().info.name.empty()) data.back().info.name = source;
    names.push_back(source);
  }
  if (data.empty()) throw std::invalid_argument("tune: no inputs");
  if (!truth_free)
    for (std::size_t i = 0; i < data.size(); ++i)
      if (data[i].truth.empty())
        throw std::invalid_argument(names[i] + " has no truth: give truth_free=True to tune on the innovations");
  if (max_iterations < 1) throw std::invalid_argument("max_iterations: must be >= 1");
  tuning::TuneOptions opt;
  for (const auto& p : params) opt.params.push_back(tuning::tunable_key(p));
  opt.truth_free = truth_free;
  opt.objective = tuning::objective_from_string(objective);
  opt.max_iterations = max_iterations;
  opt.threads = threads;
  opt.prior_decades = prior_decades;
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    j = tuning::tuned_config_json(tuning::tune(data, base, opt));
  }
  if (!out.is_none()) {
    imunav::write_file_atomic(path_string(out), j.dump(2) + "\n");
  }
  return from_json(j);
}

// ---- The MATLAB-style facade -----------------------------------------------------------------

using Filter = InsFilterMARG;

Eigen::Vector3d vec3_or_scalar(const py::object& o, const char* what) {
  if (py::isinstance<py::float_>(o) || py::isinstance<py::int_>(o)) return Eigen::Vector3d::Constant(o.cast<double>());
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(o);
  if (a.size() == 1) return Eigen::Vector3d::Constant(a.data()[0]);
  if (a.size() != 3) throw std::invalid_argument(std::string(what) + ": expected a scalar or 3 values, got " + std::to_string(a.size()));
  return Eigen::Vector3d(a.data()[0], a.data()[1], a.data()[2]);
}

// A covariance: a scalar c (c*I), n values (a diagonal) or an n x n matrix.
Eigen::MatrixXd cov_n(const py::object& o, Eigen::Index n, const char* what) {
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(o);
  if (a.size() == 1) return Eigen::MatrixXd::Identity(n, n) * a.data()[0];
  if (a.ndim() == 1 && a.size() == n) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) m(i, i) = a.data()[i];
    return m;
  }
  if (a.ndim() == 2 && a.shape(0) == n && a.shape(1) == n) {
    Eigen::MatrixXd m(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index k = 0; k < n; ++k) m(i, k) = a.at(i, k);
    return m;
  }
  throw std::invalid_argument(std::string(what) + ": expected a scalar, " + std::to_string(n) + " values or a " +
                              std::to_string(n) + "x" + std::to_string(n) + " matrix");
}

Eigen::Vector3d vec3(const py::object& o, const char* what) {
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(o);
  if (a.size() != 3) throw std::invalid_argument(std::string(what) + ": expected 3 values, got " + std::to_string(a.size()));
  return Eigen::Vector3d(a.data()[0], a.data()[1], a.data()[2]);
}

template <Eigen::Vector3d Filter::*Member>
void def_noise(py::class_<Filter>& c, const char* name, const char* doc) {
  c.def_property(
      name, [](const Filter& f) { return Eigen::Vector3d(f.*Member); },
      [name](Filter& f, const py::object& v) { f.*Member = vec3_or_scalar(v, name); }, doc);
}

void bind_filter(py::module_& m) {
  py::class_<Filter::Residual>(m, "Residual",
                               "[res, resCov] of a fuse / residual call (unpacks as res, resCov), plus accepted")
      .def_readonly("res", &Filter::Residual::res)
      .def_readonly("resCov", &Filter::Residual::resCov)
      .def_readonly("accepted", &Filter::Residual::accepted)
      .def("__iter__", [](const Filter::Residual& r) {
        return py::iter(py::make_tuple(py::cast(r.res), py::cast(r.resCov)));
      })
      .def("__len__", [](const Filter::Residual&) { return 2; })
      .def("__repr__", [](const Filter::Residual& r) {
        return "Residual(" + std::to_string(r.res.size()) + " residuals, accepted=" + (r.accepted ? "True" : "False") + ")";
      });

  py::class_<Filter> c(m, "InsFilterMARG", R"doc(MATLAB insfilterMARG facade (engine/include/imunav/engine/insfilter_marg.hpp).

predict() takes SPECIFIC FORCE in the FRD body frame (a level device at rest reads (0, 0, -9.81));
MATLAB's accelReadings are its negative. correct() and stateinfo() use MATLAB's 1-based indices.)doc");
  c.def(py::init<const std::string&>(), py::arg("ReferenceFrame") = "NED")
      .def_readwrite("IMUSampleRate", &Filter::IMUSampleRate, "Hz")
      .def_property(
          "ReferenceLocation", [](const Filter& f) { return Eigen::Vector3d(f.ReferenceLocation); },
          [](Filter& f, const py::object& v) { f.ReferenceLocation = vec3(v, "ReferenceLocation"); },
          "[lat deg, lon deg, alt m]")
      .def_property_readonly("ReferenceFrame", &Filter::ReferenceFrame)
      .def_property(
          "State", [](const Filter& f) { return Filter::StateVector(f.State()); },
          [](Filter& f, const Filter::StateVector& x) { f.setState(x); },
          "22-element state (a copy; assign the whole vector to change it)")
      .def_property(
          "StateCovariance", [](const Filter& f) { return Filter::StateMatrix(f.StateCovariance()); },
          [](Filter& f, const Filter::StateMatrix& P) { f.setStateCovariance(P); }, "22x22 (see the C++ header)");
  def_noise<&Filter::GyroscopeNoise>(c, "GyroscopeNoise", "(rad/s)^2, scalar or 3 values");
  def_noise<&Filter::AccelerometerNoise>(c, "AccelerometerNoise", "(m/s^2)^2");
  def_noise<&Filter::GyroscopeBiasNoise>(c, "GyroscopeBiasNoise", "(rad/s)^2");
  def_noise<&Filter::AccelerometerBiasNoise>(c, "AccelerometerBiasNoise", "(m/s^2)^2");
  def_noise<&Filter::GeomagneticVectorNoise>(c, "GeomagneticVectorNoise", "uT^2");
  def_noise<&Filter::MagnetometerBiasNoise>(c, "MagnetometerBiasNoise", "uT^2");
  c.def(
       "predict",
       [](Filter& f, const py::object& accel, const py::object& gyro) {
         f.predict(vec3(accel, "accel"), vec3(gyro, "gyro"));
       },
       py::arg("accel"), py::arg("gyro"), "one IMU sample: specific force (m/s^2, FRD body) and rate (rad/s)")
      .def(
          "fusegps",
          [](Filter& f, const py::object& lla, const py::object& posCov, const py::object& vel,
             const py::object& velCov) {
            const Eigen::Matrix3d Rp = cov_n(posCov, 3, "posCov");
            if (vel.is_none()) return f.fusegps(vec3(lla, "lla"), Rp);
            if (velCov.is_none()) throw std::invalid_argument("fusegps: velCov is required with vel");
            return f.fusegps(vec3(lla, "lla"), Rp, vec3(vel, "vel"), Eigen::Matrix3d(cov_n(velCov, 3, "velCov")));
          },
          py::arg("lla"), py::arg("posCov"), py::arg("vel") = py::none(), py::arg("velCov") = py::none())
      .def(
          "fusemag",
          [](Filter& f, const py::object& mag, const py::object& magCov) {
            return f.fusemag(vec3(mag, "mag"), Eigen::Matrix3d(cov_n(magCov, 3, "magCov")));
          },
          py::arg("mag"), py::arg("magCov"))
      .def(
          "correct",
          [](Filter& f, const std::vector<int>& idx, const py::object& z, const py::object& R) {
            const py::array_t<double, py::array::c_style | py::array::forcecast> za(z);
            const Eigen::Index n = static_cast<Eigen::Index>(idx.size());
            if (za.size() != n)
              throw std::invalid_argument("correct: z has " + std::to_string(za.size()) + " values for " +
                                          std::to_string(n) + " indices");
            Eigen::VectorXd zv(n);
            for (Eigen::Index i = 0; i < n; ++i) zv(i) = za.data()[i];
            return f.correct(idx, zv, cov_n(R, n, "R"));
          },
          py::arg("idx"), py::arg("z"), py::arg("R"), "direct measurement of the 1-based state elements idx")
      .def(
          "residualgps",
          [](const Filter& f, const py::object& lla, const py::object& posCov, const py::object& vel,
             const py::object& velCov) {
            const Eigen::Matrix3d Rp = cov_n(posCov, 3, "posCov");
            if (vel.is_none()) return f.residualgps(vec3(lla, "lla"), Rp);
            if (velCov.is_none()) throw std::invalid_argument("residualgps: velCov is required with vel");
            return f.residualgps(vec3(lla, "lla"), Rp, vec3(vel, "vel"), Eigen::Matrix3d(cov_n(velCov, 3, "velCov")));
          },
          py::arg("lla"), py::arg("posCov"), py::arg("vel") = py::none(), py::arg("velCov") = py::none())
      .def(
          "residualmag",
          [](const Filter& f, const py::object& mag, const py::object& magCov) {
            return f.residualmag(vec3(mag, "mag"), Eigen::Matrix3d(cov_n(magCov, 3, "magCov")));
          },
          py::arg("mag"), py::arg("magCov"))
      .def(
          "pose",
          [](const Filter& f) {
            const Filter::Pose p = f.pose();
            const Eigen::Vector4d q(p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z());
            return py::make_tuple(Eigen::Vector3d(p.position), q, Eigen::Vector3d(p.velocity));
          },
          "(position, orientation [qw qx qy qz], velocity)")
      .def_static(
          "stateinfo",
          [] {
            py::dict d;
            for (const auto& s : Filter::stateinfo()) {
              std::vector<int> idx;
              for (int i = s.first; i <= s.last; ++i) idx.push_back(i);
              d[py::str(s.name)] = py::array_t<int>(static_cast<py::ssize_t>(idx.size()), idx.data());
            }
            return d;
          },
          "{name: 1-based state indices} (MATLAB's stateinfo)")
      .def("reset", &Filter::reset, "State and StateCovariance to their defaults (properties kept)")
      .def("copy", [](const Filter& f) { return Filter(f); })
      .def("__copy__", [](const Filter& f) { return Filter(f); })
      .def("__deepcopy__", [](const Filter& f, py::dict) { return Filter(f); });
}

}  // namespace

PYBIND11_MODULE(_imunav, m) {
  m.doc() = "imunav: GNSS/INS fusion (C++ engine bindings)";
  m.attr("__version__") = imunav::version();

  static py::exception<imunav::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<imunav::OutputError> output_error(m, "OutputError", PyExc_OSError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const imunav::InputError& e) {
      py::object inst = py::handle(input_error.ptr())(e.what());
      inst.attr("file") = e.file();
      inst.attr("line") = e.line();
      inst.attr("field") = e.field();
      inst.attr("message") = e.message();
      PyErr_SetObject(input_error.ptr(), inst.ptr());
    } catch (const imunav::OutputError& e) {
      // One argument: OSError's errno / strerror stay None, str() is the C++ what().
      py::object inst = py::handle(output_error.ptr())(e.what());
      inst.attr("path") = e.path();
      PyErr_SetObject(output_error.ptr(), inst.ptr());
    }
  });

  bind_filter(m);

  m.def("read_dataset", [](const py::object& dir) {
        const std::string d = path_string(dir);
        imunav::Dataset ds;
        {
          py::gil_scoped_release nogil;
          ds = io::read_dataset(d);
        }
        return dataset_dict(ds);
      },
      py::arg("dir"),
      "Reads a dataset directory: {'imu': {'t','ax',...}, 'mag', 'gnss', 'truth': {column: array}, 'info', "
      "'warnings', 'dir'}; gnss 'fix' is int64 (-1: no value), other empty cells NaN.");
  m.def("read_recording", [](const py::object& path) {
        std::string source;
        return dataset_dict(recording_from_object(path, &source));
      },
      py::arg("path"),
      "A dataset directory or an IMUnav log decoded as `imunav fuse FILE` does, as read_dataset() returns it.");
  m.def("write_dataset", [](const py::dict& d, const py::object& dir, bool force) {
        const imunav::Dataset ds = dataset_from_dict(d);
        const std::string p = path_string(dir);
        py::gil_scoped_release nogil;
        write_dataset_dir(ds, p, force);
      },
      py::arg("dataset"), py::arg("dir"), py::arg("force") = false,
      "Writes a dataset dict into the directory `dir` (created if needed). A folder that already holds a "
      "dataset, a run or other files is refused with OutputError unless force=True (then its dataset files "
      "are replaced, other files kept), as `imunav simulate --force`.");
  m.def("decode", &decode, py::arg("path"), py::arg("type") = "auto", py::arg("imu") = "adis",
        py::arg("sensor_to_body_rpy") = py::none(), py::arg("allow_no_checksum") = false, py::arg("uere") = 2.5,
        "Decodes a device log as `imunav decode`: IMUnav .BIN / logger CSV -> {'records': {logger CSV column: array},\n"
        "'report', 'conversion', 'dataset'}; PX4 ULog, ROS 2 bag or a Sensor Logger export folder -> {'report', 'conversion',\n"
        "'dataset', 'warnings'}; UBX / NMEA ->\n"
        "{'gnss': {gnss.csv column: array}, 'report', ...}. type: 'auto', 'bin', 'csv', 'ulog', 'ros2', 'ubx', 'nmea'; imu: 'adis' or 'mpu'; sensor_to_body_rpy: [r, p, y] deg.");
  m.def("read_trajectory", [](const py::object& path) {
        const std::string p = path_string(path);
        std::vector<imunav::TrajectoryRow> rows;
        {
          py::gil_scoped_release nogil;
          rows = io::read_trajectory(p);
        }
        bool extra = false;
        for (const auto& r : rows) extra = extra || r.b_g.allFinite();
        return trajectory_dict(rows, extra);
      },
      py::arg("path"));
  m.def("write_trajectory", [](const py::dict& traj, const py::object& path) {
        bool extra = false;
        const std::vector<imunav::TrajectoryRow> rows = trajectory_rows(traj, &extra);
        const std::string p = path_string(path);
        py::gil_scoped_release nogil;
        io::TrajectoryWriter w(p, extra);
        for (const auto& r : rows) w.write(r);
        w.close();
      },
      py::arg("trajectory"), py::arg("path"));
  m.def("trajectory_columns", [](bool extra) {
        std::vector<std::string> c = io::trajectory_columns();
        if (extra) c.insert(c.end(), io::trajectory_extra_columns().begin(), io::trajectory_extra_columns().end());
        return c;
      },
      py::arg("extra_columns") = false);
  m.def("fuse", &fuse, py::arg("input"), py::arg("config") = py::none(), py::arg("smooth") = py::none(),
        py::arg("output_rate") = py::none(), py::arg("mag") = true, py::arg("gnss_velocity") = true,
        py::arg("calibration") = py::none(),
        "Fuses a dataset directory, IMUnav log (.BIN / logger CSV) or dataset dict as `imunav fuse`: returns\n"
        "(trajectory, summary): {column of trajectory.csv: float64 array}, summary.json as a dict.\n"
        "config: None (defaults), a dict or a JSON file; smooth / output_rate / mag / gnss_velocity override it;\n"
        "calibration: a file from `imunav calibrate`.");
  m.def("evaluate", [](const py::dict& traj, const py::object& truth, bool at_antenna) {
        bool extra = false;
        const std::vector<imunav::TrajectoryRow> rows = trajectory_rows(traj, &extra);
        imunav::Dataset ref;
        if (py::isinstance<py::dict>(truth)) {
          ref = dataset_from_dict(truth.cast<py::dict>());
        } else {
          const std::string p = path_string(truth);
          py::gil_scoped_release nogil;
          ref = io::read_dataset(p);
        }
        const Eigen::Vector3d point_b = at_antenna ? ref.info.gnss_lever_arm_b : Eigen::Vector3d::Zero();
        return from_json(analysis::error_stats_to_json(analysis::evaluate(rows, ref.truth, nullptr, nullptr, point_b)));
      },
      py::arg("trajectory"), py::arg("truth"), py::arg("at_antenna") = false,
      "Errors of a trajectory dict against a dataset's truth (a directory or a dataset dict), as `imunav evaluate`;\n"
      "at_antenna: the trajectory's positions moved from the IMU to the GNSS antenna (gnss_lever_arm_m) first.");
  m.def("simulate", &simulate, py::arg("scenario"), py::arg("seed") = py::none(), py::arg("out") = py::none(),
        py::arg("sensors") = std::vector<std::string>{}, py::arg("force") = false,
        "Simulates a scenario file (configs/scenarios) as `imunav simulate`: a dataset dict with truth and a "
        "'simulation' report; seed None: the scenario's; out: also write the dataset directory (refused with "
        "OutputError when it already holds files, unless force=True).");
  m.def("tune", &tune, py::arg("inputs"), py::arg("config") = py::none(), py::arg("params") = std::vector<std::string>{},
        py::arg("truth_free") = false, py::arg("max_iterations") = 30, py::arg("threads") = 0,
        py::arg("prior_decades") = 2.0, py::arg("out") = py::none(), py::arg("objective") = "forward",
        py::arg("force") = false,
        "Tunes the noises over recordings as `imunav tune` (objective: forward or smoothed); returns the tuned configuration with its "
        "'tuning_report' (and writes it to out when given; an existing file is refused with OutputError unless force=True).");
  m.def("default_config", [] { return from_json(io::config_to_json(io::default_config())); });
  m.def("load_config", [](const py::object& c) { return from_json(io::config_to_json(config_from_object(c))); },
        py::arg("config"));
  m.def("find_inputs", [](const py::object& roots_obj) {
        std::vector<std::string> roots;
        for (const py::handle h : path_list(roots_obj)) roots.push_back(path_string(py::reinterpret_borrow<py::object>(h)));
        py::list out;
        for (const auto& in : engine::find_batch_inputs(roots)) out.append(in.path);
        return out;
      },
      py::arg("roots"));
}
