#include <imunav/io/dataset_writer.hpp>

#include <imunav/base/error.hpp>
#include <nlohmann/json.hpp>

#include <Eigen/LU>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <system_error>

namespace imunav::io {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void bad(const char* file, std::size_t row, const char* column, const std::string& why) {
  throw std::invalid_argument(std::string("write_dataset: ") + file + " row " + std::to_string(row + 1) + ": column '" +
                              column + "': " + why);
}

// Appends v (shortest round trip) or nothing for NaN; `required` values must be finite.
void put(std::string& out, double v, const char* file, std::size_t row, const char* column, bool required) {
  if (std::isnan(v) && !required) return;
  if (!std::isfinite(v)) bad(file, row, column, required ? "a required value must be finite" : "infinite value");
  char b[32];
  out.append(b, std::to_chars(b, b + sizeof b, v).ptr);
}

// The group's cells of one row: all given or all empty.
bool group_given(const double* v, int n, const char* file, std::size_t row, const char* column) {
  int given = 0;
  for (int k = 0; k < n; ++k) given += std::isnan(v[k]) ? 0 : 1;
  if (given != 0 && given != n) bad(file, row, column, "the group must be all given or all empty");
  return given == n;
}

struct Writer {
  std::string out;
  const char* file;
  std::size_t row = 0;
  bool first = true;
  void cell(double v, const char* column, bool required) {
    if (!first) out += ',';
    first = false;
    put(out, v, file, row, column, required);
  }
  void end_row() {
    out += '\n';
    first = true;
    ++row;
  }
};

}  // namespace

std::string imu_csv_text(const std::vector<ImuSample>& imu) {
  Writer w{"t,ax,ay,az,gx,gy,gz\n", "imu.csv"};
  w.out.reserve(imu.size() * 140 + 32);
  static const char* kCols[] = {"ax", "ay", "az", "gx", "gy", "gz"};
  for (const ImuSample& s : imu) {
    w.cell(s.t, "t", true);
    for (int k = 0; k < 3; ++k) w.cell(s.f_s[k], kCols[k], true);
    for (int k = 0; k < 3; ++k) w.cell(s.w_s[k], kCols[3 + k], true);
    w.end_row();
  }
  return w.out;
}

std::string mag_csv_text(const std::vector<MagSample>& mag) {
  Writer w{"t,mx,my,mz\n", "mag.csv"};
  static const char* kCols[] = {"mx", "my", "mz"};
  for (const MagSample& s : mag) {
    w.cell(s.t, "t", true);
    for (int k = 0; k < 3; ++k) w.cell(s.m_s[k], kCols[k], true);
    w.end_row();
  }
  return w.out;
}

std::string gnss_csv_text(const std::vector<GnssSample>& gnss) {
  bool h = false, v = false, vel = false, s = false, fix = false;
  for (std::size_t i = 0; i < gnss.size(); ++i) {
    const GnssSample& g = gnss[i];
    h = h || !std::isnan(g.h_acc_m);
    v = v || !std::isnan(g.v_acc_m);
    // vd may be empty (horizontal velocity only); vn,ve go together, and vd needs them.
    const bool horizontal = group_given(g.v_ned.data(), 2, "gnss.csv", i, "vn");
    if (!horizontal && !std::isnan(g.v_ned.z())) bad("gnss.csv", i, "vd", "vd has a value while vn,ve are empty");
    vel = horizontal || vel;
    s = s || !std::isnan(g.s_acc_m_s);
    fix = fix || g.fix >= 0;
  }
  Writer w{"t,lat,lon,alt", "gnss.csv"};
  w.out += std::string(h ? ",h_acc" : "") + (v ? ",v_acc" : "") + (vel ? ",vn,ve,vd" : "") + (s ? ",s_acc" : "") +
           (fix ? ",fix" : "") + "\n";
  for (const GnssSample& g : gnss) {
    w.cell(g.t, "t", true);
    w.cell(g.lat_deg, "lat", true);
    w.cell(g.lon_deg, "lon", true);
    w.cell(g.alt_m, "alt", true);
    if (h) w.cell(g.h_acc_m, "h_acc", false);
    if (v) w.cell(g.v_acc_m, "v_acc", false);
    if (vel)
      for (int k = 0; k < 3; ++k) w.cell(g.v_ned[k], k == 0 ? "vn" : k == 1 ? "ve" : "vd", false);
    if (s) w.cell(g.s_acc_m_s, "s_acc", false);
    if (fix) {
      if (g.fix > 6) bad("gnss.csv", w.row, "fix", "fix must be -1 (no value) or 0..6, got " + std::to_string(g.fix));
      w.cell(g.fix >= 0 ? static_cast<double>(g.fix) : NAN, "fix", false);
    }
    w.end_row();
  }
  return w.out;
}

std::string truth_csv_text(const std::vector<TruthSample>& truth) {
  bool vel = false, q = false;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    vel = group_given(truth[i].v_ned.data(), 3, "truth.csv", i, "vn") || vel;
    q = group_given(truth[i].q_nb.data(), 4, "truth.csv", i, "qw") || q;
  }
  Writer w{std::string("t,lat,lon,alt") + (vel ? ",vn,ve,vd" : "") + (q ? ",qw,qx,qy,qz" : "") + "\n", "truth.csv"};
  static const char* kV[] = {"vn", "ve", "vd"};
  static const char* kQ[] = {"qw", "qx", "qy", "qz"};
  for (const TruthSample& s : truth) {
    w.cell(s.t, "t", true);
    w.cell(s.lat_deg, "lat", true);
    w.cell(s.lon_deg, "lon", true);
    w.cell(s.alt_m, "alt", true);
    if (vel)
      for (int k = 0; k < 3; ++k) w.cell(s.v_ned[k], kV[k], false);
    if (q)
      for (int k = 0; k < 4; ++k) w.cell(s.q_nb[k], kQ[k], false);
    w.end_row();
  }
  return w.out;
}

std::string dataset_json_text(const DatasetInfo& info) {
  const Eigen::Matrix3d& R = info.R_body_sensor;
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!R.allFinite() || ortho > 1e-6 || std::abs(R.determinant() - 1.0) > 1e-6)
    throw std::invalid_argument("write_dataset: dataset.json: sensor_to_body is not a rotation matrix");
  if (!info.gnss_lever_arm_b.allFinite())
    throw std::invalid_argument("write_dataset: dataset.json: gnss_lever_arm_m is not finite");
  nlohmann::ordered_json j;
  if (!info.name.empty()) j["name"] = info.name;
  if (!info.description.empty()) j["description"] = info.description;
  if (!info.start_utc.empty()) j["start_utc"] = info.start_utc;
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) m.push_back({R(r, 0), R(r, 1), R(r, 2)});
  j["sensor_to_body"] = {{"matrix", m}};
  j["gnss_lever_arm_m"] = {info.gnss_lever_arm_b[0], info.gnss_lever_arm_b[1], info.gnss_lever_arm_b[2]};
  if (!info.time_origin.empty()) j["time_origin"] = info.time_origin;
  if (!info.truth_source.empty()) j["truth_source"] = info.truth_source;
  if (!info.truth_independent) j["truth_independent"] = false;
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void write_gnss_csv(const std::vector<GnssSample>& gnss, const std::string& path) {
  write_file_atomic(path, gnss_csv_text(gnss));
}

void write_dataset(const Dataset& ds, const std::string& dir) {
  // Build every text first, so that bad data leaves the directory untouched.
  const std::string imu = imu_csv_text(ds.imu);
  const std::string mag = ds.mag.empty() ? "" : mag_csv_text(ds.mag);
  const std::string gnss = ds.gnss.empty() ? "" : gnss_csv_text(ds.gnss);
  const std::string truth = ds.truth.empty() ? "" : truth_csv_text(ds.truth);
  const std::string json = dataset_json_text(ds.info);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(dir, "cannot create directory: " + ec.message());
  const fs::path d(dir);
  write_file_atomic((d / "imu.csv").string(), imu);
  const std::pair<const char*, const std::string*> optional[] = {{"mag.csv", &mag}, {"gnss.csv", &gnss}, {"truth.csv", &truth}};
  for (const auto& [name, text] : optional) {
    if (!text->empty()) write_file_atomic((d / name).string(), *text);
    else fs::remove(d / name, ec);
  }
  write_file_atomic((d / "dataset.json").string(), json);
}

}  // namespace imunav::io
