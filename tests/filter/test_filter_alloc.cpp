// ProprioFilter::update, and reading its outputs after it, allocate nothing on the heap: the shared
// allocation counter (tests/common, which also sees Eigen's mallocs) around 2000 updates on a
// standing robot with all four legs loaded.
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "kinematic_motion.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::filter {
namespace {

TEST(ProprioFilterAlloc, UpdateDoesNotAllocate) {
  auto model = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ImuExtrinsics mount;
  mount.R_b_imu = rotationFromRollPitchYaw(M_PI, 0.0, M_PI / 4);
  mount.p_b_imu = Vec3(0.316, 0.0, 0.089);
  FilterOptions o;
  o.nlo.remove_legodom_acceleration = true;  // exercise every branch
  ProprioFilter f(model, mount, o);
  const Eigen::VectorXd q = test::nominalStance(*model);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(model->numJoints());
  Eigen::VectorXd tau(model->numJoints());
  LegWorkspace ws;
  const double load = model->totalMass() * kStandardGravity / 4.0;
  for (const auto& leg : model->legs()) {
    LegVector t(leg.dof);
    const LegVector zero = LegVector::Zero(leg.dof);
    BaseMotion base;
    base.f_b = Vec3(0, 0, kStandardGravity);
    const Vec3 F(0, 0, load);
    legInverseDynamics(leg, q.segment(leg.first_joint, leg.dof), zero, zero, base, ws, t, &F);
    tau.segment(leg.first_joint, leg.dof) = t;
  }
  legged::LeggedSample in;
  in.gyro = Vec3(1e-3, -2e-3, 5e-4);
  in.acc = mount.R_b_imu.transpose() * Vec3(0.01, 0.0, kStandardGravity);
  in.q = q;
  in.qd = qd;
  in.tau = tau;
  for (int k = 0; k < 10; ++k) {
    in.t = 1e-3 * k;
    ASSERT_TRUE(f.update(in));
  }
  double sink = 0.0;
  test::startCountingAllocations();
  for (int k = 10; k < 2010; ++k) {
    in.t = 1e-3 * k;
    in.qd[k % 12] = 0.01 * (k % 7);  // changing joint rates
    ASSERT_TRUE(f.update(in));
    // Every output a controller reads after an update.
    sink += f.position().sum() + f.velocity().sum() + f.rotation().sum() + f.gyroBiasImu().sum() +
            f.varPosition().sum() + f.varVelocity().sum() + f.varAttitude().sum() + f.varGyroBias().sum() +
            f.legOdometry().velocity().sum() + f.contacts().leg(0).force_norm;
    // ... and the whole estimate the sinks take.
    const legged::LeggedEstimate& e = f.estimate();
    sink += e.p_w_b.sum() + e.var_gyro_bias.sum() + e.legodom_v_w.sum() + e.legs[3].force_norm;
  }
  EXPECT_EQ(test::stopCountingAllocations(), 0);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(f.legOdometry().numStance(), 4);
  EXPECT_EQ(f.stats().samples, 2010);
}

// The terrain-aware variant: the diagonal pairs take turns carrying the robot (300 ms each, with
// 30 ms of four-leg support), so that stances open and close (touchdown: a foothold with its
// height prior; lift-off: into the terrain map) while the allocations are counted.
TEST(ProprioFilterAlloc, TerrainAwareUpdateDoesNotAllocate) {
  auto model = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ImuExtrinsics mount;
  mount.R_b_imu = rotationFromRollPitchYaw(M_PI, 0.0, M_PI / 4);
  mount.p_b_imu = Vec3(0.316, 0.0, 0.089);
  const FilterOptions o = FilterOptions::terrainAware();  // filter_terrain's defaults (inertia on)
  ProprioFilter f(model, mount, o);
  const Eigen::VectorXd q = test::nominalStance(*model);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(model->numJoints());
  // Torques per leg for "loaded" (half the weight) and "unloaded" (its own links only).
  std::vector<Eigen::VectorXd> loaded(4), unloaded(4);
  LegWorkspace ws;
  const double load = model->totalMass() * kStandardGravity / 2.0;
  for (int l = 0; l < 4; ++l) {
    const Leg& leg = model->leg(l);
    LegVector t(leg.dof);
    const LegVector zero = LegVector::Zero(leg.dof);
    BaseMotion base;
    base.f_b = Vec3(0, 0, kStandardGravity);
    const Vec3 F(0, 0, load);
    legInverseDynamics(leg, q.segment(leg.first_joint, leg.dof), zero, zero, base, ws, t, &F);
    loaded[static_cast<std::size_t>(l)] = t;
    legInverseDynamics(leg, q.segment(leg.first_joint, leg.dof), zero, zero, base, ws, t, nullptr);
    unloaded[static_cast<std::size_t>(l)] = t;
  }
  legged::LeggedSample in(model->numJoints());
  in.acc = mount.R_b_imu.transpose() * Vec3(0.0, 0.0, kStandardGravity);
  in.q = q;
  in.qd = qd;
  const auto torquesAt = [&](double t) {
    const double phase = std::fmod(t, 0.6);
    for (int l = 0; l < 4; ++l) {
      const bool pair_a = l == 0 || l == 3;  // LF + RH
      const bool on = pair_a ? phase < 0.33 : (phase >= 0.30 || phase < 0.03);
      in.tau.segment(model->leg(l).first_joint, 3) = on ? loaded[static_cast<std::size_t>(l)] : unloaded[static_cast<std::size_t>(l)];
    }
  };
  struct CountingSink final : legged::EstimateSink {
    long long stances = 0;
    void begin(const legged::EstimateLayout&) override {}
    void write(const legged::LeggedEstimate&) override {}
    void writeStance(const legged::StanceEstimate&) override { ++stances; }
  } sink_stances;
  for (int k = 0; k < 1300; ++k) {  // two full cycles first: the terrain map has footholds
    in.t = 1e-3 * k;
    torquesAt(in.t);
    ASSERT_TRUE(f.update(in));
    f.flushStances(sink_stances);
  }
  double sink = 0.0;
  test::startCountingAllocations();
  for (int k = 1300; k < 3700; ++k) {
    in.t = 1e-3 * k;
    torquesAt(in.t);
    ASSERT_TRUE(f.update(in));
    f.flushStances(sink_stances);
    const legged::LeggedEstimate& e = f.estimate();
    sink += e.p_w_b.sum() + e.var_p.sum() + e.legs[0].force_norm + (std::isfinite(e.legs[1].stiffness) ? 1.0 : 0.0);
  }
  EXPECT_EQ(test::stopCountingAllocations(), 0);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GE(sink_stances.stances, 20);                 // stances closed while counting
  EXPECT_GE(f.terrainKf()->heightPriors(), 10);       // and footholds tied to earlier ones
  EXPECT_LT(f.position().norm(), 0.01);                // a standing robot stays put
}

}  // namespace
}  // namespace proprio::filter
