// The smoothers on short simulated logs: options, causal outputs at every sample, rejected
// samples, and a fixed-lag window longer than the log reproducing the batch solution.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/core/option_schema.hpp"
#include "smoother_sim_utils.hpp"

namespace proprio::smoother {
namespace {

using test::runSmoother;

const sim::SimResult& shortLog() {
  static const sim::SimResult r = [] {
    sim::SimOptions o;
    o.terrain = sim::Terrain::kRigid;
    o.duration_s = 3.0;
    o.seed = 3;
    return sim::simulate(o);
  }();
  return r;
}

TEST(SmootherOptions, DefaultsValidateAndBadFieldsThrow) {
  SmootherOptions o;
  EXPECT_NO_THROW(o.validate());
  o.keyframe_rate_hz = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  o = SmootherOptions{};
  o.window_s = 0.01;  // less than one keyframe interval
  EXPECT_THROW(o.validate(), InputError);
  o = SmootherOptions{};
  o.legodom.sigma_v.z() = -1.0;
  EXPECT_THROW(o.validate(), InputError);
  o = SmootherOptions{};
  o.soft_contact.consistency_sigma = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  o = SmootherOptions{};
  o.init.velocity.x() = std::nan("");
  EXPECT_THROW(o.validate(), InputError);
}

TEST(FixedLagSmoother, CausalOutputAtEverySampleAndCountsRejections) {
  const data::Dataset& ds = shortLog().dataset;
  SmootherOptions o;
  FactorGraphSmoother s(ds.robot, test::mountOf(ds), o);
  data::SensorPlayback pb(ds);
  legged::LeggedSample in(ds.robot->numJoints());
  legged::EstimateRecorder outputs;
  outputs.begin(s.layout());
  std::vector<double> t_in;
  int k = 0;
  while (pb.next(in)) {
    ASSERT_TRUE(s.update(in));
    t_in.push_back(in.t);
    // The output at t depends on samples up to t only: it is final when update() returns.
    EXPECT_EQ(s.estimate().t, in.t);
    outputs.write(s.estimate());
    if (++k == 500) {
      EXPECT_FALSE(s.update(in));  // same time again
      legged::LeggedSample bad = in;
      bad.gyro.x() = std::nan("");
      bad.t = in.t + 1e-4;
      EXPECT_FALSE(s.update(bad));
    }
  }
  s.finish(&outputs);
  ASSERT_EQ(outputs.size(), t_in.size());  // finish() writes nothing more for a causal smoother
  for (std::size_t i = 0; i < t_in.size(); ++i) ASSERT_EQ(outputs.estimates()[i].t, t_in[i]);
  EXPECT_EQ(s.stats().rejected_samples, 2);
  EXPECT_EQ(s.rejectedMeasurements(), 2);
  EXPECT_EQ(s.stats().keyframes, 61);  // 3 s at 20 Hz, plus the first
  EXPECT_GT(s.graph().marginalizations(), 30);
  // Covariance is reported and positive.
  const legged::LeggedEstimate& last = outputs.estimates().back();
  for (const Vec3& v : {last.var_theta, last.var_p, last.var_v, last.var_gyro_bias, last.var_acc_bias})
    EXPECT_GT(v.minCoeff(), 0.0);
  // A sane estimate: the robot trots in place, so it stays within centimetres of the start.
  const auto& gt = shortLog().truth;
  const Vec3 d = (last.p_w_b - outputs.estimates().front().p_w_b) - (gt.p_w_b.back() - gt.p_w_b.front());
  EXPECT_LT(d.norm(), 0.05);
}

TEST(FixedLagSmoother, WindowLongerThanTheLogEqualsBatch) {
  const data::Dataset& ds = shortLog().dataset;
  SmootherOptions o;
  o.window_s = 100.0;                // never marginalizes
  o.soft_contact.soft = false;       // weights that do not depend on the estimate
  o.solver.max_iterations = 50;      // converge at every keyframe
  o.solver.batch_max_iterations = 50;
  o.solver.batch_reweight_passes = 0;
  o.reintegrate_gyro_bias = 1e3;     // the same linearisation points in both
  o.reintegrate_acc_bias = 1e3;
  const auto fl = runSmoother(ds, o);
  o.mode = Mode::kBatch;
  const auto b = runSmoother(ds, o);
  EXPECT_EQ(fl.smoother->graph().marginalizations(), 0);
  EXPECT_EQ(b.outputs.size(), fl.outputs.size());  // batch writes every sample at finish()
  const auto kf = fl.smoother->keyframes(), kb = b.smoother->keyframes();
  ASSERT_GE(kb.size(), kf.size());
  double max_dp = 0.0, max_dth = 0.0, max_dv = 0.0;
  for (std::size_t i = 0; i < kf.size(); ++i) {
    ASSERT_EQ(kf[i].t, kb[i].t);
    max_dp = std::max(max_dp, (kf[i].x.p_w_b - kb[i].x.p_w_b).norm());
    max_dv = std::max(max_dv, (kf[i].x.v_w_b - kb[i].x.v_w_b).norm());
    max_dth = std::max(max_dth, rotationAngleBetween(kf[i].x.R_w_b, kb[i].x.R_w_b));
  }
  EXPECT_LT(max_dp, 1e-6);
  EXPECT_LT(max_dv, 1e-6);
  EXPECT_LT(max_dth, 1e-6);
}

}  // namespace
}  // namespace proprio::smoother

namespace proprio::smoother {
namespace {

TEST(SmootherOptionsYaml, EveryKeyRoundTripsAndBadKeysCarryTheirPosition) {
  SmootherOptions o;
  const std::string defaults = smootherOptionsToYaml(o);
  // Every field has a documented key, including the shared models' (gravity, contact, init).
  const std::vector<std::string> keys = config::optionKeys(smootherOptionsSchema(o));
  for (const char* k : {"gravity_w", "imu.lever_arm", "imu.domega_cutoff_hz", "contact.epsilon_fraction",
                        "contact.hysteresis_n", "contact.consistency_sigma", "init.attitude", "init.rpy",
                        "init.gyro_bias", "legodom.loss", "solver.batch_reweight_passes"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k;
  // Every line (field or section) carries its documentation.
  std::istringstream lines(defaults);
  std::size_t n_lines = 0;
  for (std::string line; std::getline(lines, line); ++n_lines)
    EXPECT_NE(line.find("  # "), std::string::npos) << line;
  EXPECT_GT(n_lines, keys.size());
  // Changed values survive print -> read -> print, bit for bit.
  o.keyframe_rate_hz = 25.0;
  o.gravity_w = Vec3(0.1, 0.0, -9.7);
  o.init.attitude = legged::InitialAttitude::kRollPitchYaw;
  o.init.rpy = Vec3(0.1, -0.2, 1.0 / 3.0);
  o.legodom.loss = factors::RobustLoss::kHuber;
  o.contact.epsilon_n = 80.5;
  o.soft_contact.soft = false;
  o.solver.max_iterations = 3;
  const std::string text = smootherOptionsToYaml(o);
  const SmootherOptions back = smootherOptionsFromYaml(YAML::Load(text), "s.yaml", Mode::kFixedLag);
  EXPECT_EQ(smootherOptionsToYaml(back), text);
  EXPECT_EQ(back.init.rpy.z(), 1.0 / 3.0);
  EXPECT_EQ(back.legodom.loss, factors::RobustLoss::kHuber);
  EXPECT_EQ(smootherOptionsToYaml(smootherOptionsFromYaml(YAML::Node(), "x", Mode::kBatch)), defaults);
  const auto expectError = [](const std::string& yaml, ErrorKind kind, int line, int column, const std::string& what) {
    try {
      smootherOptionsFromYaml(YAML::Load(yaml), "s.yaml", Mode::kFixedLag);
      ADD_FAILURE() << "no error for: " << yaml;
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), kind) << e.what();
      EXPECT_EQ(e.file(), "s.yaml");
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.column(), column) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError("solver:\n  max_iteration: 2\n", ErrorKind::kBadValue, 2, 3, "unknown key 'smoother.solver.max_iteration'");
  expectError("legodom:\n  loss: tukey\n", ErrorKind::kBadValue, 2, 9, "expected one of none, huber, cauchy");
  expectError("contact:\n  epsilon_fraction: -1\n", ErrorKind::kBadOption, 1, 1, "epsilon_fraction");
  expectError("gravity_w: [0, 0]\n", ErrorKind::kBadValue, 1, 12, "expected a list of 3 numbers");
}

}  // namespace
}  // namespace proprio::smoother
