// Shared by the smoother tests: run the filter and the smoothers over a simulated log through
// their streaming APIs (the same loop as `proprio run`) and evaluate them with proprio::eval.
#pragma once

#include "proprio/datasets/io.hpp"
#include "proprio/eval/evaluate.hpp"
#include "proprio/sim/simulator.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::smoother::test {

inline filter::FilterInput inputOf(const data::SensorFrame& fr) {
  return filter::FilterInput{fr.t, fr.gyro, fr.acc, {fr.q.data(), fr.q.size()}, {fr.qd.data(), fr.qd.size()},
                             {fr.tau.data(), fr.tau.size()}, nullptr};
}

inline ImuExtrinsics mountOf(const data::Dataset& ds) {
  ImuExtrinsics m;
  m.R_b_imu = ds.meta.R_b_imu;
  m.p_b_imu = ds.meta.p_b_imu;
  return m;
}

inline data::Trajectory runFilter(const data::Dataset& ds) {
  filter::ProprioFilter f(ds.robot, mountOf(ds), filter::FilterOptions{});
  data::Trajectory t;
  t.estimator = "filter";
  data::SensorPlayback pb(ds);
  data::SensorFrame fr;
  while (pb.next(fr)) {
    if (!f.update(inputOf(fr))) continue;
    t.t.push_back(fr.t);
    t.p_w_b.push_back(f.position());
    t.q_w_b.push_back(quaternionFromRotation(f.rotation()));
    t.v_w_b.push_back(f.velocity());
  }
  return t;
}

inline data::Trajectory toTrajectory(const std::vector<SmootherEstimate>& est, const std::string& name) {
  data::Trajectory t;
  t.estimator = name;
  for (const auto& e : est) {
    t.t.push_back(e.t);
    t.p_w_b.push_back(e.x.p_w_b);
    t.q_w_b.push_back(quaternionFromRotation(e.x.R_w_b));
    t.v_w_b.push_back(e.x.v_w_b);
  }
  return t;
}

inline std::unique_ptr<FactorGraphSmoother> runSmoother(const data::Dataset& ds, const SmootherOptions& o) {
  auto s = std::make_unique<FactorGraphSmoother>(ds.robot, mountOf(ds), o);
  data::SensorPlayback pb(ds);
  data::SensorFrame fr;
  while (pb.next(fr)) s->update(inputOf(fr));
  s->finish();
  return s;
}

}  // namespace proprio::smoother::test
