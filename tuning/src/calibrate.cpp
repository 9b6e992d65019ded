#include "imunav/tuning/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <ceres/ceres.h>

namespace imunav::tuning {
namespace {

using nlohmann::json;

json vec_json(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

double median_dt(const std::vector<imunav::ImuSample>& imu) {
  std::vector<double> dt;
  dt.reserve(imu.size());
  for (std::size_t i = 1; i < imu.size(); ++i) dt.push_back(imu[i].t - imu[i - 1].t);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// Moving root-sum of the per-axis variances over centred windows of 2h+1 samples (clipped at the ends).
std::vector<double> moving_std(const std::vector<Eigen::Vector3d>& x, std::size_t h) {
  const std::size_t n = x.size();
  std::vector<Eigen::Vector3d> s(n + 1, Eigen::Vector3d::Zero()), q(n + 1, Eigen::Vector3d::Zero());
  // Subtract the first sample to keep the sums well conditioned.
  const Eigen::Vector3d x0 = x.front();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = x[i] - x0;
    s[i + 1] = s[i] + d;
    q[i + 1] = q[i] + d.cwiseAbs2();
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= h ? i - h : 0, b = std::min(n, i + h + 1);
    const double m = static_cast<double>(b - a);
    const Eigen::Vector3d mean = (s[b] - s[a]) / m;
    const Eigen::Vector3d var = ((q[b] - q[a]) / m - mean.cwiseAbs2()).cwiseMax(0.0) * (m / std::max(1.0, m - 1));
    out[i] = std::sqrt(var.sum());
  }
  return out;
}

// |M (f - b)| - g with M = diag(k).
struct GainOffsetResidual {
  Eigen::Vector3d f;
  double g;
  template <typename T>
  bool operator()(const T* k, const T* b, T* r) const {
    T s = T(0);
    for (int i = 0; i < 3; ++i) {
      const T c = k[i] * (T(f[i]) - b[i]);
      s += c * c;
    }
    r[0] = sqrt(s) - T(g);
    return true;
  }
};

// |M (f - b)| - g with M upper triangular: u = (m00, m01, m02, m11, m12, m22).
template <typename T>
void upper_apply(const T* u, const T* d, T* c) {
  c[0] = u[0] * d[0] + u[1] * d[1] + u[2] * d[2];
  c[1] = u[3] * d[1] + u[4] * d[2];
  c[2] = u[5] * d[2];
}

struct FullResidual {
  Eigen::Vector3d f;
  double g;
  template <typename T>
  bool operator()(const T* u, const T* b, T* r) const {
    T d[3], c[3];
    for (int i = 0; i < 3; ++i) d[i] = T(f[i]) - b[i];
    upper_apply(u, d, c);
    r[0] = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) - T(g);
    return true;
  }
};

// |M (m - b)| - B with M symmetric: s = (m00, m01, m02, m11, m12, m22).
struct EllipsoidResidual {
  Eigen::Vector3d m;
  double B;
  template <typename T>
  bool operator()(const T* s, const T* b, T* r) const {
    const T d0 = T(m[0]) - b[0], d1 = T(m[1]) - b[1], d2 = T(m[2]) - b[2];
    const T c0 = s[0] * d0 + s[1] * d1 + s[2] * d2;
    const T c1 = s[1] * d0 + s[3] * d1 + s[4] * d2;
    const T c2 = s[2] * d0 + s[4] * d1 + s[5] * d2;
    r[0] = sqrt(c0 * c0 + c1 * c1 + c2 * c2) - T(B);
    return true;
  }
};

ceres::Solver::Options solver_options() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 200;
  o.function_tolerance = 1e-14;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.logging_type = ceres::SILENT;
  return o;
}

double rms_magnitude_error(const std::vector<StaticSegment>& seg, const io::TriadCorrection& c, double g) {
  double s = 0;
  for (const auto& x : seg) s += std::pow(c.apply(x.mean_f).norm() - g, 2);
  return std::sqrt(s / static_cast<double>(seg.size()));
}

// Smallest / largest singular value of the column-normalised Jacobian of `problem` at its state.
double relative_singular_value(ceres::Problem& problem) {
  ceres::CRSMatrix J;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &J);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(J.num_rows, J.num_cols);
  for (int r = 0; r < J.num_rows; ++r)
    for (int k = J.rows[static_cast<std::size_t>(r)]; k < J.rows[static_cast<std::size_t>(r) + 1]; ++k)
      D(r, J.cols[static_cast<std::size_t>(k)]) = J.values[static_cast<std::size_t>(k)];
  for (int c = 0; c < D.cols(); ++c) {
    const double nc = D.col(c).norm();
    if (nc > 0) D.col(c) /= nc;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(D);
  const auto& s = svd.singularValues();
  return s.size() && s(0) > 0 ? s(s.size() - 1) / s(0) : 0.0;
}

json segments_json(const std::vector<StaticSegment>& seg, const io::TriadCorrection& c, double g) {
  json a = json::array();
  for (const auto& x : seg)
    a.push_back({{"t_start", x.t_start},
                 {"t_end", x.t_end},
                 {"samples", x.samples()},
                 {"mean_f", vec_json(x.mean_f)},
                 {"error_before_m_s2", x.mean_f.norm() - g},
                 {"error_after_m_s2", c.apply(x.mean_f).norm() - g}});
  return a;
}

}  // namespace

StaticDetection detect_static_segments(const std::vector<imunav::ImuSample>& imu, const StaticDetectionOptions& opt) {
  if (imu.size() < 4) throw std::invalid_argument("static segment detection needs at least 4 IMU samples");
  const double dt = median_dt(imu);
  if (!(dt > 0)) throw std::invalid_argument("static segment detection: the IMU time stamps do not increase");
  const std::size_t h = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(0.5 * opt.window_s / dt)));
  if (imu.size() < 4 * h)
    throw std::invalid_argument("static segment detection: the recording is shorter than two windows of " +
                                std::to_string(opt.window_s) + " s");
  std::vector<Eigen::Vector3d> f(imu.size()), w(imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i) {
    f[i] = imu[i].f_s;
    w[i] = imu[i].w_s;
  }
  const std::vector<double> sf = moving_std(f, h), sw = moving_std(w, h);
  StaticDetection out;
  // The noise floor: the smallest statistic among full windows.
  double min_f = INFINITY, min_w = INFINITY;
  for (std::size_t i = h; i + h < imu.size(); ++i) {
    min_f = std::min(min_f, sf[i]);
    min_w = std::min(min_w, sw[i]);
  }
  out.accel_threshold_m_s2 =
      opt.accel_threshold_m_s2 > 0 ? opt.accel_threshold_m_s2 : std::max(opt.accel_floor_m_s2, opt.auto_factor * min_f);
  out.gyro_threshold_rad_s =
      opt.gyro_threshold_rad_s > 0 ? opt.gyro_threshold_rad_s : std::max(opt.gyro_floor_rad_s, opt.auto_factor * min_w);
  out.is_static.resize(imu.size());
  for (std::size_t i = 0; i < imu.size(); ++i)
    out.is_static[i] = sf[i] < out.accel_threshold_m_s2 && sw[i] < out.gyro_threshold_rad_s;
  std::size_t i = 0;
  while (i < imu.size()) {
    if (!out.is_static[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < imu.size() && out.is_static[j + 1] && imu[j + 1].t - imu[j].t < 5 * dt) ++j;
    if (imu[j].t - imu[i].t >= opt.min_duration_s) {
      StaticSegment s;
      s.first = i;
      s.last = j;
      s.t_start = imu[i].t;
      s.t_end = imu[j].t;
      const double n = static_cast<double>(j - i + 1);
      for (std::size_t k = i; k <= j; ++k) {
        s.mean_f += imu[k].f_s;
        s.mean_w += imu[k].w_s;
      }
      s.mean_f /= n;
      s.mean_w /= n;
      for (std::size_t k = i; k <= j; ++k) s.std_f += (imu[k].f_s - s.mean_f).cwiseAbs2();
      s.std_f = (s.std_f / std::max(1.0, n - 1)).cwiseSqrt();
      out.segments.push_back(s);
    }
    i = j + 1;
  }
  return out;
}

AccelCalibrationResult calibrate_accel(const std::vector<StaticSegment>& seg, const AccelCalibrationOptions& opt) {
  if (seg.size() < 6)
    throw std::invalid_argument("the accelerometer calibration needs at least 6 static poses, got " +
                                std::to_string(seg.size()));
  if (!(opt.gravity_m_s2 > 0)) throw std::invalid_argument("the accelerometer calibration needs gravity > 0");
  const double g = opt.gravity_m_s2;
  AccelCalibrationResult res;
  res.segments = seg.size();
  res.rms_before_m_s2 = rms_magnitude_error(seg, io::TriadCorrection{}, g);

  // Gyro bias: the sample-weighted mean rate over the static segments (the earth's rotation,
  // which the filter neglects too, is part of it).
  {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    double n = 0;
    for (const auto& x : seg) {
      s += x.mean_w * static_cast<double>(x.samples());
      n += static_cast<double>(x.samples());
    }
    res.gyro.bias = s / n;
    res.gyro.report = {{"method", "mean rate over the static segments"}, {"segments", seg.size()},
                       {"samples", n}};
  }

  // Gain and offset (the six-position procedure).
  double k[3] = {1, 1, 1}, b[3] = {0, 0, 0};
  {
    ceres::Problem problem;
    for (const auto& x : seg)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<GainOffsetResidual, 1, 3, 3>(new GainOffsetResidual{x.mean_f, g}), nullptr, k, b);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(), &problem, &summary);
    res.iterations += static_cast<int>(summary.iterations.size());
  }
  res.gain_offset.matrix = Eigen::Vector3d(k[0], k[1], k[2]).asDiagonal();
  res.gain_offset.bias = Eigen::Vector3d(b[0], b[1], b[2]);
  res.rms_gain_offset_m_s2 = rms_magnitude_error(seg, res.gain_offset, g);
  res.accel = res.gain_offset;
  res.model = AccelModel::gain_offset;
  res.rms_after_m_s2 = res.rms_gain_offset_m_s2;
  res.message = "gain and offset (6 unknowns)";

  if (opt.try_full && seg.size() >= 9) {
    double u[6] = {k[0], 0, 0, k[1], 0, k[2]}, bf[3] = {b[0], b[1], b[2]};
    ceres::Problem problem;
    for (const auto& x : seg)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FullResidual, 1, 6, 3>(new FullResidual{x.mean_f, g}),
                               nullptr, u, bf);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(), &problem, &summary);
    res.iterations += static_cast<int>(summary.iterations.size());
    res.full_fitted = true;
    res.full.matrix << u[0], u[1], u[2], 0, u[3], u[4], 0, 0, u[5];
    res.full.bias = Eigen::Vector3d(bf[0], bf[1], bf[2]);
    res.rms_full_m_s2 = rms_magnitude_error(seg, res.full, g);
    res.full_relative_singular_value = relative_singular_value(problem);
    res.full_usable = summary.IsSolutionUsable() && res.full_relative_singular_value >= opt.min_relative_singular_value &&
                      res.full.matrix.diagonal().minCoeff() > 0;
    if (res.full_usable) {
      res.accel = res.full;
      res.model = AccelModel::full;
      res.rms_after_m_s2 = res.rms_full_m_s2;
      res.message = "full model: gains, misalignment and offset (9 unknowns)";
    } else {
      res.message = "gain and offset: the poses do not determine the misalignment (relative singular value " +
                    std::to_string(res.full_relative_singular_value) + ")";
    }
  } else if (opt.try_full) {
    res.message = "gain and offset: the full model with misalignment needs at least 9 poses, got " +
                  std::to_string(seg.size());
  }
  res.accel.report = {{"model", res.model == AccelModel::full ? "full" : "gain_offset"},
                      {"note", res.message},
                      {"gravity_m_s2", g},
                      {"poses", seg.size()},
                      {"rms_before_m_s2", res.rms_before_m_s2},
                      {"rms_after_m_s2", res.rms_after_m_s2},
                      {"rms_gain_offset_m_s2", res.rms_gain_offset_m_s2},
                      {"segments", segments_json(seg, res.accel, g)}};
  if (res.full_fitted) {
    res.accel.report["rms_full_m_s2"] = res.rms_full_m_s2;
    res.accel.report["full_relative_singular_value"] = res.full_relative_singular_value;
  }
  return res;
}

MagCalibrationResult calibrate_mag(const std::vector<imunav::MagSample>& mag, const MagCalibrationOptions& opt) {
  if (mag.size() < 9) throw std::invalid_argument("the magnetometer calibration needs at least 9 samples");
  MagCalibrationResult res;
  res.samples = mag.size();
  const std::size_t step = std::max<std::size_t>(1, (mag.size() + opt.max_samples - 1) / std::max<std::size_t>(1, opt.max_samples));
  std::vector<Eigen::Vector3d> x;
  for (std::size_t i = 0; i < mag.size(); i += step) x.push_back(mag[i].m_s);
  res.used = x.size();

  // Algebraic start: x^T A x + 2 g^T x = 1 (9 unknowns) by linear least squares, on data centred
  // and scaled for conditioning.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double scale = 0;
  for (const auto& v : x) scale += (v - mean).norm();
  scale /= static_cast<double>(x.size());
  if (!(scale > 0)) throw std::invalid_argument("the magnetometer samples do not vary: no ellipsoid to fit");
  Eigen::MatrixXd D(static_cast<Eigen::Index>(x.size()), 9);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Eigen::Vector3d p = (x[i] - mean) / scale;
    D.row(static_cast<Eigen::Index>(i)) << p.x() * p.x(), p.y() * p.y(), p.z() * p.z(), 2 * p.x() * p.y(),
        2 * p.x() * p.z(), 2 * p.y() * p.z(), 2 * p.x(), 2 * p.y(), 2 * p.z();
  }
  // Orientation coverage: the spread of the samples along their narrowest principal axis in units
  // of the sample noise (estimated from second differences of consecutive samples, in which smooth
  // motion cancels to first order; motion can only inflate it).
  // Rotations about one axis only (walking with the device level) or no rotation leave one axis
  // at the noise level: then the ellipsoid is not determined.
  {
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& p : x) C += (p - mean) * (p - mean).transpose();
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C / static_cast<double>(x.size())).eigenvalues();
    double d2 = 0;
    for (std::size_t i = 1; i + 1 < mag.size(); ++i) d2 += (mag[i + 1].m_s - 2 * mag[i].m_s + mag[i - 1].m_s).squaredNorm();
    res.noise_ut = std::sqrt(d2 / (18.0 * static_cast<double>(mag.size() - 2)));  // per axis: var = 6 sigma^2
    res.narrowest_spread_ut = std::sqrt(std::max(0.0, ev[0]));
    res.coverage = res.noise_ut > 0 ? res.narrowest_spread_ut / res.noise_ut : INFINITY;
    if (res.coverage < opt.min_coverage)
      throw std::invalid_argument("the magnetometer samples do not cover enough orientations for an ellipsoid fit (spread "
                                  "along the narrowest axis " + std::to_string(res.narrowest_spread_ut) + " uT = " +
                                  std::to_string(res.coverage) + " x the sample noise, at least " +
                                  std::to_string(opt.min_coverage) + " needed): turn the device through all orientations");
  }
  const Eigen::VectorXd v = D.colPivHouseholderQr().solve(Eigen::VectorXd::Ones(D.rows()));
  Eigen::Matrix3d A;
  A << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  Eigen::Matrix3d M0 = Eigen::Matrix3d::Identity();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  bool ok = v.allFinite() && es.eigenvalues().minCoeff() > 0;
  if (ok) {
    c = -A.ldlt().solve(Eigen::Vector3d(v[6], v[7], v[8]));
    const double s = 1.0 + c.dot(A * c);
    ok = s > 0;
    if (ok) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es2(A / s);
      M0 = es2.eigenvectors() * es2.eigenvalues().cwiseSqrt().asDiagonal() * es2.eigenvectors().transpose();
    }
  }
  if (!ok) {
    // Not an ellipsoid (too little rotation coverage): start from a sphere about the mean.
    c.setZero();
    M0 = Eigen::Matrix3d::Identity();
  }
  // Back to raw units: |M0 (p - c)| = 1 with p = (m - mean) / scale  =>  |M0/scale (m - b)| = 1.
  Eigen::Vector3d b = mean + scale * c;
  Eigen::Matrix3d Mu = M0 / scale;  // maps onto the unit sphere
  const double radius = std::pow(std::abs(Mu.determinant()), -1.0 / 3.0);  // volume-equivalent radius
  res.field_ut = opt.field_ut > 0 ? opt.field_ut : radius;
  Eigen::Matrix3d M = Mu * res.field_ut;

  double s[6] = {M(0, 0), M(0, 1), M(0, 2), M(1, 1), M(1, 2), M(2, 2)};
  double bb[3] = {b[0], b[1], b[2]};
  {
    ceres::Problem problem;
    for (const auto& p : x)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EllipsoidResidual, 1, 6, 3>(new EllipsoidResidual{p, res.field_ut}),
                               nullptr, s, bb);
    ceres::Solver::Options o = solver_options();
    o.function_tolerance = 1e-12;
    o.gradient_tolerance = 1e-12;
    o.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    res.iterations = static_cast<int>(summary.iterations.size());
  }
  res.mag.matrix << s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5];
  res.mag.bias = Eigen::Vector3d(bb[0], bb[1], bb[2]);
  if (res.mag.matrix.determinant() < 0) res.mag.matrix = -res.mag.matrix;  // same magnitudes, keep it proper
  {
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(res.mag.matrix).eigenvalues();
    const double cond = ev[0] > 0 ? ev[2] / ev[0] : INFINITY;
    if (!(cond <= opt.max_soft_iron_condition))
      throw std::invalid_argument("the ellipsoid fit is not plausible (soft-iron matrix condition number " +
                                  std::to_string(cond) + ", more than " + std::to_string(opt.max_soft_iron_condition) +
                                  "): the samples do not determine the ellipsoid");
  }

  auto spread = [&](bool corrected, double& m, double& sd) {
    double s1 = 0, s2 = 0;
    for (const auto& smp : mag) {
      const double r = corrected ? res.mag.apply(smp.m_s).norm() : smp.m_s.norm();
      s1 += r;
      s2 += r * r;
    }
    const double n = static_cast<double>(mag.size());
    m = s1 / n;
    sd = std::sqrt(std::max(0.0, s2 / n - m * m));
  };
  spread(false, res.mean_before_ut, res.std_before_ut);
  spread(true, res.mean_after_ut, res.std_after_ut);
  res.mag.report = {{"method", "ellipsoid fit, M symmetric (inverse soft iron), bias = hard iron"},
                    {"field_ut", res.field_ut},
                    {"field_source", opt.field_ut > 0 ? "given" : "volume-equivalent radius of the raw ellipsoid"},
                    {"samples", res.samples},
                    {"used", res.used},
                    {"narrowest_spread_ut", res.narrowest_spread_ut},
                    {"noise_ut", res.noise_ut},
                    {"magnitude_mean_before_ut", res.mean_before_ut},
                    {"magnitude_std_before_ut", res.std_before_ut},
                    {"magnitude_mean_after_ut", res.mean_after_ut},
                    {"magnitude_std_after_ut", res.std_after_ut}};
  return res;
}

}  // namespace imunav::tuning
