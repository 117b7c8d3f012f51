// Measurements on simulated logs, shared by the simulator tests: stance intervals, acc_z energy
// above a frequency (Welch periodogram), GRF rise and fall times, stance-foot speed, and the
// chatter of a force threshold on the force recovered from the logged torques.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/sim/simulator.hpp"

namespace proprio::sim::test {

/// One scheduled stance of one leg: sample indices [begin, end).
struct Stance {
  int leg = 0;
  std::size_t begin = 0;
  std::size_t end = 0;
};

/// Complete scheduled stances that start after t_min (the settling phase is excluded) and end
/// before the log does.
inline std::vector<Stance> stances(const SimTruth& tr, double t_min) {
  std::vector<Stance> out;
  const std::size_t n = tr.t.size();
  for (std::size_t l = 0; l < tr.scheduled_stance.size(); ++l) {
    const auto& s = tr.scheduled_stance[l];
    for (std::size_t k = 1; k < n; ++k) {
      if (s[k] && !s[k - 1]) {
        std::size_t e = k;
        while (e < n && s[e]) ++e;
        if (e < n && tr.t[k] >= t_min) out.push_back({static_cast<int>(l), k, e});
        k = e;
      }
    }
  }
  return out;
}

/// In-place radix-2 FFT (size a power of two).
inline void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2 * 3.14159265358979323846 / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1);
      for (std::size_t j = 0; j < len / 2; ++j) {
        const auto u = a[i + j], v = a[i + j + len / 2] * w;
        a[i + j] = u + v;
        a[i + j + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

/// Mean power of x (sampled at fs) in frequencies above f_min [Hz]: Welch estimate with Hann
/// windows of 1024 samples and 50 % overlap, integrated over f > f_min. Units: x^2.
inline double powerAbove(const std::vector<double>& x, double fs, double f_min) {
  const std::size_t n = 1024;
  double wsum = 0.0;
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2 * 3.14159265358979323846 * static_cast<double>(i) / static_cast<double>(n));
    wsum += w[i] * w[i];
  }
  double total = 0.0;
  int segments = 0;
  for (std::size_t s = 0; s + n <= x.size(); s += n / 2) {
    double mean = 0.0;
    for (std::size_t i = 0; i < n; ++i) mean += x[s + i] / static_cast<double>(n);
    std::vector<std::complex<double>> a(n);
    for (std::size_t i = 0; i < n; ++i) a[i] = (x[s + i] - mean) * w[i];
    fft(a);
    double p = 0.0;
    for (std::size_t k = 1; k < n / 2; ++k) {
      const double f = static_cast<double>(k) * fs / static_cast<double>(n);
      if (f > f_min) p += 2 * std::norm(a[k]);
    }
    total += p / (wsum * static_cast<double>(n));
    ++segments;
  }
  return segments ? total / segments : 0.0;
}

/// Loading and unloading times [s] of the vertical ground force of one stance (issue 3, item 2).
/// Definition:
///  - F is the true vertical ground force of the stance's leg, lightly low-passed by a centred
///    11-sample (10 ms) moving average, so that the 2-3 ms touchdown impact spike of rigid ground
///    cannot by itself reach the thresholds (the average's own 10 -> 90 % step response is 8 ms,
///    which can only lengthen the times it measures).
///  - The window is the scheduled stance widened by `margin` samples on both sides (the true
///    contact may begin before the scheduled touchdown or end after the scheduled lift-off).
///  - P is the stance's quasi-static load: the median of F over the middle half of the scheduled
///    stance. (Not the maximum: the trunk controller moves a stance foot's force by +-10 % on
///    rigid ground and the foam's bounce by +-40 %; against the maximum, "90 %" would often be
///    reached only in mid-stance, long after the hand-over is complete.)
///  - Loading: from the last sample below 0.1 P before F first reaches 0.9 P (searching from the
///    window start, i.e. from touchdown) to that sample: the final 10 -> 90 % transit.
///  - Unloading: from the last sample at or above 0.9 P to the first sample after it below 0.1 P
///    (before lift-off): the final 90 -> 10 % transit.
/// `valid` is false when the window leaves the log or a transit is not found.
struct RiseFall {
  double rise = 0.0;
  double fall = 0.0;
  bool valid = false;
};
inline RiseFall riseFall(const SimTruth& tr, const Stance& s, std::size_t margin) {
  RiseFall r;
  const auto& Fw = tr.F_w_foot[static_cast<std::size_t>(s.leg)];
  const std::size_t n = tr.t.size();
  constexpr std::size_t kHalf = 5;  // moving average over 2 kHalf + 1 samples
  if (s.begin < margin + kHalf || s.end + margin + kHalf > n) return r;
  const std::size_t a = s.begin - margin, b = s.end + margin;  // window [a, b)
  std::vector<double> F(b - a);
  for (std::size_t k = a; k < b; ++k) {
    double sum = 0.0;
    for (std::size_t j = k - kHalf; j <= k + kHalf; ++j) sum += Fw[j].z();
    F[k - a] = sum / static_cast<double>(2 * kHalf + 1);
  }
  std::vector<double> mid(F.begin() + static_cast<std::ptrdiff_t>(margin + (s.end - s.begin) / 4),
                          F.begin() + static_cast<std::ptrdiff_t>(margin + 3 * (s.end - s.begin) / 4));
  std::nth_element(mid.begin(), mid.begin() + static_cast<std::ptrdiff_t>(mid.size() / 2), mid.end());
  const double P = mid[mid.size() / 2];
  if (!(P > 0.0)) return r;
  const std::size_t m = F.size();
  std::size_t k90 = 0;
  while (k90 < m && F[k90] < 0.9 * P) ++k90;
  std::size_t k10 = k90;
  while (k10 > 0 && F[k10 - 1] >= 0.1 * P) --k10;  // k10: first sample of the final rise above 10 %
  std::size_t j90 = m - 1;
  while (j90 > 0 && F[j90] < 0.9 * P) --j90;
  std::size_t j10 = j90;
  while (j10 < m && F[j10] >= 0.1 * P) ++j10;  // first sample below 10 % after it
  if (k10 == 0 || j10 >= m) return r;  // the window starts or ends above 10 %
  r.rise = (static_cast<double>(k90) - static_cast<double>(k10)) * 1e-3;
  r.fall = (static_cast<double>(j10) - static_cast<double>(j90)) * 1e-3;
  r.valid = true;
  return r;
}

/// Vertical GRF loading time by issue 12's measure: stances from the true contact flags (runs of
/// contact of at least min_run_s; shorter runs are touchdown bounces and are counted in
/// `bounces`), F the true vertical force averaged over a centred 11-sample (10 ms) window (as
/// riseFall, so that the rigid impact spike is not the peak), P = the run's peak of F; loading =
/// from the first sample with F >= 0.1 P to the first with F >= 0.9 P. Median over the runs that
/// start after t_min and end before the log does [s].
struct PeakLoading {
  double median_s = 0.0;
  std::size_t stances = 0;
  std::size_t bounces = 0;
};
inline PeakLoading peakLoadingTime(const SimTruth& tr, double t_min, double min_run_s = 0.05) {
  PeakLoading out;
  std::vector<double> times;
  const std::size_t n = tr.t.size();
  for (std::size_t l = 0; l < tr.contact.size(); ++l) {
    const auto& c = tr.contact[l];
    auto F = [&](std::size_t j) {
      double sum = 0.0;
      int cnt = 0;
      for (std::size_t i = j >= 5 ? j - 5 : 0; i <= j + 5 && i < n; ++i, ++cnt) sum += tr.F_w_foot[l][i].z();
      return sum / cnt;
    };
    for (std::size_t k = 1; k < n; ++k) {
      if (!(c[k] && !c[k - 1]) || tr.t[k] < t_min) continue;
      std::size_t e = k;
      while (e < n && c[e]) ++e;
      if (e >= n) break;
      if (static_cast<double>(e - k) * 1e-3 < min_run_s) {
        ++out.bounces;
        k = e;
        continue;
      }
      double P = 0.0;
      for (std::size_t j = k; j < e; ++j) P = std::max(P, F(j));
      std::size_t a = k;
      while (a < e && F(a) < 0.1 * P) ++a;
      std::size_t b = a;
      while (b < e && F(b) < 0.9 * P) ++b;
      times.push_back(static_cast<double>(b - a) * 1e-3);
      k = e;
    }
  }
  out.stances = times.size();
  if (!times.empty()) {
    std::nth_element(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(times.size() / 2), times.end());
    out.median_s = times[times.size() / 2];
  }
  return out;
}

/// RMS world speed of the stance foot over the middle half of the stance [m/s].
inline double stanceFootRmsSpeed(const SimTruth& tr, const Stance& s) {
  const auto& v = tr.v_w_foot[static_cast<std::size_t>(s.leg)];
  const std::size_t len = s.end - s.begin;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = s.begin + len / 4; k < s.begin + 3 * len / 4; ++k, ++n) sum += v[k].squaredNorm();
  return std::sqrt(sum / static_cast<double>(n));
}

/// Vertical (world) ground force on every foot recovered from the logged joints as the filter
/// does: F_b = -(J^T)^-1 (tau - h(q, qd, omega_b, g_b)), h without leg inertia; omega_b from the
/// gyro, R_w_b from the ground truth (nearest 1 kHz sample). Result [leg][sample] in N.
inline std::vector<std::vector<double>> forceFromTorques(const SimResult& r) {
  const data::Dataset& ds = r.dataset;
  const RobotModel& m = *ds.robot;
  const ImuExtrinsics ext{ds.meta.R_b_imu, ds.meta.p_b_imu};
  const Vec3 g_w(0, 0, -kStandardGravity);
  std::vector<std::vector<double>> out(static_cast<std::size_t>(m.numLegs()), std::vector<double>(ds.joints.size()));
  LegWorkspace ws;
  Eigen::VectorXd h(3);
  for (std::size_t k = 0; k < ds.joints.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const Mat3& R = r.truth.R_w_b[k];
    const Vec3 omega_b = baseAngularVelocity(ext, ds.imu.gyro[k]);
    const Vec3 g_b = R.transpose() * g_w;
    for (int l = 0; l < m.numLegs(); ++l) {
      const Leg& leg = m.leg(l);
      const Eigen::VectorXd q = ds.joints.q.col(kk).segment(leg.first_joint, leg.dof);
      const Eigen::VectorXd qd = ds.joints.qd.col(kk).segment(leg.first_joint, leg.dof);
      const Eigen::VectorXd tau = ds.joints.tau.col(kk).segment(leg.first_joint, leg.dof);
      LegJacobian J;
      legForwardKinematics(leg, q, ws, &J);
      legBiasTorques(leg, q, qd, omega_b, g_b, ws, h);
      out[static_cast<std::size_t>(l)][k] = (R * grfFromTorques(J, tau, h)).z();
    }
  }
  return out;
}

/// Toggles of the threshold test F > eps over a stance widened by `margin` samples.
inline int thresholdToggles(const std::vector<double>& F, const Stance& s, std::size_t margin, double eps) {
  const std::size_t a = s.begin > margin ? s.begin - margin : 0;
  const std::size_t b = std::min(F.size(), s.end + margin);
  int toggles = 0;
  bool on = F[a] > eps;
  for (std::size_t k = a + 1; k < b; ++k) {
    const bool now = F[k] > eps;
    if (now != on) ++toggles;
    on = now;
  }
  return toggles;
}

}  // namespace proprio::sim::test
