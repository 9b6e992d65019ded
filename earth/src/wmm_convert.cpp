// WMM.COF -> GeographicLib magnetic model (.wmm metadata + .wmm.cof coefficients).
//
// Input: the WMM coefficient file distributed by NOAA NCEI and the British Geological Survey
// (The US/UK World Magnetic Model for 2025-2030, technical report, 2024): Gauss coefficients g, h (nT) at the
// epoch and their secular variation (nT/yr), Schmidt semi-normalised, degree n = 1..12.
//
// Output: the format documented at
// https://geographiclib.sourceforge.io/C++/doc/magnetic.html#magneticformat and read by
// GeographicLib::MagneticModel (src/MagneticModel.cpp, SphericalEngine::coeff::readcoeffs):
//   NAME.wmm      text: a "WMMF-2" signature line, then "Key value" lines.
//   NAME.wmm.cof  binary, little-endian: the 8-byte ID, then for each of NumModels + 1 = 2
//                 harmonic sums (the main field at Epoch, then its rate of change):
//                 int32 N, int32 M, the cosine coefficients C (Csize(N,M) doubles), the sine
//                 coefficients S (Csize(N,M) - (N+1) doubles; the m = 0 terms are omitted).
//                 Both are in column-major order: m = 0..M, and within m, n = m..N; C
//                 includes the (zero) degree-0 term.
// GeographicLib evaluates B = -grad(a * sum_n (a/r)^(n+1) sum_m (C cos(m lon) + S sin(m lon))
// P_nm(sin lat')) with Schmidt P_nm without the Condon-Shortley phase, which is the WMM
// potential, so C = g and S = h are stored unchanged, with no sign flips or rescaling
// (checked against the WMM2025 test values in tests/earth/magnetic.cpp). With NumModels = 1
// and a linear model, the second sum is the secular variation per year.
// The optional ConversionDate key is left out so that the output depends only on the input.
#include "imunav/earth/wmm_convert.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace imunav::earth {
namespace {

// WMM validity (technical report): 5 years from the epoch, from 1 km below to 850 km above
// the WGS84 ellipsoid. Reference radius of the spherical harmonic expansion: 6371.2 km.
constexpr double kValidityYears = 5.0;
constexpr double kMinHeight_m = -1000.0;
constexpr double kMaxHeight_m = 850000.0;
constexpr double kRadius_m = 6371200.0;
constexpr std::size_t kIdLength = 8;

struct Coefficient {
  double g, h, g_dot, h_dot;
};

struct CofModel {
  double epoch = 0;
  std::string model_name;    // e.g. "WMM-2025"
  std::string release_date;  // ISO YYYY-MM-DD
  int degree = 0;
  std::map<std::pair<int, int>, Coefficient> coefficients;  // keyed by (n, m)
};

[[noreturn]] void fail(const std::string& path, int line, const std::string& why) {
  throw std::runtime_error("convert_wmm_cof: " + path +
                           (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + why);
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string tok; in >> tok;) out.push_back(tok);
  return out;
}

template <typename T>
bool parse_number(const std::string& s, T& value) {
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// "MM/DD/YYYY" -> "YYYY-MM-DD".
std::string iso_date(const std::string& path, const std::string& mdy) {
  int month = 0, day = 0, year = 0;
  if (mdy.size() != 10 || mdy[2] != '/' || mdy[5] != '/' ||
      !parse_number(mdy.substr(0, 2), month) || !parse_number(mdy.substr(3, 2), day) ||
      !parse_number(mdy.substr(6, 4), year) || month < 1 || month > 12 || day < 1 || day > 31)
    fail(path, 1, "release date \"" + mdy + "\" is not MM/DD/YYYY");
  return mdy.substr(6, 4) + "-" + mdy.substr(0, 2) + "-" + mdy.substr(3, 2);
}

CofModel read_cof(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open the WMM coefficient file");
  CofModel model;
  std::string line;
  int line_no = 0;
  if (!std::getline(in, line)) fail(path, 1, "empty file");
  ++line_no;
  const auto header = split(line);
  if (header.size() != 3 || !parse_number(header[0], model.epoch) || !(model.epoch > 0))
    fail(path, line_no, "expected the header \"epoch model-name MM/DD/YYYY\"");
  model.model_name = header[1];
  model.release_date = iso_date(path, header[2]);

  bool terminated = false;
  while (std::getline(in, line)) {
    ++line_no;
    const auto tok = split(line);
    if (tok.empty()) continue;
    if (tok[0].compare(0, 4, "9999") == 0) {
      terminated = true;
      break;
    }
    int n = 0, m = 0;
    Coefficient c{};
    if (tok.size() != 6 || !parse_number(tok[0], n) || !parse_number(tok[1], m) ||
        !parse_number(tok[2], c.g) || !parse_number(tok[3], c.h) ||
        !parse_number(tok[4], c.g_dot) || !parse_number(tok[5], c.h_dot))
      fail(path, line_no, "expected \"n m g h g_dot h_dot\"");
    if (n < 1 || m < 0 || m > n)
      fail(path, line_no, "invalid degree/order " + std::to_string(n) + " " + std::to_string(m));
    if (m == 0 && (c.h != 0 || c.h_dot != 0))
      fail(path, line_no, "nonzero h for order 0");
    if (!model.coefficients.emplace(std::make_pair(n, m), c).second)
      fail(path, line_no, "duplicate degree/order " + std::to_string(n) + " " + std::to_string(m));
    model.degree = std::max(model.degree, n);
  }
  if (!terminated) fail(path, line_no, "missing the terminating line of 9s");
  const std::size_t expected = static_cast<std::size_t>(model.degree) * (model.degree + 3) / 2;
  if (model.degree == 0 || model.coefficients.size() != expected)
    fail(path, 0, "incomplete coefficient set: " + std::to_string(model.coefficients.size()) +
                      " rows for degree " + std::to_string(model.degree) + ", expected " +
                      std::to_string(expected));
  return model;
}

// Shortest decimal text that reads back as the same double (locale independent).
std::string number_text(double v) {
  std::array<char, 32> buf{};
  auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

void put_le(std::string& out, std::uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

void put_int32(std::string& out, std::int32_t v) {
  put_le(out, static_cast<std::uint32_t>(v), 4);
}

void put_double(std::string& out, double v) {
  static_assert(sizeof(double) == 8, "IEEE double expected");
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_le(out, bits, 8);
}

// One harmonic sum: N, M, then C and S in GeographicLib's column-major layout.
void put_harmonic(std::string& out, const CofModel& model, bool rate) {
  const int N = model.degree;
  put_int32(out, N);
  put_int32(out, N);
  for (int m = 0; m <= N; ++m)  // cosine terms, including the zero n = 0 term
    for (int n = m; n <= N; ++n) {
      if (n == 0) {
        put_double(out, 0.0);
        continue;
      }
      const auto& c = model.coefficients.at({n, m});
      put_double(out, rate ? c.g_dot : c.g);
    }
  for (int m = 1; m <= N; ++m)  // sine terms, m >= 1 only
    for (int n = m; n <= N; ++n) {
      const auto& c = model.coefficients.at({n, m});
      put_double(out, rate ? c.h_dot : c.h);
    }
}

std::string model_id(const std::string& name) {
  std::string id;
  for (char c : name) id.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  if (id.empty() || id.size() > kIdLength)
    throw std::runtime_error("convert_wmm_cof: model name \"" + name + "\" must have 1 to " +
                             std::to_string(kIdLength) + " characters (it forms the 8-byte ID)");
  id.resize(kIdLength, 'A');
  return id;
}

void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("convert_wmm_cof: cannot write " + path.string());
}

}  // namespace

void convert_wmm_cof(const std::string& cof_path, const std::string& out_dir,
                     const std::string& name) {
  const CofModel model = read_cof(cof_path);
  const std::string id = model_id(name);
  const std::string source = std::filesystem::path(cof_path).filename().string();

  std::ostringstream meta;
  meta << "WMMF-2\n"
       << "# GeographicLib magnetic model, see\n"
       << "# https://geographiclib.sourceforge.io/C++/doc/magnetic.html#magneticformat\n"
       << "# Generated by imunav_wmm_convert (earth/tools/wmm_cof_to_geographiclib.cpp)\n"
       << "# from " << source << " (" << model.model_name << ", released "
       << model.release_date << "); regenerate rather than edit.\n"
       << "Name            " << name << "\n"
       << "Description     World Magnetic Model " << model.model_name << "\n"
       << "URL             https://www.ncei.noaa.gov/products/world-magnetic-model\n"
       << "Publisher       National Oceanic and Atmospheric Administration\n"
       << "ReleaseDate     " << model.release_date << "\n"
       << "DataVersion     1\n"
       << "Radius          " << number_text(kRadius_m) << "\n"
       << "NumModels       1\n"
       << "NumConstants    0\n"
       << "Epoch           " << number_text(model.epoch) << "\n"
       << "DeltaEpoch      " << number_text(kValidityYears) << "\n"
       << "MinTime         " << number_text(model.epoch) << "\n"
       << "MaxTime         " << number_text(model.epoch + kValidityYears) << "\n"
       << "MinHeight       " << number_text(kMinHeight_m) << "\n"
       << "MaxHeight       " << number_text(kMaxHeight_m) << "\n"
       << "Normalization   schmidt\n"
       << "ByteOrder       little\n"
       << "Type            linear\n"
       << "ID              " << id << "\n";

  std::string coefficients = id;
  put_harmonic(coefficients, model, false);
  put_harmonic(coefficients, model, true);

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("convert_wmm_cof: cannot create " + out_dir + ": " + ec.message());
  const std::filesystem::path base = std::filesystem::path(out_dir) / (name + ".wmm");
  write_file(base, meta.str());
  write_file(base.string() + ".cof", coefficients);
}

}  // namespace imunav::earth
