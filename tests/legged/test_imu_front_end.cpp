// The shared IMU front end and soft-contact model: the low-pass gain, the angular acceleration of
// a known gyro signal, the lever arm, the initial tilt and the soft weights.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "proprio/core/error.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/soft_contact.hpp"

namespace proprio::legged {
namespace {

TEST(ImuFrontEnd, LowPassGainIsTheExactFirstOrderStepResponse) {
  // y' = 2 pi f (u - y): after dt from y = 0 with u = 1, y = 1 - exp(-2 pi f dt).
  EXPECT_DOUBLE_EQ(lowPassGain(30.0, 1e-3), 1.0 - std::exp(-2.0 * std::numbers::pi * 30.0 * 1e-3));
  EXPECT_NEAR(lowPassGain(1.0, 1e3), 1.0, 1e-15);
  EXPECT_NEAR(lowPassGain(1e-6, 1e-3), 2.0 * std::numbers::pi * 1e-9, 1e-15);
}

TEST(ImuFrontEnd, AngularAccelerationOfAConstantlyAcceleratingGyroConverges) {
  ImuExtrinsics mount;
  mount.R_b_imu = rotationFromRollPitchYaw(std::numbers::pi, 0.0, std::numbers::pi / 4);
  mount.p_b_imu = Vec3(0.316, 0.0, 0.089);
  ImuFrontEnd fe(mount, ImuFrontEndOptions{});
  const Vec3 alpha_imu(0.3, -0.2, 0.5);  // [rad/s^2] in the IMU frame
  const Vec3 bias(0.01, 0.02, -0.03);     // a constant bias cancels in the difference
  fe.reset(bias);
  for (int k = 1; k <= 500; ++k) fe.update(bias + alpha_imu * (1e-3 * k), 1e-3);
  EXPECT_LT((fe.angularAcceleration() - mount.R_b_imu * alpha_imu).norm(), 1e-9);
  // The lever arm: f_b = R acc - domega x p - omega x (omega x p).
  const Vec3 acc(0.1, 0.2, 9.7), omega_b(0.4, -0.3, 0.2);
  EXPECT_LT((fe.specificForce(acc, omega_b) - baseSpecificForce(mount, acc, omega_b, fe.angularAcceleration())).norm(),
            1e-15);
  ImuFrontEndOptions no_lever;
  no_lever.lever_arm = false;
  const ImuFrontEnd plain(mount, no_lever);
  EXPECT_LT((plain.specificForce(acc, omega_b) - mount.R_b_imu * acc).norm(), 1e-15);
  no_lever.domega_cutoff_hz = 0.0;
  EXPECT_THROW(no_lever.validate(), InputError);
}

TEST(InitialState, TiltFromTheSpecificForceAndFromRollPitchYaw) {
  const Vec3 up(0.0, 0.0, 1.0);
  const Mat3 R_true = rotationFromRollPitchYaw(0.2, -0.3, 0.0);
  const Vec3 f_b = R_true.transpose() * (9.81 * up);  // at rest the accelerometer reads the reaction
  const Mat3 R = tiltFromSpecificForce(f_b, up);
  EXPECT_LT((R * f_b.normalized() - up).norm(), 1e-12);
  const Vec3 rpy = rollPitchYawFromRotation(R);
  EXPECT_NEAR(rpy.x(), 0.2, 1e-3);
  EXPECT_NEAR(rpy.y(), -0.3, 1e-3);
  EXPECT_LT((tiltFromSpecificForce(Vec3::Zero(), up) - Mat3::Identity()).norm(), 0.0 + 1e-300);
  InitialStateOptions o;
  o.attitude = InitialAttitude::kRollPitchYaw;
  o.rpy = Vec3(0.1, 0.2, 0.3);
  EXPECT_LT((initialAttitude(o, f_b, up) - rotationFromRollPitchYaw(0.1, 0.2, 0.3)).norm(), 1e-15);
  o.position.x() = std::nan("");
  EXPECT_THROW(o.validate(), InputError);
}

TEST(SoftContact, BinaryAndSoftWeightsAboutTheDetectorThreshold) {
  SoftContactOptions o;
  const double eps = 73.0;
  o.soft = false;
  EXPECT_EQ(forceContactProbability(eps + 1.0, eps, o), 1.0);
  EXPECT_EQ(forceContactProbability(eps - 1.0, eps, o), 0.0);
  EXPECT_EQ(consistencyProbability(10.0, o), 1.0);
  o.soft = true;
  EXPECT_NEAR(forceContactProbability(eps, eps, o), 0.5, 1e-12);
  EXPECT_GT(forceContactProbability(300.0, eps, o), 0.999);
  EXPECT_LT(forceContactProbability(0.0, eps, o), 0.01);
  EXPECT_NEAR(consistencyProbability(o.consistency_sigma, o), std::exp(-0.5), 1e-12);
  o.use_consistency = false;
  EXPECT_EQ(consistencyProbability(10.0, o), 1.0);
  const Vec3 v[] = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(5, 5, 5)};
  const double w[] = {0.5, 0.25, 0.0};
  const auto c = combineLegVelocities(v, w);
  EXPECT_LT((c.v_b - Vec3(2.0 / 3.0, 1.0 / 3.0, 0.0)).norm(), 1e-12);
  EXPECT_EQ(c.weight, 0.5);
  o.force_scale = 0.0;
  EXPECT_THROW(o.validate(), InputError);
}

}  // namespace
}  // namespace proprio::legged
