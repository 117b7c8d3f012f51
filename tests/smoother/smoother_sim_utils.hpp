// Shared by the smoother tests: run the filter and the smoothers over a simulated log through
// their streaming APIs (legged::runEstimator, the same loop as `proprio run`) and evaluate them
// with proprio::eval.
#pragma once

#include "proprio/datasets/io.hpp"
#include "proprio/eval/evaluate.hpp"
#include "proprio/sim/simulator.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::smoother::test {

inline ImuExtrinsics mountOf(const data::Dataset& ds) {
  ImuExtrinsics m;
  m.R_b_imu = ds.meta.R_b_imu;
  m.p_b_imu = ds.meta.p_b_imu;
  return m;
}

/// Every estimate `estimator` writes to its sink over the dataset.
inline legged::EstimateRecorder record(legged::Estimator& estimator, const data::Dataset& ds) {
  legged::EstimateRecorder rec;
  data::SensorPlayback pb(ds);
  legged::LeggedSample sample(ds.robot->numJoints());
  legged::runEstimator(estimator, sample, [&](legged::LeggedSample& s) { return pb.next(s); }, rec);
  return rec;
}

inline data::Trajectory toTrajectory(const legged::EstimateRecorder& rec, const std::string& name) {
  data::Trajectory t;
  t.estimator = name;
  for (const auto& e : rec.estimates()) {
    t.t.push_back(e.t);
    t.p_w_b.push_back(e.p_w_b);
    t.q_w_b.push_back(quaternionFromRotation(e.R_w_b));
    t.v_w_b.push_back(e.v_w_b);
  }
  return t;
}

/// A smoother run over the dataset, with its outputs.
struct SmootherRun {
  std::unique_ptr<FactorGraphSmoother> smoother;
  legged::EstimateRecorder outputs;
};

inline SmootherRun runSmoother(const data::Dataset& ds, const SmootherOptions& o) {
  SmootherRun r;
  r.smoother = std::make_unique<FactorGraphSmoother>(ds.robot, mountOf(ds), o);
  r.outputs = record(*r.smoother, ds);
  return r;
}

}  // namespace proprio::smoother::test
