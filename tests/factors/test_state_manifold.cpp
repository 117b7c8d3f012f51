// The state manifold, its attitude part (QuaternionManifold) and the vector manifold: Ceres' manifold invariants on random points, plus
// the two extra operations (Jacobian lifting, d Minus / d first argument) against numbers.
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <random>

#include "factor_test_utils.hpp"
#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {
namespace {

using test::randomState;
using test::randomVec;

Eigen::VectorXd packed(const NavBiasState& s) {
  Eigen::VectorXd x(kStateSize);
  packState(s, x.data());
  return x;
}

TEST(StateManifold, CeresInvariantsOnRandomPoints) {
  using namespace ceres;  // the invariant macro names Ceres' matchers unqualified
  std::mt19937 rng(7);
  const StateManifold m;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd x = packed(randomState(rng));
    const Eigen::VectorXd y = packed(randomState(rng));
    Eigen::VectorXd delta(kTangentSize);
    delta << randomVec(rng, 0.5), randomVec(rng, 1.0), randomVec(rng, 1.0), randomVec(rng, 0.01), randomVec(rng, 0.1);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, x, delta, y, 1e-9);
  }
}

TEST(StateManifold, PlusIsRightPerturbationAndMinusInvertsIt) {
  std::mt19937 rng(8);
  const StateManifold m;
  const NavBiasState s = randomState(rng);
  const Eigen::VectorXd x = packed(s);
  TangentVector d;
  d << randomVec(rng, 0.4), randomVec(rng, 1.0), randomVec(rng, 1.0), randomVec(rng, 0.01), randomVec(rng, 0.1);
  Eigen::VectorXd xp(kStateSize);
  m.Plus(x.data(), d.data(), xp.data());
  const NavBiasState sp = unpackState(xp.data());
  EXPECT_LT((sp.R_w_b - s.R_w_b * expSO3(d.segment<3>(kDTheta))).norm(), 1e-12);
  EXPECT_LT((sp.p_w_b - s.p_w_b - d.segment<3>(kDP)).norm(), 1e-12);
  EXPECT_LT((sp.v_w_b - s.v_w_b - d.segment<3>(kDV)).norm(), 1e-12);
  EXPECT_LT((sp.b_a - s.b_a - d.segment<3>(kDBa)).norm(), 1e-12);
  TangentVector back;
  m.Minus(xp.data(), x.data(), back.data());
  EXPECT_LT((back - d).norm(), 1e-11);
}

TEST(StateManifold, LiftedJacobianTimesPlusJacobianIsTheTangentJacobian) {
  std::mt19937 rng(9);
  const StateManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = packed(randomState(rng));
    const RowMajorMatrix Jt = RowMajorMatrix::Random(7, kTangentSize);
    RowMajorMatrix Ja(7, kStateSize), P(kStateSize, kTangentSize);
    m.liftJacobian(x.data(), Jt.data(), 7, Ja.data());
    m.PlusJacobian(x.data(), P.data());
    EXPECT_LT((Ja * P - Jt).norm(), 1e-12);
  }
}

TEST(StateManifold, MinusJacobianWrtFirstMatchesCentralDifferences) {
  std::mt19937 rng(10);
  const StateManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd x = packed(randomState(rng));
    const Eigen::VectorXd y = packed(randomState(rng));
    RowMajorMatrix D(kTangentSize, kTangentSize);
    m.minusJacobianWrtFirst(y.data(), x.data(), D.data());
    RowMajorMatrix N(kTangentSize, kTangentSize);
    const double h = 1e-6;
    for (int c = 0; c < kTangentSize; ++c) {
      TangentVector e = TangentVector::Zero();
      Eigen::VectorXd yp(kStateSize), ym(kStateSize);
      TangentVector dp, dm;
      e[c] = h;
      m.Plus(y.data(), e.data(), yp.data());
      e[c] = -h;
      m.Plus(y.data(), e.data(), ym.data());
      m.Minus(yp.data(), x.data(), dp.data());
      m.Minus(ym.data(), x.data(), dm.data());
      N.col(c) = (dp - dm) / (2 * h);
    }
    EXPECT_LT((N - D).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(QuaternionManifold, CeresInvariantsAndAgreementWithTheStateManifold) {
  using namespace ceres;
  std::mt19937 rng(12);
  const QuaternionManifold m;
  const StateManifold sm;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd xs = packed(randomState(rng)), ys = packed(randomState(rng));
    const Eigen::VectorXd x = xs.head<4>(), y = ys.head<4>();
    const Eigen::VectorXd delta = randomVec(rng, 0.5);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, x, delta, y, 1e-9);
    // The attitude part of StateManifold: Plus, Minus, lift and d Minus / d first argument.
    TangentVector ds = TangentVector::Zero();
    ds.head<3>() = delta;
    Eigen::VectorXd xps(kStateSize), xp(4);
    sm.Plus(xs.data(), ds.data(), xps.data());
    m.Plus(x.data(), delta.data(), xp.data());
    EXPECT_LT((xp - xps.head<4>()).norm(), 1e-15);
    TangentVector dms;
    Vec3 dm;
    sm.Minus(ys.data(), xs.data(), dms.data());
    m.Minus(y.data(), x.data(), dm.data());
    EXPECT_LT((dm - dms.head<3>()).norm(), 1e-15);
    const RowMajorMatrix Jt = RowMajorMatrix::Random(7, 3);
    RowMajorMatrix Ja(7, 4), P(4, 3);
    m.liftJacobian(x.data(), Jt.data(), 7, Ja.data());
    m.PlusJacobian(x.data(), P.data());
    EXPECT_LT((Ja * P - Jt).norm(), 1e-12);
    RowMajorMatrix Ds(kTangentSize, kTangentSize), D(3, 3);
    sm.minusJacobianWrtFirst(ys.data(), xs.data(), Ds.data());
    m.minusJacobianWrtFirst(y.data(), x.data(), D.data());
    EXPECT_LT((D - Ds.topLeftCorner<3, 3>()).norm(), 1e-15);
  }
}

TEST(VectorManifold, CeresInvariants) {
  using namespace ceres;
  std::mt19937 rng(11);
  const VectorManifold m(4);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd x = Eigen::VectorXd::Random(4), y = Eigen::VectorXd::Random(4), d = Eigen::VectorXd::Random(4);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, x, d, y, 1e-12);
  }
}

}  // namespace
}  // namespace proprio::factors
