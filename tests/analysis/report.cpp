// imunav report (io/report.hpp, apps/cmd_report.cpp): the page for the bundled real walk
// (examples/rtk-walk, fused forward at 10 Hz with --report) is self-contained, loads in headless
// Chromium without console errors, and shows its plots (the rendered DOM has one <svg> per plot
// with path data; the screenshot is far from blank). Skipped only when chromium is not installed.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <algorithm>

#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/analysis/gnss_gaps.hpp"
#include "imunav/base/version.hpp"
#include "imunav/engine/gnss_outages.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/run_csv.hpp"
#include "imunav/earth/earth.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/analysis/report.hpp"
#include "imunav/analysis/svg_plot.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "support/logs_and_cli.hpp"

namespace {

using namespace imunav;
namespace fs = std::filesystem;

const fs::path& work_dir() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("imunav_test_report_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

// The work directory goes when the tests are done.
struct RemoveWorkDir : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("imunav_test_report_" + std::to_string(::getpid())), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveWorkDir = ::testing::AddGlobalTestEnvironment(new RemoveWorkDir);

// Fuses the walk once with the CLI (--report); the run directory.
const fs::path& walk_run() {
  static const fs::path out = [] {
    const fs::path o = work_dir() / "rtk-walk";
    const int rc = test::run_cli("fuse \"" + std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk\" --out \"" +
                                     o.string() + "\" --no-smooth --output-rate 10 --report -q",
                                 work_dir() / "fuse.log");
    EXPECT_EQ(rc, 0) << imunav::read_file((work_dir() / "fuse.log").string());
    return o;
  }();
  return out;
}

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(p)) return p;
  return "";
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// Width and height from a PNG's IHDR; false if it is not a PNG.
bool png_size(const std::string& png, unsigned& w, unsigned& h) {
  if (png.size() < 24 || png.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || png.compare(12, 4, "IHDR") != 0) return false;
  auto be32 = [&](std::size_t o) {
    return (unsigned(static_cast<unsigned char>(png[o])) << 24) | (unsigned(static_cast<unsigned char>(png[o + 1])) << 16) |
           (unsigned(static_cast<unsigned char>(png[o + 2])) << 8) | unsigned(static_cast<unsigned char>(png[o + 3]));
  };
  w = be32(16);
  h = be32(20);
  return true;
}

TEST(Report, PageIsSelfContainedAndSmall) {
  const fs::path html = walk_run() / "report.html";
  ASSERT_TRUE(fs::exists(html));
  const std::string page = imunav::read_file(html.string());
  EXPECT_LT(page.size(), 3u * 1024 * 1024);
  EXPECT_EQ(count(page, "<script"), 0u);
  EXPECT_EQ(count(page, "<link"), 0u);
  EXPECT_EQ(count(page, "<img"), 0u);
  EXPECT_EQ(count(page, "url("), 0u);
  // The only URL is the SVG namespace.
  EXPECT_EQ(count(page, "http"), count(page, "xmlns=\"http://www.w3.org/2000/svg\""));
  // Sections that need the dataset are there (rtk-walk has gnss.csv and truth.csv).
  EXPECT_NE(page.find("GNSS fixes"), std::string::npos);
  EXPECT_NE(page.find("reference epochs: horizontal RMS"), std::string::npos);
  // Its truth is the receiver's RTK solution, 5 cm from the IMU: the figures at the antenna too.
  EXPECT_NE(page.find("at the GNSS antenna (the trajectory is the IMU's, the lever arm 0.050 m"), std::string::npos);
  EXPECT_NE(page.find("gnss_position: NIS of"), std::string::npos);
  // The platform decision: the walk is a walker (its aid, the steps waiting for an outage).
  EXPECT_NE(page.find("<p>Platform: motion aid <b>walking</b> (detected): walking: a "), std::string::npos);
  // The receiver latency decision, as summary.json has it (on the walk it hangs on one gated update).
  EXPECT_NE(page.find("<p>GNSS receiver latency: estimated "), std::string::npos);
  const nlohmann::json est =
      nlohmann::json::parse(imunav::read_file((walk_run() / "summary.json").string()))["gnss_time_offset_estimate"];
  if (est["status"] == "applied")
    EXPECT_NE(page.find("<b>applied</b>"), std::string::npos);
  else
    EXPECT_NE(page.find("not applied: " + est["reason"].get<std::string>()), std::string::npos);
  EXPECT_EQ(page.find("class=\"note\""), std::string::npos) << "nothing should be missing for this run";
}

TEST(Report, MissingDatasetIsANoteNotAnError) {
  const fs::path run = work_dir() / "no-dataset";
  fs::remove_all(run);
  fs::create_directories(run);
  for (const char* f : {"trajectory.csv", "innovations.csv", "trajectory.geojson"}) fs::copy_file(walk_run() / f, run / f);
  nlohmann::json j = nlohmann::json::parse(imunav::read_file((walk_run() / "summary.json").string()));
  j["dataset"] = (work_dir() / "gone").string();
  std::ofstream(run / "summary.json") << j.dump();
  const analysis::Report r = analysis::build_report(run.string());
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("was not found"), std::string::npos) << r.notes[0];
  EXPECT_EQ(r.html.find("reference epochs"), std::string::npos);
  const analysis::Report full = analysis::build_report(walk_run().string());
  EXPECT_LT(r.plots, full.plots);  // no error plots
  // Horizontal, track, 9 states, 4 bias / field plots, 4 NIS (GNSS position and velocity, the ZUPT
  // and ZARU of the detected walker's aid).
  EXPECT_EQ(r.plots, 1u + 1u + 9u + 4u + 4u);
  // The track plot has the fixes and the reference from trajectory.geojson.
  ASSERT_GE(r.notes.size(), 2u);
  EXPECT_NE(r.notes[1].find("trajectory.geojson"), std::string::npos) << r.notes[1];
  EXPECT_NE(r.html.find(">GNSS fixes</text>"), std::string::npos);
  EXPECT_NE(r.html.find(">reference</text>"), std::string::npos);
  // A device log as the input: also a note.
  std::ofstream(work_dir() / "log.bin") << "x";
  j["dataset"] = (work_dir() / "log.bin").string();
  std::ofstream(run / "summary.json") << j.dump();
  const analysis::Report log = analysis::build_report(run.string());
  ASSERT_FALSE(log.notes.empty());
  EXPECT_NE(log.notes[0].find("device log"), std::string::npos) << log.notes[0];
}

TEST(SvgPlot, MinMaxDecimationKeepsSpikesAndInputPoints) {
  std::vector<double> x, y;
  for (int i = 0; i < 100000; ++i) {
    x.push_back(i * 0.01);
    y.push_back(std::sin(i * 1e-3));
  }
  y[54321] = 50;   // spikes
  y[77777] = -40;
  std::vector<double> xd, yd;
  analysis::decimate_min_max(x, y, 500, xd, yd);
  ASSERT_EQ(xd.size(), yd.size());
  EXPECT_LE(xd.size(), 1000u);
  EXPECT_GE(xd.size(), 900u);
  EXPECT_EQ(*std::max_element(yd.begin(), yd.end()), 50.0);
  EXPECT_EQ(*std::min_element(yd.begin(), yd.end()), -40.0);
  for (std::size_t i = 0; i < xd.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::lround(xd[i] / 0.01));
    EXPECT_EQ(yd[i], y[k]) << i;  // every kept point is an input point
    if (i > 0) {
      EXPECT_GE(xd[i], xd[i - 1]);
    }
  }
  // A short series is kept as it is; a NaN break survives decimation.
  std::vector<double> xs(10), ys(10, 1.0);
  for (int i = 0; i < 10; ++i) xs[i] = i;
  analysis::decimate_min_max(xs, ys, 500, xd, yd);
  EXPECT_EQ(xd, xs);
  y[30000] = NAN;
  analysis::decimate_min_max(x, y, 500, xd, yd);
  EXPECT_TRUE(std::any_of(yd.begin(), yd.end(), [](double v) { return std::isnan(v); }));
}

TEST(SvgPlot, TrackIsDrawnAsGivenNotDecimatedAlongX) {
  analysis::Plot p;
  p.x_is_time = false;
  p.equal_aspect = true;
  analysis::PlotSeries circle{"c", "#000", {}, {}, analysis::PlotSeries::Style::Line};
  for (int i = 0; i <= 3000; ++i) {  // x goes back and forth: min/max decimation along x would wreck it
    circle.x.push_back(100 * std::cos(i * 2 * M_PI / 3000));
    circle.y.push_back(100 * std::sin(i * 2 * M_PI / 3000));
  }
  p.series.push_back(circle);
  const std::string svg = analysis::render_svg(p);
  EXPECT_EQ(count(svg, "L"), 3000u);  // one segment per point after the first
  // Equal aspect: the circle's bounding box in pixels is square.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  const std::regex pt("[ML](-?[0-9.]+),(-?[0-9.]+)");
  const std::size_t at = svg.find("<path d=\"");
  const std::string d = svg.substr(at, svg.find('"', at + 9) - at);
  for (auto it = std::sregex_iterator(d.begin(), d.end(), pt); it != std::sregex_iterator(); ++it) {
    const double px = std::stod((*it)[1]), py = std::stod((*it)[2]);
    xmin = std::min(xmin, px), xmax = std::max(xmax, px), ymin = std::min(ymin, py), ymax = std::max(ymax, py);
  }
  EXPECT_NEAR(xmax - xmin, ymax - ymin, 0.3);
}

// Log-log axes with a fixed range (the Allan plot): a tick per decade, what lies outside the range
// does not widen it, circle markers, and the standalone document with its own style rules.
TEST(SvgPlot, LogAxesFixedRangeAndStandaloneDocument) {
  analysis::Plot p;
  p.log_x = p.log_y = true;
  p.x_is_time = false;
  p.x_min = 1e-2;
  p.x_max = 1e2;
  p.y_min = 1e-5;
  p.y_max = 1e-3;
  p.note = "circle: <minimum>";
  p.series.push_back({"curve", "#000", {0.02, 0.2, 2, 20}, {5e-4, 1e-4, 3e-5, 2e-5}, analysis::PlotSeries::Style::Line});
  p.series.push_back({"", "#000", {0.0, 0.01, 1e3}, {1e-4, 1e-2, 1e-6}, analysis::PlotSeries::Style::Dashed});
  p.series.push_back({"", "#000", {2}, {3e-5}, analysis::PlotSeries::Style::Circles});
  const std::string svg = analysis::render_svg(p);
  for (const char* tick : {">0.01<", ">0.1<", ">1<", ">10<", ">100<", ">1e-05<", ">0.0001<", ">0.001<"})
    EXPECT_NE(svg.find(tick), std::string::npos) << tick;
  EXPECT_EQ(svg.find(">1000<"), std::string::npos);  // the dashed line's far end is clipped, not in range
  EXPECT_EQ(svg.find(">0.01<", svg.find(">0.01<") + 1), std::string::npos);  // one tick per decade
  EXPECT_NE(svg.find("a4,4 0 1,0 8,0"), std::string::npos);
  EXPECT_NE(svg.find("circle: &lt;minimum&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("<style>"), std::string::npos);  // the page carries kPlotCss
  const std::string doc = analysis::render_svg_document(p);
  EXPECT_EQ(doc.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0), 0u);
  EXPECT_NE(doc.find(std::string("<style>\n") + analysis::kPlotCss + "</style>"), std::string::npos);
  // The same plot otherwise.
  EXPECT_NE(doc.find(svg.substr(svg.find("<text"))), std::string::npos);
}

// evaluate()'s per-epoch errors: the north-east-down vector in the frame about the first
// reference epoch and the yaw error across the -180 / 180 wrap.
TEST(Evaluate, PerEpochErrorVectorAndWrappedYaw) {
  const earth::LocalFrame frame({48.0, 11.0, 500.0});
  const Eigen::Vector3d dp_n(1.0, -2.0, 0.5);
  auto q_yaw = [](double deg) {
    const double h = 0.5 * deg * M_PI / 180;
    return Eigen::Vector4d(std::cos(h), 0, 0, std::sin(h));
  };
  std::vector<TrajectoryRow> rows;
  std::vector<TruthSample> truth;
  for (int i = 0; i <= 10; ++i) {
    // The reference moves along p_n(t) = (3 t, t, 0); the estimate is offset by dp_n.
    const earth::Geodetic g = frame.to_geodetic(Eigen::Vector3d(3.0 * i, 1.0 * i, 0.0) + dp_n);
    const earth::Geodetic r = frame.to_geodetic(Eigen::Vector3d(3.0 * (i + 0.5), 1.0 * (i + 0.5), 0.0));
    TrajectoryRow row;
    row.t = i;
    row.lat = g.lat_deg, row.lon = g.lon_deg, row.alt = g.alt_m;
    row.q_nb = q_yaw(-179.0);
    rows.push_back(row);
    TruthSample q;
    q.t = i + 0.5;
    q.lat_deg = r.lat_deg, q.lon_deg = r.lon_deg, q.alt_m = r.alt_m;
    q.q_nb = q_yaw(179.0);
    truth.push_back(q);
  }
  std::vector<analysis::EpochError> epochs;
  const analysis::ErrorStats st = analysis::evaluate(rows, truth, &epochs);
  ASSERT_EQ(st.epochs, 10u);  // the last reference epoch is after the trajectory
  ASSERT_EQ(epochs.size(), 10u);
  for (const analysis::EpochError& e : epochs) {
    EXPECT_NEAR((e.dp_n - dp_n).norm(), 0.0, 1e-3) << e.t;  // the interpolated estimate, offset by dp_n
    EXPECT_NEAR(e.horizontal_m, std::hypot(1.0, 2.0), 1e-3);
    EXPECT_NEAR(e.vertical_m, 0.5, 1e-3);
    EXPECT_NEAR(e.yaw_deg, 2.0, 1e-9);  // -179 - 179 = -358 = +2
  }
  truth.front().q_nb.setConstant(NAN);
  epochs.clear();
  analysis::evaluate(rows, truth, &epochs);
  EXPECT_TRUE(std::isnan(epochs.front().yaw_deg));  // no reference attitude: no yaw error
}

// A reference at the GNSS antenna (an RTK receiver's own solution): the trajectory of the IMU
// differs from it by R_nb l_b, turning with the heading; compared at the antenna (point_b = l_b)
// the error is what the estimate has beyond that, here nothing.
TEST(Evaluate, ComparesAtTheReferencesPointOnThePlatform) {
  const earth::LocalFrame frame({40.0, -105.0, 1600.0});
  const Eigen::Vector3d l_b(0.3, -0.5, -1.2);  // FRD: forward, left, up from the IMU
  std::vector<TrajectoryRow> rows;
  std::vector<TruthSample> truth;
  for (int i = 0; i <= 40; ++i) {
    // Circling: position on a 20 m circle, the heading along it, 2 deg of roll.
    const double yaw = 0.15 * i;
    const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw + M_PI / 2, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitX());
    const Eigen::Vector3d p_imu(20 * std::cos(yaw), 20 * std::sin(yaw), -1.0);
    const earth::Geodetic g = frame.to_geodetic(p_imu);
    const earth::Geodetic r = frame.to_geodetic(p_imu + q * l_b);
    TrajectoryRow row;
    row.t = i;
    row.lat = g.lat_deg, row.lon = g.lon_deg, row.alt = g.alt_m;
    row.q_nb = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    rows.push_back(row);
    TruthSample ref;
    ref.t = i;
    ref.lat_deg = r.lat_deg, ref.lon_deg = r.lon_deg, ref.alt_m = r.alt_m;
    truth.push_back(ref);
  }
  const analysis::ErrorStats at_imu = analysis::evaluate(rows, truth);
  EXPECT_NEAR(at_imu.horizontal_rms_m, l_b.head<2>().norm(), 0.05);  // the lever arm, as it stands level
  EXPECT_NEAR(at_imu.vertical_rms_m, 1.2, 0.05);
  const analysis::ErrorStats at_antenna = analysis::evaluate(rows, truth, nullptr, nullptr, l_b);
  ASSERT_EQ(at_antenna.epochs, at_imu.epochs);
  EXPECT_LT(at_antenna.horizontal_max_m, 1e-4);  // the two local frames differ by micrometres
  EXPECT_LT(at_antenna.vertical_rms_m, 1e-4);
  // A lever arm with the wrong sign doubles the offset instead.
  EXPECT_NEAR(analysis::evaluate(rows, truth, nullptr, nullptr, -l_b).vertical_rms_m, 2.4, 0.1);
  // Rows without attitude cannot be moved: not scored.
  for (TrajectoryRow& r : rows) r.q_nb.setConstant(NAN);
  EXPECT_EQ(analysis::evaluate(rows, truth, nullptr, nullptr, l_b).epochs, 0u);
  EXPECT_EQ(analysis::evaluate(rows, truth).epochs, at_imu.epochs);
}

// An hour at 100 Hz with the extra columns and 10 Hz innovations: the page stays small.
TEST(Report, HourLongRunStaysSmall) {
  const fs::path run = work_dir() / "hour";
  fs::create_directories(run);
  {
    io::TrajectoryWriter w((run / "trajectory.csv").string(), true);
    imunav::TrajectoryRow r;
    for (int i = 0; i < 360000; ++i) {
      const double t = i * 0.01;
      r.t = t;
      r.p_ned = {500 * std::sin(t / 300), 800 * std::cos(t / 500), std::sin(t)};
      r.lat = 48 + r.p_ned.x() / 111e3;
      r.lon = 11 + r.p_ned.y() / 74e3;
      r.alt = 500 - r.p_ned.z();
      r.v_ned = {std::cos(t / 300), -std::sin(t / 500), std::cos(t)};
      r.q_nb = {1, 0, 0, 0};
      r.rpy_deg = {std::sin(t), std::cos(t), std::remainder(t * 3, 360.0)};
      r.sigma_p = {0.5, 0.5, 1};
      r.sigma_v = {0.05, 0.05, 0.1};
      r.sigma_rpy_deg = {0.1, 0.1, 0.5};
      r.b_g = Eigen::Vector3d::Constant(1e-4 * std::sin(t / 100));
      r.b_a = Eigen::Vector3d::Constant(0.01);
      r.m_n = {20, 1, 45};
      r.b_m = Eigen::Vector3d::Zero();
      w.write(r);
    }
    w.close();
  }
  {
    std::ofstream os(run / "innovations.csv");
    os << "t,sensor,nis,dof,gated\n";
    for (int i = 0; i < 36000; ++i)
      os << i * 0.1 << ",gnss_position," << (i % 500 == 0 ? 40.0 : 1.0 + (i % 7)) << ",3," << (i % 500 == 0) << "\n";
  }
  const analysis::Report r = analysis::build_report(run.string());
  EXPECT_EQ(r.plots, 1u + 1u + 9u + 4u + 1u);  // horizontal, track, states, biases and field, one sensor's NIS
  EXPECT_LT(r.html.size(), 2u * 1024 * 1024);
  std::printf("hour at 100 Hz: %zu kB\n", r.html.size() / 1024);
  fs::remove_all(run);
}

TEST(Report, RendersInHeadlessChromium) {
  const std::string chrome = chromium();
  if (chrome.empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it): report not rendered";
  const fs::path html = walk_run() / "report.html";
  ASSERT_TRUE(fs::exists(html));
  const analysis::Report r = analysis::build_report(walk_run().string());
  const fs::path profile = work_dir() / "chromium-profile";
  // timeout: a hung browser fails the test instead of stalling the suite.
  const std::string base = "timeout 120 \"" + chrome +
                           "\" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --user-data-dir=\"" +
                           profile.string() + "\" --enable-logging=stderr --v=0 ";
  const fs::path dom = work_dir() / "dom.html", err = work_dir() / "chromium.log";
  ASSERT_EQ(run(base + "--dump-dom \"file://" + fs::absolute(html).string() + "\" > \"" + dom.string() + "\" 2> \"" +
                err.string() + "\""),
            0)
      << imunav::read_file(err.string());
  const std::string d = imunav::read_file(dom.string());
  const std::string log = imunav::read_file(err.string());
  EXPECT_EQ(count(log, "CONSOLE"), 0u) << log;  // console messages (JS errors among them)
  EXPECT_EQ(count(log, "Uncaught"), 0u) << log;
  // One <svg class="plot"> per plot, each with path data.
  EXPECT_EQ(count(d, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\""), r.plots);
  // Horizontal error, track, 3 x 3 states, 3 position errors (the walk's truth.csv has no
  // attitude), 4 bias / field plots, NIS of GNSS position and velocity and of the ZUPT and ZARU of
  // the detected walker's aid (no magnetometer in the walk).
  EXPECT_EQ(r.plots, 1u + 1u + 9u + 3u + 4u + 4u);
  EXPECT_EQ(count(d, ">no data<"), 0u);
  const std::regex path_d("<path d=\"M[-0-9.]+,[-0-9.]+[LhMl]");
  const std::size_t paths = std::distance(std::sregex_iterator(d.begin(), d.end(), path_d), std::sregex_iterator());
  EXPECT_GE(paths, r.plots);
  EXPECT_NE(d.find("</html>"), std::string::npos);

  // Nothing is wider than a 1000 px window: a copy of the page with a measuring script (the page
  // itself has none) writes each table's scroll and client width and right edge, and the
  // document's scroll width, into the DOM.
  const fs::path measured = work_dir() / "measured.html";
  std::string copy = imunav::read_file(html.string());
  copy.insert(copy.rfind("</body>"),
              "<script>document.body.setAttribute('data-widths', Array.from(document.querySelectorAll('table'))"
              ".map(t => t.className + ':' + t.scrollWidth + ':' + t.clientWidth + ':' + "
              "Math.ceil(t.getBoundingClientRect().right)).join(' ') + ' page:' + "
              "document.documentElement.scrollWidth);</script>");
  std::ofstream(measured) << copy;
  const fs::path mdom = work_dir() / "measured-dom.html";
  ASSERT_EQ(run(base + "--window-size=1000,4000 --dump-dom \"file://" + measured.string() + "\" > \"" + mdom.string() +
                "\" 2> /dev/null"),
            0);
  const std::string md = imunav::read_file(mdom.string());
  std::smatch widths;
  ASSERT_TRUE(std::regex_search(md, widths, std::regex("data-widths=\"([^\"]*)\""))) << md.substr(0, 400);
  const std::string w_all = widths[1];
  std::printf("table widths (class:scroll:client:right): %s\n", w_all.c_str());
  EXPECT_NE(w_all.find("counts:"), std::string::npos) << w_all;
  const std::regex table_w("([a-z]*):([0-9]+):([0-9]+):([0-9]+)");
  std::size_t tables = 0;
  for (auto it = std::sregex_iterator(w_all.begin(), w_all.end(), table_w); it != std::sregex_iterator(); ++it, ++tables) {
    const int scroll = std::stoi((*it)[2]), client = std::stoi((*it)[3]), right = std::stoi((*it)[4]);
    EXPECT_LE(scroll, client) << "table " << (*it)[1] << " overflows (scrolls horizontally): " << w_all;
    EXPECT_LE(right, 1000) << "table " << (*it)[1] << " reaches past 1000 px: " << w_all;
  }
  EXPECT_GE(tables, 2u);
  std::smatch page_w;
  ASSERT_TRUE(std::regex_search(w_all, page_w, std::regex("page:([0-9]+)")));
  EXPECT_LE(std::stoi(page_w[1]), 1000) << w_all;

  // Screenshot: a PNG of the requested size, much larger (more detail) than a blank page's.
  const fs::path shot = work_dir() / "report.png", blank_png = work_dir() / "blank.png", blank = work_dir() / "blank.html";
  std::ofstream(blank) << "<!DOCTYPE html><html><body></body></html>\n";
  ASSERT_EQ(run(base + "--window-size=1000,4000 --screenshot=\"" + shot.string() + "\" \"file://" +
                fs::absolute(html).string() + "\" > /dev/null 2>&1"),
            0);
  ASSERT_EQ(run(base + "--window-size=1000,4000 --screenshot=\"" + blank_png.string() + "\" \"file://" +
                fs::absolute(blank).string() + "\" > /dev/null 2>&1"),
            0);
  const std::string png = imunav::read_file(shot.string()), png0 = imunav::read_file(blank_png.string());
  unsigned w = 0, h = 0;
  ASSERT_TRUE(png_size(png, w, h));
  EXPECT_EQ(w, 1000u);
  EXPECT_EQ(h, 4000u);
  EXPECT_GT(png.size(), 10 * png0.size()) << png.size() << " bytes against " << png0.size() << " for a blank page";
  std::printf("report: %zu plots, %zu kB; screenshot %zu kB (blank page %zu kB)\n", r.plots, r.html.size() / 1024,
              png.size() / 1024, png0.size() / 1024);
}

// The gaps of a run's GNSS position times: longer than a few seconds and than three median
// intervals, including one to the end of the run; none without times.
TEST(GnssGaps, LongerThanAFewSecondsAndThanTheReceiversInterval) {
  std::vector<double> t;
  for (int i = 0; i <= 100; ++i)
    if (i < 20 || i > 30) t.push_back(i);  // 1 Hz with 10 s missing: the gap is 19 .. 31
  std::vector<analysis::TimeWindow> g = analysis::find_gnss_gaps(t, 100.5);
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].t0, 19.0);
  EXPECT_EQ(g[0].t1, 31.0);
  g = analysis::find_gnss_gaps(t, 110.0);  // the run goes on 10 s after the last fix
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[1].t0, 100.0);
  EXPECT_EQ(g[1].t1, 110.0);
  EXPECT_TRUE(analysis::find_gnss_gaps({0, 2.5, 5.0, 7.5}, 8).empty());   // 2.5 s fixes: under 3 s
  EXPECT_TRUE(analysis::find_gnss_gaps({0, 5, 10, 15, 24}, 24).empty());  // 9 s < 3 x the 5 s interval
  EXPECT_TRUE(analysis::find_gnss_gaps({}, 100).empty());
}

// The walk with 1 Hz GNSS and 10 s gaps (as tests/system/rtk_walk.cpp thins it), fused forward
// with --report: the page lists each gap with its errors, and they are those of evaluate()
// inside the gap.
TEST(Report, AccuracyPerGnssGapAndTheHorizontalErrorPlot) {
  imunav::Dataset walk = io::read_dataset(std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk");
  const engine::ThinnedGnss th = engine::thin_gnss(walk.gnss, 1.0, 10.0, 30.0, 30.0);
  walk.gnss = th.gnss;
  const fs::path ds = work_dir() / "walk-gaps", out = work_dir() / "walk-gaps-run";
  fs::remove_all(ds);
  io::write_dataset(walk, ds.string());
  const int rc = test::run_cli("fuse \"" + ds.string() + "\" --out \"" + out.string() +
                                   "\" --no-smooth --output-rate 10 --report -q",
                               work_dir() / "gaps.log");
  ASSERT_EQ(rc, 0) << imunav::read_file((work_dir() / "gaps.log").string());
  const std::string page = imunav::read_file((out / "report.html").string());
  const std::vector<TrajectoryRow> rows = io::read_trajectory((out / "trajectory.csv").string());
  std::vector<double> fixes;
  for (const io::Innovation& v : io::read_innovations_csv((out / "innovations.csv").string()))
    if (v.stream == io::EventStream::GnssPosition && !v.gated) fixes.push_back(v.t);
  const std::vector<analysis::TimeWindow> gaps = analysis::find_gnss_gaps(fixes, rows.back().t);
  ASSERT_GE(gaps.size(), th.gaps.size() - 1);  // the thinned ones (the last may reach past the fixes)
  for (const auto& w : gaps) EXPECT_GT(w.length(), 9.0) << w.t0;
  EXPECT_NE(page.find("accuracy per GNSS gap (" + std::to_string(gaps.size()) + " without a fused GNSS position)"),
            std::string::npos);
  const std::size_t table = page.find("<table class=\"gaps\">");
  ASSERT_NE(table, std::string::npos);
  const std::string gap_table = page.substr(table, page.find("</table>", table) - table);
  EXPECT_EQ(count(gap_table, "<tr>"), gaps.size() + 1);  // the header and one row per gap
  const std::vector<analysis::GapAccuracy> acc = analysis::gap_accuracy(rows, walk.truth, gaps);
  ASSERT_EQ(acc.size(), gaps.size());
  std::size_t walked = 0;
  for (const analysis::GapAccuracy& a : acc) {
    std::printf("gap at %.1f s, %.1f s long: max %.2f m, end %.2f m, %.1f m travelled, drift %.1f %%\n",
                a.gap.t0 - rows.front().t, a.gap.length(), a.max_horizontal_m, a.end_horizontal_m, a.distance_m,
                a.drift_percent);
    const analysis::ErrorStats in = analysis::evaluate(rows, walk.truth, nullptr, [&](double t) { return a.gap.contains(t); });
    // The same epochs but the last one before the closing fix (10 Hz rows, 4 Hz reference).
    EXPECT_LE(a.epochs, in.epochs);
    EXPECT_GE(a.epochs + 1, in.epochs);
    EXPECT_GT(a.epochs, 30u);
    EXPECT_LE(a.max_horizontal_m, in.horizontal_max_m);
    EXPECT_GT(a.end_horizontal_m, 0.0);
    EXPECT_LE(a.end_horizontal_m, a.max_horizontal_m);
    EXPECT_GE(a.distance_m, 0.0);
    EXPECT_LT(a.distance_m, 30.0);  // walking: at most about 1.5 m/s for 10 s
    walked += a.distance_m > 3.0 ? 1 : 0;
    // Forward filter: the error grows through the gap, the end is (nearly) its largest.
    EXPECT_GT(a.end_horizontal_m, 0.8 * a.max_horizontal_m);
    if (a.distance_m >= 1.0) EXPECT_NEAR(a.drift_percent, 100 * a.end_horizontal_m / a.distance_m, 1e-9);
    else EXPECT_TRUE(std::isnan(a.drift_percent)) << "no drift in % of less than a metre";
    // The row shows them as printed.
    char printed[32];
    std::snprintf(printed, sizeof printed, "<td>%.2f</td>", a.max_horizontal_m);
    EXPECT_NE(gap_table.find(printed), std::string::npos)
        << a.max_horizontal_m << "\n" << gap_table;
  }
  EXPECT_GE(walked + 1, acc.size());  // the walker may stand still in one (the end)
  // The horizontal error plot with the gaps shaded (one rect per gap) comes before the track.
  const std::size_t hplot = page.find("horizontal error against the reference (m)");
  ASSERT_NE(hplot, std::string::npos);
  EXPECT_LT(hplot, page.find(">track</text>"));
  const std::string svg = page.substr(hplot, page.find("</svg>\n</figure>", hplot) - hplot);
  EXPECT_EQ(count(svg, "fill=\"#ffbf60\" fill-opacity=\"0.25\""), gaps.size());
  EXPECT_NE(svg.find(">GNSS gap</text>"), std::string::npos);
  // The page ends with how the run was made: the command line, the version, the configuration.
  const std::size_t made = page.find("<h2>How this run was made</h2>");
  ASSERT_NE(made, std::string::npos);
  EXPECT_GT(made, page.find("Normalised innovations"));
  EXPECT_NE(page.find("fuse " + ds.string() + " --out " + out.string() + " --no-smooth", made), std::string::npos);
  EXPECT_NE(page.find(std::string("imunav version: ") + imunav::version(), made), std::string::npos);
  EXPECT_NE(page.find("<details class=\"config\"><summary>configuration used", made), std::string::npos);
  EXPECT_NE(page.find("&quot;rate_hz&quot;: 10.0", made), std::string::npos);
  // ... and not in the summary table.
  EXPECT_EQ(page.find("config.output.rate_hz"), std::string::npos);
}

}  // namespace
