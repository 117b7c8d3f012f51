// Hand-built trajectories for the evaluation tests: ground truth at 250 Hz and an estimate at
// 1 kHz on the same clock (every 4th estimate stamp is a ground-truth stamp, so the
// interpolation is exact there and every expected value below is exact up to rounding).
#pragma once

#include <cmath>
#include <functional>

#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/outputs.hpp"

namespace proprio::test {

/// A smooth base motion: walking forward at vx [m/s] with gait sway, small roll/pitch
/// oscillations and a slow yaw turn.
struct Motion {
  double vx = 0.3;
  Vec3 p(double t) const {
    return {vx * t + 0.01 * std::sin(2 * M_PI * 1.4 * t), 0.02 * std::sin(2 * M_PI * 0.7 * t) + 0.001 * t,
            0.6 + 0.008 * std::cos(2 * M_PI * 1.4 * t)};
  }
  Vec3 v(double t) const {
    return {vx + 0.01 * 2 * M_PI * 1.4 * std::cos(2 * M_PI * 1.4 * t),
            0.02 * 2 * M_PI * 0.7 * std::cos(2 * M_PI * 0.7 * t) + 0.001,
            -0.008 * 2 * M_PI * 1.4 * std::sin(2 * M_PI * 1.4 * t)};
  }
  Quat q(double t) const {
    return quaternionFromRotation(
        rotationFromRollPitchYaw(0.02 * std::sin(2 * M_PI * 1.4 * t), 0.015 * std::cos(2 * M_PI * 0.7 * t), 0.2 + 0.01 * t));
  }
};

inline data::Dataset makeDataset(const Motion& m, double duration_s, double t0 = 10.0) {
  data::Dataset ds;
  ds.meta.terrain = "rigid";
  data::GroundTruthStream gt;
  const long n = std::lround(duration_s * 250.0);
  for (long k = 0; k <= n; ++k) {
    const double t = t0 + static_cast<double>(4 * k) * 0.001;
    gt.t.push_back(t);
    gt.p_w_b.push_back(m.p(t));
    gt.q_w_b.push_back(m.q(t));
    gt.v_w_b.push_back(m.v(t));
  }
  ds.groundtruth = gt;
  return ds;
}

/// An estimate at 1 kHz over the ground-truth span: est(t) gives (p, q, v) for each stamp.
struct EstSample {
  Vec3 p;
  Quat q;
  Vec3 v;
};

inline data::Trajectory makeEstimate(double t_begin, double duration_s, const std::function<EstSample(double)>& est) {
  data::Trajectory tr;
  tr.estimator = "test";
  const long n = std::lround(duration_s * 1000.0);
  for (long k = 0; k <= n; ++k) {
    const double t = t_begin + static_cast<double>(k) * 0.001;
    const EstSample s = est(t);
    tr.t.push_back(t);
    tr.p_w_b.push_back(s.p);
    tr.q_w_b.push_back(s.q);
    tr.v_w_b.push_back(s.v);
  }
  return tr;
}

}  // namespace proprio::test
