#include "proprio/legged/compliance.hpp"

#include <algorithm>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void ComplianceOptions::validate() const {
  if (!(std::isfinite(exponent) && exponent >= 1.0 && exponent <= 3.0))
    throw InputError(ErrorKind::kBadOption, "terrain", 0, 0, "exponent must be in [1, 3]");
}

namespace {
/// d^e for d > 0, without std::pow for the exponents the laws use (0, 0.5, 1, 1.5, 2, -1.5, ...).
double power(double d, double e) {
  if (e == 0.0) return 1.0;
  if (e == 1.0) return d;
  if (e == 2.0) return d * d;
  if (e == 0.5) return std::sqrt(d);
  if (e == 1.5) return d * std::sqrt(d);
  if (e == -1.0) return 1.0 / d;
  if (e == -1.5) return 1.0 / (d * std::sqrt(d));
  if (e == -2.0) return 1.0 / (d * d);
  return std::pow(d, e);
}

/// The step's equation divided by d^m (for d > 0), strictly increasing in d since n >= m:
///   h(d) = c (d - d_prev) / dt + k d^(n-m) - F d^(-m),
/// and its derivative.
struct Residual {
  double h, dh;
};
Residual residual(double d, double d_prev, double F, double dt, double k, double c, double n, double m) {
  const double e = n - m;
  const double de = power(d, e);
  const double de1 = e == 0.0 ? 0.0 : e * power(d, e - 1.0);
  const double dmi = power(d, -m);
  return {c * (d - d_prev) / dt + k * de - F * dmi, c / dt + k * de1 + (m == 0.0 ? 0.0 : m * F * dmi / d)};
}
}  // namespace

SinkageState sinkageStep(const SinkageState& prev, double force_n, double dt, const ComplianceParams& theta,
                         const ComplianceOptions& options) {
  const double F = std::max(force_n, 0.0);
  const double k = theta.k(), c = theta.c(), n = options.n(), m = options.m();
  const double dp = std::max(prev.d, 0.0);
  const double e = n - m;
  double d = 0.0;
  if (e == 0.0 && !(F > 0.0)) {
    // Hunt-Crossley unloaded: c ḋ = -k, the surface recovers at k / c until it is back.
    d = std::max(dp - k * dt / c, 0.0);
    if (!(d > 0.0)) return SinkageState{};
  } else if (e == 1.0 && m == 0.0) {
    // Kelvin-Voigt: linear, c (d - d_prev)/dt + k d = F.
    d = (F + c * dp / dt) / (k + c / dt);
    if (!(d > 0.0)) return SinkageState{};
  } else {
    // h(0+) < 0 (F > 0, or F = 0 with e > 0 and d_prev > 0) and h increases: one root. Newton
    // from the previous sinkage (the root moves little per sample) while it stays inside the
    // bracket it keeps up; bisection where it would leave it.
    if (!(F > 0.0) && !(dp > 0.0)) return SinkageState{};
    double lo = 0.0, hi = 0.0;  // hi = 0: no upper bound known yet
    d = dp > 0.0 ? dp : std::cbrt(F / k);
    for (int it = 0; it < 100; ++it) {
      const Residual r = residual(d, dp, F, dt, k, c, n, m);
      if (r.h > 0.0)
        hi = d;
      else
        lo = d;
      const double step = r.h / r.dh;
      if (std::abs(step) <= 1e-15 + 1e-14 * d) {  // converged (h = 0 included)
        d -= step;
        break;
      }
      double next = d - step;
      if (!(next > lo) || (hi > 0.0 && !(next < hi))) next = hi > 0.0 ? 0.5 * (lo + hi) : 2.0 * d;
      d = next;
    }
  }
  SinkageState out;
  out.d = d;
  const Residual r = residual(d, dp, F, dt, k, c, n, m);
  const double h_logk = k * power(d, e);
  const double h_logc = c * (d - dp) / dt;
  const double h_dprev = prev.d > 0.0 ? -c / dt : 0.0;
  out.dd_dlogk = -(h_logk + h_dprev * prev.dd_dlogk) / r.dh;
  out.dd_dlogc = -(h_logc + h_dprev * prev.dd_dlogc) / r.dh;
  return out;
}

SinkagePartials sinkagePartials(double d_prev, double force_n, double dt, const ComplianceParams& theta,
                                const ComplianceOptions& options) {
  // sinkageStep's sensitivities with the previous ones set to zero are the partials in theta; with
  // ∂d_prev/∂log k = 1 (and ∂/∂log c = 0) they add ∂g/∂d_prev.
  SinkageState prev;
  prev.d = d_prev;
  const SinkageState a = sinkageStep(prev, force_n, dt, theta, options);
  SinkagePartials out;
  out.d = a.d;
  out.dd_dlogk = a.dd_dlogk;
  out.dd_dlogc = a.dd_dlogc;
  if (d_prev > 0.0 && a.d > 0.0) {
    prev.dd_dlogk = 1.0;
    out.dd_ddprev = sinkageStep(prev, force_n, dt, theta, options).dd_dlogk - a.dd_dlogk;
  }
  return out;
}

SinkageState staticSinkage(double force_n, const ComplianceParams& theta, const ComplianceOptions& options) {
  SinkageState s;
  const double F = std::max(force_n, 0.0);
  if (!(F > 0.0)) return s;
  const double n = options.n();
  s.d = n == 1.0 ? F / theta.k() : (n == 1.5 ? std::cbrt(F / theta.k()) * std::cbrt(F / theta.k()) : std::pow(F / theta.k(), 1.0 / n));
  s.dd_dlogk = -s.d / n;
  return s;
}

double secantStiffness(double force_n, const ComplianceParams& theta, const ComplianceOptions& options) {
  const SinkageState s = staticSinkage(force_n, theta, options);
  return s.d > 0.0 ? force_n / s.d : theta.k();
}

}  // namespace proprio::legged
