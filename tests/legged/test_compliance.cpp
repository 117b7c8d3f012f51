// The compliance law on hand-computed cases, its steady states and recovery, and its sensitivities
// against central differences over a whole stance.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/legged/compliance.hpp"

namespace proprio::legged {
namespace {

ComplianceParams params(double k, double c) {
  ComplianceParams p;
  p.log_k = std::log(k);
  p.log_c = std::log(c);
  return p;
}

TEST(Compliance, KelvinVoigtStepIsTheImplicitEulerClosedForm) {
  ComplianceOptions kv;
  kv.law = ComplianceLaw::kKelvinVoigt;
  // k = 5000 N/m, c = 200 N s/m, dt = 1 ms, d_prev = 10 mm, F = 120 N:
  //   d = (F + c d_prev / dt) / (k + c / dt) = (120 + 2000) / (5000 + 200000) = 2120 / 205000.
  SinkageState prev;
  prev.d = 0.01;
  const SinkageState s = sinkageStep(prev, 120.0, 1e-3, params(5000.0, 200.0), kv);
  EXPECT_NEAR(s.d, 2120.0 / 205000.0, 1e-15);
  // Under a constant load it settles at F / k; the step response has the time constant c / k.
  SinkageState x;
  double t = 0.0;
  while (t < 0.04 - 1e-12) {
    x = sinkageStep(x, 120.0, 1e-4, params(5000.0, 200.0), kv);
    t += 1e-4;
  }
  EXPECT_NEAR(x.d, 0.024 * (1.0 - std::exp(-1.0)), 0.024 * 3e-3);  // t = c / k = 0.04 s
  for (int i = 0; i < 20000; ++i) x = sinkageStep(x, 120.0, 1e-3, params(5000.0, 200.0), kv);
  EXPECT_NEAR(x.d, 120.0 / 5000.0, 1e-12);
  EXPECT_NEAR(secantStiffness(300.0, params(5000.0, 200.0), kv), 5000.0, 1e-9);
}

TEST(Compliance, HuntCrossleyStaticSinkageAndLinearRecovery) {
  ComplianceOptions hc;  // n = 1.5
  const ComplianceParams th = params(2e4, 3e3);
  // Static: F = k d^n -> d = (F / k)^(2/3); 400 N: (0.02)^(2/3) = 0.0736806...
  EXPECT_NEAR(staticSinkage(400.0, th, hc).d, std::pow(0.02, 2.0 / 3.0), 1e-15);
  SinkageState x;
  for (int i = 0; i < 5000; ++i) x = sinkageStep(x, 400.0, 1e-3, th, hc);
  EXPECT_NEAR(x.d, std::pow(0.02, 2.0 / 3.0), 1e-9);
  // Secant stiffness at 400 N: 400 / 0.07368 = 5428.8 N/m.
  EXPECT_NEAR(secantStiffness(400.0, th, hc), 400.0 / std::pow(0.02, 2.0 / 3.0), 1e-9);
  // Unloaded: c d^n ḋ = -k d^n, the sinkage recovers at k / c = 6.67 m/s... per step k dt / c.
  const SinkageState after = sinkageStep(x, 0.0, 1e-3, th, hc);
  EXPECT_NEAR(after.d, x.d - 2e4 * 1e-3 / 3e3, 1e-15);
  SinkageState gone = after;
  for (int i = 0; i < 20; ++i) gone = sinkageStep(gone, 0.0, 1e-3, th, hc);
  EXPECT_EQ(gone.d, 0.0);
  EXPECT_EQ(gone.dd_dlogk, 0.0);
  // No force jump at touchdown: a small force gives a small sinkage rate.
  const SinkageState first = sinkageStep(SinkageState{}, 1.0, 1e-3, th, hc);
  EXPECT_GT(first.d, 0.0);
  EXPECT_LT(first.d, 2e-3);
  ComplianceOptions bad;
  bad.exponent = 0.5;
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(Compliance, SensitivitiesMatchCentralDifferencesOverAStance) {
  // A stance-like load: up to 600 N and back in 0.45 s, then 0.1 s unloaded.
  std::vector<double> F;
  for (int i = 0; i < 550; ++i) {
    const double t = 1e-3 * i;
    F.push_back(t < 0.45 ? 600.0 * std::pow(std::sin(M_PI * t / 0.45), 2) : 0.0);
  }
  for (ComplianceLaw law : {ComplianceLaw::kKelvinVoigt, ComplianceLaw::kHuntCrossley}) {
    ComplianceOptions o;
    o.law = law;
    const ComplianceParams th = law == ComplianceLaw::kKelvinVoigt ? params(5000.0, 250.0) : params(1.7e4, 2e4);
    const auto run = [&](const ComplianceParams& p) {
      std::vector<SinkageState> out;
      SinkageState x;
      for (double f : F) out.push_back(x = sinkageStep(x, f, 1e-3, p, o));
      return out;
    };
    const auto base = run(th);
    const double h = 1e-6;
    ComplianceParams kp = th, km = th, cp = th, cm = th;
    kp.log_k += h;
    km.log_k -= h;
    cp.log_c += h;
    cm.log_c -= h;
    const auto rkp = run(kp), rkm = run(km), rcp = run(cp), rcm = run(cm);
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < F.size(); ++i) {
      const double nk = (rkp[i].d - rkm[i].d) / (2 * h), nc = (rcp[i].d - rcm[i].d) / (2 * h);
      worst = std::max({worst, std::abs(nk - base[i].dd_dlogk), std::abs(nc - base[i].dd_dlogc)});
      scale = std::max({scale, std::abs(nk), std::abs(nc)});
    }
    EXPECT_GT(scale, 1e-3) << "the sinkage really depends on the parameters";
    EXPECT_LT(worst, 1e-6 * scale) << (law == ComplianceLaw::kKelvinVoigt ? "Kelvin-Voigt" : "Hunt-Crossley");
    // Hysteresis: at the same force the unloading sinkage exceeds the loading one.
    EXPECT_GT(base[400].d, base[50].d) << "F(0.40 s) = F(0.05 s)";
  }
}

}  // namespace
}  // namespace proprio::legged
