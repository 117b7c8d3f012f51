// Metrics of one run against ground truth; definitions in docs/evaluation.md.
#include "proprio/eval/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>

#include "proprio/core/error.hpp"
#include "proprio/eval/alignment.hpp"
#include "proprio/eval/association.hpp"

namespace proprio::eval {

using nlohmann::json;

namespace {

constexpr double kRadToDeg = 57.29577951308232;
constexpr double kInf = std::numeric_limits<double>::infinity();
/// 95 % quantile of the chi-square distribution with 3 degrees of freedom.
constexpr double kChi2Dof3P95 = 7.814727903251178;
constexpr double kPi = 3.14159265358979323846;

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json vec(const Vec3& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); }
json vec(const Vec3& v, bool valid) { return valid ? vec(v) : json(nullptr); }

double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// "1" for 1.0, "0.5" for 0.5: the window in a metric name.
std::string shortNumber(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

/// A time interval [a, b) of one metric set.
struct TimeSpan {
  double a = -kInf;
  double b = kInf;
};
using SpanSet = std::vector<TimeSpan>;

bool inSet(const SpanSet& set, double t) {
  return std::any_of(set.begin(), set.end(), [t](const TimeSpan& s) { return t >= s.a && t < s.b; });
}

/// Index range [begin, end) of the associated samples inside a span.
struct IndexRange {
  std::size_t begin = 0, end = 0;
  std::size_t size() const { return end - begin; }
};

/// Everything computed once over the associated samples; metric sets only pick index ranges.
struct Prepared {
  const AssociatedTrajectory& a;
  std::vector<Vec3> drift;      ///< S_start(p_est) - p_gt [m]
  std::vector<Vec3> v_err;      ///< R_start v_est - v_gt [m/s]
  std::vector<double> yaw_err;  ///< unwrapped yaw(S_start R_est) - yaw(R_gt) [rad]
  std::vector<double> roll_err, pitch_err;  ///< wrapped [rad]
  std::vector<Vec3> e_yt, e_se3, e_sim3;    ///< position errors under the full-span alignments [m]
  std::vector<double> path;     ///< cumulative ground-truth path length [m]
  std::vector<double> nees_p, nees_v;  ///< NaN where unavailable
  bool have_var_p = false, have_var_v = false;
  bool with_sim3 = false;
  std::size_t nees_p_rejected = 0, nees_v_rejected = 0;

  explicit Prepared(const AssociatedTrajectory& assoc) : a(assoc) {}

  std::vector<IndexRange> ranges(const SpanSet& set) const {
    std::vector<IndexRange> out;
    for (const auto& s : set) {
      IndexRange r;
      r.begin = static_cast<std::size_t>(std::lower_bound(a.t.begin(), a.t.end(), s.a) - a.t.begin());
      r.end = static_cast<std::size_t>(std::lower_bound(a.t.begin(), a.t.end(), s.b) - a.t.begin());
      if (r.end > r.begin) out.push_back(r);
    }
    return out;
  }
};

/// Ground-truth path length at every associated sample: key points every `step` seconds, each the
/// mean time and mean position of the samples within +-step/2 of its nominal time; the length of
/// the polyline through them, interpolated linearly in time between key points (held before the
/// first and after the last).
std::vector<double> cumulativePath(const AssociatedTrajectory& a, double step) {
  const std::size_t n = a.size();
  std::vector<double> path(n, 0.0);
  if (n == 0) return path;
  std::vector<double> key_t, key_len;
  Vec3 prev = Vec3::Zero();
  const double t0 = a.t.front();
  std::size_t i = 0;
  for (long m = 0; i < n; ++m) {
    const double hi = t0 + (static_cast<double>(m) + 0.5) * step;
    Vec3 sum_p = Vec3::Zero();
    double sum_t = 0.0;
    std::size_t count = 0;
    for (; i < n && a.t[i] < hi; ++i, ++count) {
      sum_p += a.p_gt[i];
      sum_t += a.t[i];
    }
    if (count == 0) continue;
    const Vec3 p = sum_p / static_cast<double>(count);
    key_len.push_back(key_t.empty() ? 0.0 : key_len.back() + (p - prev).norm());
    key_t.push_back(sum_t / static_cast<double>(count));
    prev = p;
  }
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = a.t[k];
    while (m + 1 < key_t.size() && key_t[m + 1] <= t) ++m;
    if (t <= key_t.front() || m + 1 >= key_t.size()) {
      path[k] = t <= key_t.front() ? 0.0 : key_len.back();
    } else {
      const double u = (t - key_t[m]) / (key_t[m + 1] - key_t[m]);
      path[k] = key_len[m] + u * (key_len[m + 1] - key_len[m]);
    }
  }
  return path;
}

/// Slope of y against t pooled over ranges (a separate intercept per range):
///   sum_k sum_i (t_i - tbar_k)(y_i - ybar_k) / sum_k sum_i (t_i - tbar_k)^2.
template <class Get>
double pooledSlope(const std::vector<IndexRange>& ranges, const std::vector<double>& t, Get y) {
  double num_ = 0.0, den = 0.0;
  for (const auto& r : ranges) {
    if (r.size() < 2) continue;
    double tm = 0.0, ym = 0.0;
    for (std::size_t i = r.begin; i < r.end; ++i) {
      tm += t[i];
      ym += y(i);
    }
    tm /= static_cast<double>(r.size());
    ym /= static_cast<double>(r.size());
    for (std::size_t i = r.begin; i < r.end; ++i) {
      num_ += (t[i] - tm) * (y(i) - ym);
      den += (t[i] - tm) * (t[i] - tm);
    }
  }
  return den > 0.0 ? num_ / den : std::numeric_limits<double>::quiet_NaN();
}

double rmsOf(const std::vector<IndexRange>& ranges, const std::vector<Vec3>& e) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& r : ranges)
    for (std::size_t i = r.begin; i < r.end; ++i) {
      sum += e[i].squaredNorm();
      ++n;
    }
  return n ? std::sqrt(sum / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
}

/// Relative pose error over pairs (i, j) inside one range, j the first sample with
/// key(j) - key(i) >= window. Translation error |d_est - d_gt| with d = R_i^T (p_j - p_i) in each
/// trajectory's own base frame at i; rotation error angle((R_gt_i^T R_gt_j)^T R_est_i^T R_est_j).
struct RpeResult {
  double trans_rmse = std::numeric_limits<double>::quiet_NaN();
  double rot_rmse_deg = std::numeric_limits<double>::quiet_NaN();
  double pct_mean = std::numeric_limits<double>::quiet_NaN();  ///< trans error / true path length * 100
  std::size_t pairs = 0;
};

RpeResult rpe(const Prepared& P, const std::vector<IndexRange>& ranges, const std::vector<double>& key, double window,
              bool with_pct) {
  const auto& a = P.a;
  double st = 0.0, sr = 0.0, sp = 0.0;
  std::size_t n = 0;
  for (const auto& r : ranges) {
    std::size_t j = r.begin;
    for (std::size_t i = r.begin; i < r.end; ++i) {
      if (j < i) j = i;
      while (j < r.end && key[j] - key[i] < window - 1e-9) ++j;
      if (j >= r.end) break;
      const Mat3 Rg_i = a.q_gt[i].toRotationMatrix(), Rg_j = a.q_gt[j].toRotationMatrix();
      const Mat3 Re_i = a.q_est[i].toRotationMatrix(), Re_j = a.q_est[j].toRotationMatrix();
      const Vec3 d_gt = Rg_i.transpose() * (a.p_gt[j] - a.p_gt[i]);
      const Vec3 d_est = Re_i.transpose() * (a.p_est[j] - a.p_est[i]);
      const double et = (d_est - d_gt).norm();
      const double er = rotationAngleBetween(Rg_i.transpose() * Rg_j, Re_i.transpose() * Re_j);
      st += et * et;
      sr += er * er;
      if (with_pct) {
        const double len = P.path[j] - P.path[i];
        sp += len > 0.0 ? 100.0 * et / len : 0.0;
      }
      ++n;
    }
  }
  RpeResult out;
  out.pairs = n;
  if (n) {
    out.trans_rmse = std::sqrt(st / static_cast<double>(n));
    out.rot_rmse_deg = std::sqrt(sr / static_cast<double>(n)) * kRadToDeg;
    if (with_pct) out.pct_mean = sp / static_cast<double>(n);
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// Contact detection
// ------------------------------------------------------------------------------------------------
struct Event {
  double t;
  bool rising;  ///< 0 -> 1 (touchdown) or 1 -> 0 (lift-off)
};

struct Stance {
  double td, lo;               ///< true touchdown and lift-off [s]
  double win_a, win_b;         ///< window where estimated events are attributed to this stance
};

struct FootContactData {
  std::string foot;
  std::vector<double> t_est;         ///< estimate stamps inside the true span
  std::vector<std::uint8_t> est, gt;  ///< flags at those stamps
  std::vector<Event> est_events;
  std::vector<Stance> stances;
};

struct ContactCounts {
  double tp = 0, fp = 0, fn = 0, tn = 0;
  std::vector<double> td_lat, lo_lat, toggles;
  std::size_t td_missed = 0, lo_missed = 0;
  void add(const ContactCounts& o) {
    tp += o.tp;
    fp += o.fp;
    fn += o.fn;
    tn += o.tn;
    td_lat.insert(td_lat.end(), o.td_lat.begin(), o.td_lat.end());
    lo_lat.insert(lo_lat.end(), o.lo_lat.begin(), o.lo_lat.end());
    toggles.insert(toggles.end(), o.toggles.begin(), o.toggles.end());
    td_missed += o.td_missed;
    lo_missed += o.lo_missed;
  }
};

std::vector<FootContactData> prepareContacts(const data::ContactStream& gt, const data::ContactEstimates& est,
                                             double window, std::vector<std::string>& notes) {
  std::vector<FootContactData> out;
  if (gt.size() == 0 || est.size() == 0) return out;
  for (std::size_t fe = 0; fe < est.feet.size(); ++fe) {
    const auto it = std::find(gt.feet.begin(), gt.feet.end(), est.feet[fe]);
    if (it == gt.feet.end()) {
      notes.push_back("contact: foot '" + est.feet[fe] + "' has no ground truth; not evaluated");
      continue;
    }
    const auto fg = static_cast<Eigen::Index>(it - gt.feet.begin());
    FootContactData d;
    d.foot = est.feet[fe];
    // True events at ground-truth stamps; the flag is held between samples.
    std::vector<Event> gt_events;
    for (std::size_t g = 1; g < gt.size(); ++g) {
      const bool c0 = gt.contact(fg, static_cast<Eigen::Index>(g - 1)) != 0;
      const bool c1 = gt.contact(fg, static_cast<Eigen::Index>(g)) != 0;
      if (c0 != c1) gt_events.push_back({gt.t[g], c1});
    }
    std::size_t g = 0;
    bool prev_est = false, have_prev = false;
    for (std::size_t k = 0; k < est.size(); ++k) {
      const double t = est.t[k];
      if (t < gt.t.front() || t > gt.t.back()) continue;
      while (g + 1 < gt.size() && gt.t[g + 1] <= t) ++g;
      const bool e = est.alpha(static_cast<Eigen::Index>(fe), static_cast<Eigen::Index>(k)) != 0;
      d.t_est.push_back(t);
      d.est.push_back(e ? 1 : 0);
      d.gt.push_back(gt.contact(fg, static_cast<Eigen::Index>(g)) != 0 ? 1 : 0);
      if (have_prev && e != prev_est) d.est_events.push_back({t, e});
      prev_est = e;
      have_prev = true;
    }
    // Complete true stance phases, each with the window where estimated events belong to it.
    for (std::size_t i = 0; i + 1 < gt_events.size(); ++i) {
      if (!gt_events[i].rising || gt_events[i + 1].rising) continue;
      Stance s{gt_events[i].t, gt_events[i + 1].t, gt_events[i].t - window, gt_events[i + 1].t + window};
      if (i > 0) s.win_a = std::max(s.win_a, 0.5 * (gt_events[i - 1].t + s.td));
      if (i + 2 < gt_events.size()) s.win_b = std::min(s.win_b, 0.5 * (s.lo + gt_events[i + 2].t));
      d.stances.push_back(s);
    }
    out.push_back(std::move(d));
  }
  return out;
}

ContactCounts contactCounts(const FootContactData& d, const SpanSet& set, double window) {
  ContactCounts c;
  for (std::size_t k = 0; k < d.t_est.size(); ++k) {
    if (!inSet(set, d.t_est[k])) continue;
    const bool e = d.est[k] != 0, g = d.gt[k] != 0;
    (e && g ? c.tp : e && !g ? c.fp : !e && g ? c.fn : c.tn) += 1.0;
  }
  for (const auto& s : d.stances) {
    if (!inSet(set, s.td)) continue;
    // First estimated touchdown near the true one; last estimated lift-off near the true one.
    double td = kInf, lo = -kInf;
    int toggles = 0;
    for (const auto& e : d.est_events) {
      if (e.t < s.win_a || e.t > s.win_b) continue;
      ++toggles;
      if (e.rising && e.t <= s.td + window && td == kInf) td = e.t;
      if (!e.rising && e.t >= s.lo - window) lo = e.t;
    }
    if (td < kInf) c.td_lat.push_back(td - s.td); else ++c.td_missed;
    if (lo > -kInf) c.lo_lat.push_back(lo - s.lo); else ++c.lo_missed;
    c.toggles.push_back(toggles);
  }
  return c;
}

double meanOf(const std::vector<double>& x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double stdOf(const std::vector<double>& x) {
  if (x.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double m = meanOf(x);
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

void putContactCounts(json& j, const ContactCounts& c) {
  j["contact_precision"] = c.tp + c.fp > 0 ? num(c.tp / (c.tp + c.fp)) : json(nullptr);
  j["contact_recall"] = c.tp + c.fn > 0 ? num(c.tp / (c.tp + c.fn)) : json(nullptr);
  j["contact_accuracy"] = c.tp + c.fp + c.fn + c.tn > 0 ? num((c.tp + c.tn) / (c.tp + c.fp + c.fn + c.tn)) : json(nullptr);
  j["touchdown_latency_ms"] = num(meanOf(c.td_lat) * 1e3);
  j["touchdown_latency_std_ms"] = num(stdOf(c.td_lat) * 1e3);
  j["liftoff_latency_ms"] = num(meanOf(c.lo_lat) * 1e3);
  j["liftoff_latency_std_ms"] = num(stdOf(c.lo_lat) * 1e3);
  const double toggles = meanOf(c.toggles);
  j["toggles_per_stance"] = num(toggles);
  j["chatter_per_stance"] = num(std::isfinite(toggles) ? std::max(0.0, toggles - 2.0) : toggles);
  j["stances"] = c.toggles.size();
  j["touchdowns_missed"] = c.td_missed;
  j["liftoffs_missed"] = c.lo_missed;
}

// ------------------------------------------------------------------------------------------------
// One metric set
// ------------------------------------------------------------------------------------------------
bool sameRanges(const std::vector<IndexRange>& x, const std::vector<IndexRange>& y) {
  return std::equal(x.begin(), x.end(), y.begin(), y.end(),
                    [](const IndexRange& p, const IndexRange& q) { return p.begin == q.begin && p.end == q.end; });
}

/// The metrics of one set that depend on the associated samples only (all but the contacts'),
/// of sets whose samples have already been evaluated: segments and terrains often cover the same
/// samples as the whole log.
struct TrajectoryMetricsCache {
  std::vector<std::pair<std::vector<IndexRange>, json>> entries;
  const json* find(const std::vector<IndexRange>& ranges) const {
    for (const auto& [r, j] : entries)
      if (sameRanges(r, ranges)) return &j;
    return nullptr;
  }
};

json trajectoryMetrics(const Prepared& P, const std::vector<IndexRange>& ranges, const EvalOptions& o,
                       std::vector<std::string>* notes);

json metricsFor(const Prepared& P, const SpanSet& set, const EvalOptions& o, const std::vector<FootContactData>* contacts,
                std::vector<std::string>* notes, TrajectoryMetricsCache& cache) {
  const auto ranges = P.ranges(set);
  // Notes are written only while computing: a call that wants them computes.
  const json* cached = notes ? nullptr : cache.find(ranges);
  json j = cached ? *cached : trajectoryMetrics(P, ranges, o, notes);
  if (!cached) cache.entries.emplace_back(ranges, j);

  if (contacts && !contacts->empty()) {
    ContactCounts all;
    json per_foot = json::object();
    for (const auto& f : *contacts) {
      const ContactCounts c = contactCounts(f, set, o.contact_window_s);
      json jf;
      putContactCounts(jf, c);
      per_foot[f.foot] = jf;
      all.add(c);
    }
    putContactCounts(j, all);
    j["contact_per_foot"] = per_foot;
  } else {
    for (const char* k : {"contact_precision", "contact_recall", "touchdown_latency_ms", "liftoff_latency_ms",
                          "toggles_per_stance", "chatter_per_stance"})
      j[k] = nullptr;
  }
  return j;
}

json trajectoryMetrics(const Prepared& P, const std::vector<IndexRange>& ranges, const EvalOptions& o,
                       std::vector<std::string>* notes) {
  const auto& a = P.a;
  std::size_t n = 0;
  double duration = 0.0;
  for (const auto& r : ranges) {
    n += r.size();
    duration += a.t[r.end - 1] - a.t[r.begin];
  }
  json j;
  j["samples"] = n;
  j["duration_s"] = num(duration);
  const bool ok = n >= 2;

  j["ate_m"] = num(rmsOf(ranges, P.e_yt));
  j["ate_se3_m"] = num(rmsOf(ranges, P.e_se3));
  if (P.with_sim3) j["ate_sim3_m"] = num(rmsOf(ranges, P.e_sim3));

  // Drift: increments of d(t) inside each range, summed over the ranges.
  Vec3 final_drift = Vec3::Zero(), max_drift = Vec3::Zero();
  double distance = 0.0, yaw_drift = 0.0;
  for (const auto& r : ranges) {
    final_drift += P.drift[r.end - 1] - P.drift[r.begin];
    yaw_drift += P.yaw_err[r.end - 1] - P.yaw_err[r.begin];
    distance += P.path[r.end - 1] - P.path[r.begin];
    for (std::size_t i = r.begin; i < r.end; ++i) max_drift = max_drift.cwiseMax((P.drift[i] - P.drift[r.begin]).cwiseAbs());
  }
  j["final_drift_m"] = vec(final_drift, ok);
  j["max_drift_m"] = vec(max_drift, ok);
  j["xy_drift_m"] = ok ? num(final_drift.head<2>().norm()) : json(nullptr);
  j["drift_norm_m"] = ok ? num(final_drift.norm()) : json(nullptr);
  j["distance_m"] = num(distance);
  j["drift_pct_distance"] = ok && distance >= o.min_distance_for_pct_m ? num(100.0 * final_drift.norm() / distance) : json(nullptr);
  j["z_drift_rate_m_per_min"] = num(60.0 * pooledSlope(ranges, a.t, [&](std::size_t i) { return P.drift[i].z(); }));
  j["final_yaw_drift_deg"] = ok ? num(yaw_drift * kRadToDeg) : json(nullptr);
  j["yaw_drift_deg_per_min"] = num(60.0 * kRadToDeg * pooledSlope(ranges, a.t, [&](std::size_t i) { return P.yaw_err[i]; }));

  Vec3 v2 = Vec3::Zero();
  double r2 = 0.0, p2 = 0.0;
  for (const auto& r : ranges)
    for (std::size_t i = r.begin; i < r.end; ++i) {
      v2 += P.v_err[i].cwiseAbs2();
      r2 += P.roll_err[i] * P.roll_err[i];
      p2 += P.pitch_err[i] * P.pitch_err[i];
    }
  const double nn = static_cast<double>(std::max<std::size_t>(n, 1));
  j["vel_rmse_mps"] = vec((v2 / nn).cwiseSqrt(), n > 0);
  j["roll_pitch_rmse_deg"] =
      n > 0 ? json::array({num(std::sqrt(r2 / nn) * kRadToDeg), num(std::sqrt(p2 / nn) * kRadToDeg)}) : json(nullptr);

  for (double w : o.rpe_windows_s) {
    const RpeResult r = rpe(P, ranges, a.t, w, false);
    const std::string k = "rpe_" + shortNumber(w) + "s";
    j[k + "_m"] = num(r.trans_rmse);
    j[k + "_deg"] = num(r.rot_rmse_deg);
    if (notes && r.pairs == 0) notes->push_back(k + ": the span is shorter than " + shortNumber(w) + " s");
  }
  for (double d : o.rpe_distances_m) {
    const RpeResult r = rpe(P, ranges, P.path, d, true);
    const std::string k = "rpe_" + shortNumber(d) + "m";
    j[k + "_m"] = num(r.trans_rmse);
    j[k + "_deg"] = num(r.rot_rmse_deg);
    j[k + "_pct"] = num(r.pct_mean);
    if (notes && r.pairs == 0)
      notes->push_back(k + ": the robot travelled " + shortNumber(distance) + " m, less than " + shortNumber(d) +
                       " m (null)");
  }

  auto nees = [&](const std::vector<double>& x, bool have, const char* key) {
    std::vector<double> vals;
    if (have)
      for (const auto& r : ranges)
        for (std::size_t i = r.begin; i < r.end; ++i)
          if (std::isfinite(x[i])) vals.push_back(x[i]);
    const std::string k(key);
    j[k + "_mean"] = num(meanOf(vals));
    j[k + "_above_chi2_95"] =
        vals.empty() ? json(nullptr)
                     : num(static_cast<double>(std::count_if(vals.begin(), vals.end(), [](double v) { return v > kChi2Dof3P95; })) /
                           static_cast<double>(vals.size()));
  };
  nees(P.nees_p, P.have_var_p, "nees_p");
  nees(P.nees_v, P.have_var_v, "nees_v");
  return j;
}

json similarityJson(const Similarity& S) {
  const Vec3 rpy = rollPitchYawFromRotation(S.R) * kRadToDeg;
  return {{"rpy_deg", vec(rpy)}, {"t_m", vec(S.t)}, {"scale", num(S.s)}};
}

}  // namespace

void EvalOptions::validate() const {
  auto bad = [](const std::string& what) { return InputError(ErrorKind::kBadOption, "evaluation options", 0, 0, what); };
  if (!(start_window_s > 0.0)) throw bad("start_window_s must be > 0 s");
  if (!(max_gap_s > 0.0)) throw bad("max_gap_s must be > 0 s");
  for (double w : rpe_windows_s)
    if (!(w > 0.0)) throw bad("rpe_windows_s: every window must be > 0 s");
  for (double d : rpe_distances_m)
    if (!(d > 0.0)) throw bad("rpe_distances_m: every distance must be > 0 m");
  if (!(path_step_s > 0.0)) throw bad("path_step_s must be > 0 s");
  if (!(min_distance_for_pct_m > 0.0)) throw bad("min_distance_for_pct_m must be > 0 m");
  if (!(min_spread_for_position_yaw_m >= 0.0)) throw bad("min_spread_for_position_yaw_m must be >= 0 m");
  if (!(contact_window_s > 0.0)) throw bad("contact_window_s must be > 0 s");
}

json evaluateRun(const data::Dataset& dataset, const data::Trajectory& trajectory, const data::ContactEstimates* contacts,
                 const EvalOptions& options) {
  options.validate();
  const std::string gt_file = (dataset.dir / "groundtruth.csv").string();
  if (!dataset.groundtruth || dataset.groundtruth->size() < 2)
    throw InputError(ErrorKind::kMissingKey, gt_file, 0, 0, "the dataset has no ground truth (groundtruth.csv) to evaluate against");
  const AssociatedTrajectory a = associate(*dataset.groundtruth, trajectory, options.max_gap_s);
  if (a.size() < 2)
    throw InputError(ErrorKind::kBadValue, gt_file, 0, 0,
                     "the estimate '" + trajectory.estimator + "' and the ground truth share fewer than 2 time stamps");
  std::vector<std::string> notes;
  const std::size_t n = a.size();

  // Start alignment over the first start_window_s seconds.
  std::size_t n0 = 0;
  while (n0 < n && a.t[n0] < a.t.front() + options.start_window_s) ++n0;
  n0 = std::max<std::size_t>(n0, 1);
  const Similarity S0 = alignYawTranslationFromAttitude({a.p_est.begin(), a.p_est.begin() + static_cast<long>(n0)},
                                                        {a.q_est.begin(), a.q_est.begin() + static_cast<long>(n0)},
                                                        {a.p_gt.begin(), a.p_gt.begin() + static_cast<long>(n0)},
                                                        {a.q_gt.begin(), a.q_gt.begin() + static_cast<long>(n0)});

  // Full-span alignments.
  Vec3 mean_xy = Vec3::Zero();
  for (const auto& p : a.p_gt) mean_xy += p;
  mean_xy /= static_cast<double>(n);
  double spread2 = 0.0;
  for (const auto& p : a.p_gt) spread2 += (p - mean_xy).head<2>().squaredNorm();
  const double spread = std::sqrt(spread2 / static_cast<double>(n));
  const bool yaw_from_positions = spread >= options.min_spread_for_position_yaw_m;
  const Similarity Syt = yaw_from_positions ? alignYawTranslation(a.p_est, a.p_gt)
                                            : alignYawTranslationFromAttitude(a.p_est, a.q_est, a.p_gt, a.q_gt);
  if (!yaw_from_positions)
    notes.push_back("ate_m: ground truth spreads " + shortNumber(spread) + " m horizontally (< " +
                    shortNumber(options.min_spread_for_position_yaw_m) +
                    " m), so the yaw of the yaw+translation alignment comes from the attitudes");
  const Similarity Sse3 = alignUmeyama(a.p_est, a.p_gt, false);
  const Similarity Ssim3 = options.with_sim3 ? alignUmeyama(a.p_est, a.p_gt, true) : Similarity{};

  Prepared P(a);
  P.with_sim3 = options.with_sim3;
  P.have_var_p = !a.var_p.empty();
  P.have_var_v = !a.var_v.empty();
  P.drift.resize(n);
  P.v_err.resize(n);
  P.yaw_err.resize(n);
  P.roll_err.resize(n);
  P.pitch_err.resize(n);
  P.e_yt.resize(n);
  P.e_se3.resize(n);
  if (options.with_sim3) P.e_sim3.resize(n);
  P.nees_p.assign(n, std::numeric_limits<double>::quiet_NaN());
  P.nees_v.assign(n, std::numeric_limits<double>::quiet_NaN());
  double yaw_prev = 0.0, yaw_unwrapped = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3 R_est = a.q_est[i].toRotationMatrix(), R_gt = a.q_gt[i].toRotationMatrix();
    P.drift[i] = S0.apply(a.p_est[i]) - a.p_gt[i];
    P.v_err[i] = S0.applyToVector(a.v_est[i]) - a.v_gt[i];
    const Vec3 rpy_est = rollPitchYawFromRotation(S0.applyToRotation(R_est));
    const Vec3 rpy_gt = rollPitchYawFromRotation(R_gt);
    const double yaw = wrapAngle(rpy_est.z() - rpy_gt.z());
    yaw_unwrapped = i == 0 ? yaw : yaw_unwrapped + wrapAngle(yaw - yaw_prev);
    yaw_prev = yaw;
    P.yaw_err[i] = yaw_unwrapped;
    P.roll_err[i] = wrapAngle(rpy_est.x() - rpy_gt.x());
    P.pitch_err[i] = wrapAngle(rpy_est.y() - rpy_gt.y());
    P.e_yt[i] = Syt.apply(a.p_est[i]) - a.p_gt[i];
    P.e_se3[i] = Sse3.apply(a.p_est[i]) - a.p_gt[i];
    if (options.with_sim3) P.e_sim3[i] = Ssim3.apply(a.p_est[i]) - a.p_gt[i];
    // NEES with the error rotated back into the estimator's world frame, where the covariance
    // diagonal is expressed.
    auto nees = [](const Vec3& e, const Vec3& var, std::size_t& rejected) {
      if (!(var.minCoeff() > 0.0)) {
        ++rejected;
        return std::numeric_limits<double>::quiet_NaN();
      }
      return (e.cwiseAbs2().cwiseQuotient(var)).sum();
    };
    if (P.have_var_p) P.nees_p[i] = nees(S0.R.transpose() * P.drift[i], a.var_p[i], P.nees_p_rejected);
    if (P.have_var_v) P.nees_v[i] = nees(S0.R.transpose() * P.v_err[i], a.var_v[i], P.nees_v_rejected);
  }
  P.path = cumulativePath(a, options.path_step_s);
  if (!P.have_var_p) notes.push_back("nees_p: the trajectory has no position covariance (var_p); null");
  if (!P.have_var_v) notes.push_back("nees_v: the trajectory has no velocity covariance (var_v); null");
  if (P.nees_p_rejected)
    notes.push_back("nees_p: " + std::to_string(P.nees_p_rejected) + " samples with a non-positive variance left out");
  if (P.nees_v_rejected)
    notes.push_back("nees_v: " + std::to_string(P.nees_v_rejected) + " samples with a non-positive variance left out");
  if (!a.gt_velocity_from_file)
    notes.push_back("vel_rmse_mps: ground-truth velocity from central differences of groundtruth.csv positions");

  std::vector<FootContactData> feet;
  if (contacts && dataset.contacts) {
    feet = prepareContacts(*dataset.contacts, *contacts, options.contact_window_s, notes);
  } else if (!contacts) {
    notes.push_back("contact metrics: the run has no contact estimates; null");
  } else {
    notes.push_back("contact metrics: the dataset has no contacts.csv ground truth; null");
  }

  json out;
  out["estimator"] = trajectory.estimator;
  TrajectoryMetricsCache cache;
  out["overall"] = metricsFor(P, {TimeSpan{}}, options, &feet, &notes, cache);
  out["overall"]["t_begin"] = a.t.front();
  out["overall"]["t_end"] = a.t.back();

  // Segments: meta.segments, or the whole log with meta.terrain.
  std::vector<data::TerrainSegment> segments = dataset.meta.segments;
  if (segments.empty()) segments.push_back({a.t.front(), kInf, dataset.meta.terrain});
  json segs = json::array();
  std::map<std::string, SpanSet> by_label;
  std::vector<std::string> label_order;
  for (const auto& s : segments) {
    json js;
    js["label"] = s.label;
    js["t_begin"] = num(s.t_begin);
    js["t_end"] = std::isfinite(s.t_end) ? json(s.t_end) : json(a.t.back());
    js.update(metricsFor(P, {TimeSpan{s.t_begin, s.t_end}}, options, &feet, nullptr, cache));
    segs.push_back(js);
    if (!by_label.count(s.label)) label_order.push_back(s.label);
    by_label[s.label].push_back({s.t_begin, s.t_end});
  }
  out["segments"] = segs;
  json terrains = json::object();
  for (const auto& label : label_order) terrains[label] = metricsFor(P, by_label[label], options, &feet, nullptr, cache);
  out["terrains"] = terrains;

  out["alignment"] = {
      {"start", {{"window_s", options.start_window_s}, {"samples", n0}, {"method", "attitude yaw + mean translation"}}},
      {"yaw_translation", {{"method", yaw_from_positions ? "positions (closed form)" : "attitude yaw + mean translation"},
                           {"gt_horizontal_spread_m", num(spread)}}},
      {"se3", {{"method", "Umeyama"}}},
  };
  out["alignment"]["start"].update(similarityJson(S0));
  out["alignment"]["yaw_translation"].update(similarityJson(Syt));
  out["alignment"]["se3"].update(similarityJson(Sse3));
  if (options.with_sim3) {
    out["alignment"]["sim3"] = {{"method", "Umeyama with scale"}};
    out["alignment"]["sim3"].update(similarityJson(Ssim3));
  }
  out["association"] = {
      {"method", "estimate interpolated at ground-truth stamps (linear; slerp for attitude)"},
      {"gt_samples", a.gt_total},
      {"used", n},
      {"skipped_outside_estimate", a.skipped_outside},
      {"skipped_in_gap", a.skipped_in_gap},
      {"max_gap_s", options.max_gap_s},
      {"gt_velocity", a.gt_velocity_from_file ? "groundtruth.csv" : "central differences of positions"},
      {"t_begin", a.t.front()},
      {"t_end", a.t.back()},
  };
  out["options"] = {{"start_window_s", options.start_window_s},   {"max_gap_s", options.max_gap_s},
                    {"rpe_windows_s", options.rpe_windows_s},     {"rpe_distances_m", options.rpe_distances_m},
                    {"path_step_s", options.path_step_s},         {"min_distance_for_pct_m", options.min_distance_for_pct_m},
                    {"min_spread_for_position_yaw_m", options.min_spread_for_position_yaw_m},
                    {"with_sim3", options.with_sim3},             {"contact_window_s", options.contact_window_s}};
  out["notes"] = notes;
  return out;
}

}  // namespace proprio::eval
