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

/// Loading (10 % -> 90 %) and unloading (90 % -> 10 %) times [s] of the vertical ground force of
/// one stance, relative to its mean over the middle half of the stance. The search runs over the
/// stance widened by `margin` samples on both sides.
struct RiseFall {
  double rise = 0.0;
  double fall = 0.0;
};
inline RiseFall riseFall(const SimTruth& tr, const Stance& s, std::size_t margin) {
  const auto& F = tr.F_w_foot[static_cast<std::size_t>(s.leg)];
  const std::size_t len = s.end - s.begin;
  double ref = 0.0;
  for (std::size_t k = s.begin + len / 4; k < s.begin + 3 * len / 4; ++k) ref += F[k].z();
  ref /= static_cast<double>(len / 2);
  const std::size_t a = s.begin > margin ? s.begin - margin : 0;
  const std::size_t b = std::min(tr.t.size(), s.end + margin);
  std::size_t k10 = a, k90 = a;
  while (k10 < b && F[k10].z() < 0.1 * ref) ++k10;
  while (k90 < b && F[k90].z() < 0.9 * ref) ++k90;
  std::size_t j10 = b - 1, j90 = b - 1;
  while (j10 > a && F[j10].z() < 0.1 * ref) --j10;
  while (j90 > a && F[j90].z() < 0.9 * ref) --j90;
  RiseFall r;
  r.rise = (static_cast<double>(k90) - static_cast<double>(k10)) * 1e-3;
  r.fall = (static_cast<double>(j10) - static_cast<double>(j90)) * 1e-3;
  return r;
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
