// Metrics of one run against ground truth; definitions in docs/evaluation.md.
//
// One implementation for a run in memory (evaluateRun) and a run being computed (RunEvaluator,
// which evaluateRun feeds): the estimate is associated with the ground truth as its rows come
// (Associator), the associated samples go to an unnamed temporary file (detail::SpillArray), and
// finish() computes every trajectory metric over them with the same arithmetic, in the same
// order, as a computation over vectors in memory. The contact metrics need the estimate at its
// own rate and are computed as the rows come (ContactStage), again in the order of a computation
// in memory.
#include "proprio/eval/evaluate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <string>

#include "proprio/core/error.hpp"
#include "proprio/eval/alignment.hpp"
#include "proprio/eval/association.hpp"
#include "alignment_impl.hpp"
#include "spill_array.hpp"

namespace proprio::eval {

using nlohmann::json;

namespace {

constexpr double kRadToDeg = 57.29577951308232;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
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

/// A table of records kept in a temporary file: each record stored as the doubles of its fields
/// (exactly: a double is its bits), in the order pack() and unpack() put them.
template <class T, std::size_t N, class Codec>
class SpillTable {
 public:
  SpillTable(const std::filesystem::path& dir, const std::string& label) : rows_(dir, label) {}
  void push_back(const T& x) {
    std::array<double, N> r;
    Codec::pack(x, r.data());
    rows_.push_back(r);
  }
  std::size_t size() const { return rows_.size(); }
  T operator[](std::size_t i) const {
    T x;
    Codec::unpack(rows_[i].data(), x);
    return x;
  }
  T front() const { return (*this)[0]; }
  T back() const { return (*this)[size() - 1]; }

 private:
  detail::SpillArray<std::array<double, N>> rows_;
};

inline double* put(double* p, const Vec3& v) {
  for (int i = 0; i < 3; ++i) *p++ = v[i];
  return p;
}
inline double* put(double* p, const Quat& q) {
  for (int i = 0; i < 4; ++i) *p++ = q.coeffs()[i];
  return p;
}
inline const double* get(const double* p, Vec3& v) {
  for (int i = 0; i < 3; ++i) v[i] = *p++;
  return p;
}
inline const double* get(const double* p, Quat& q) {
  for (int i = 0; i < 4; ++i) q.coeffs()[i] = *p++;
  return p;
}

struct AssocCodec {
  static void pack(const AssociatedSample& s, double* p) {
    *p++ = s.t;
    p = put(put(put(put(p, s.p_est), s.v_est), s.p_gt), s.v_gt);
    put(put(put(put(p, s.q_est), s.q_gt), s.var_p), s.var_v);
  }
  static void unpack(const double* p, AssociatedSample& s) {
    s.t = *p++;
    p = get(get(get(get(p, s.p_est), s.v_est), s.p_gt), s.v_gt);
    get(get(get(get(p, s.q_est), s.q_gt), s.var_p), s.var_v);
  }
};
using AssocArray = SpillTable<AssociatedSample, 1 + 4 * 3 + 2 * 4 + 2 * 3, AssocCodec>;

/// What every trajectory metric needs of an associated sample besides the sample itself.
struct PreparedRow {
  Vec3 drift = Vec3::Zero();  ///< S_start(p_est) - p_gt [m]
  Vec3 v_err = Vec3::Zero();  ///< R_start v_est - v_gt [m/s]
  Vec3 e_yt = Vec3::Zero(), e_se3 = Vec3::Zero(), e_sim3 = Vec3::Zero();  ///< errors under the full-span alignments [m]
  double yaw_err = 0.0;  ///< unwrapped yaw(S_start R_est) - yaw(R_gt) [rad]
  double roll_err = 0.0, pitch_err = 0.0;  ///< wrapped [rad]
  double path = 0.0;  ///< cumulative ground-truth path length [m]
  double nees_p = kNaN, nees_v = kNaN;  ///< NaN where unavailable
};
struct PreparedCodec {
  static void pack(const PreparedRow& r, double* p) {
    p = put(put(put(put(put(p, r.drift), r.v_err), r.e_yt), r.e_se3), r.e_sim3);
    for (double x : {r.yaw_err, r.roll_err, r.pitch_err, r.path, r.nees_p, r.nees_v}) *p++ = x;
  }
  static void unpack(const double* p, PreparedRow& r) {
    p = get(get(get(get(get(p, r.drift), r.v_err), r.e_yt), r.e_se3), r.e_sim3);
    for (double* x : {&r.yaw_err, &r.roll_err, &r.pitch_err, &r.path, &r.nees_p, &r.nees_v}) *x = *p++;
  }
};
using PreparedArray = SpillTable<PreparedRow, 5 * 3 + 6, PreparedCodec>;

std::size_t lowerBound(const AssocArray& a, double t) {
  std::size_t lo = 0, hi = a.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (a[mid].t < t)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

/// Everything computed once over the associated samples; metric sets only pick index ranges.
struct Prepared {
  const AssocArray& a;
  const PreparedArray& rows;
  bool have_var_p = false, have_var_v = false;
  bool with_sim3 = false;

  std::vector<IndexRange> ranges(const SpanSet& set) const {
    std::vector<IndexRange> out;
    for (const auto& s : set) {
      IndexRange r;
      r.begin = lowerBound(a, s.a);
      r.end = lowerBound(a, s.b);
      if (r.end > r.begin) out.push_back(r);
    }
    return out;
  }
};

/// Ground-truth path length at the associated samples: key points every `step` seconds, each the
/// mean time and mean position of the samples within +-step/2 of its nominal time; the length of
/// the polyline through them, interpolated linearly in time between key points (held before the
/// first and after the last). Key points are made once (one pass); at() is then asked in time order.
class CumulativePath {
 public:
  CumulativePath(const AssocArray& a, double step) {
    const std::size_t n = a.size();
    Vec3 prev = Vec3::Zero();
    const double t0 = a.front().t;
    std::size_t i = 0;
    for (long m = 0; i < n; ++m) {
      const double hi = t0 + (static_cast<double>(m) + 0.5) * step;
      Vec3 sum_p = Vec3::Zero();
      double sum_t = 0.0;
      std::size_t count = 0;
      for (; i < n; ++i, ++count) {
        const AssociatedSample s = a[i];
        if (!(s.t < hi)) break;
        sum_p += s.p_gt;
        sum_t += s.t;
      }
      if (count == 0) continue;
      const Vec3 p = sum_p / static_cast<double>(count);
      key_len_.push_back(key_t_.empty() ? 0.0 : key_len_.back() + (p - prev).norm());
      key_t_.push_back(sum_t / static_cast<double>(count));
      prev = p;
    }
  }
  /// The path at time t (t not decreasing between calls).
  double at(double t) {
    while (m_ + 1 < key_t_.size() && key_t_[m_ + 1] <= t) ++m_;
    if (t <= key_t_.front() || m_ + 1 >= key_t_.size()) return t <= key_t_.front() ? 0.0 : key_len_.back();
    const double u = (t - key_t_[m_]) / (key_t_[m_ + 1] - key_t_[m_]);
    return key_len_[m_] + u * (key_len_[m_ + 1] - key_len_[m_]);
  }

 private:
  std::vector<double> key_t_, key_len_;  ///< one per path_step_s of log
  std::size_t m_ = 0;
};

/// Slope of y against t pooled over ranges (a separate intercept per range):
///   sum_k sum_i (t_i - tbar_k)(y_i - ybar_k) / sum_k sum_i (t_i - tbar_k)^2.
template <class Get>
double pooledSlope(const Prepared& P, const std::vector<IndexRange>& ranges, Get y) {
  double num_ = 0.0, den = 0.0;
  for (const auto& r : ranges) {
    if (r.size() < 2) continue;
    double tm = 0.0, ym = 0.0;
    for (std::size_t i = r.begin; i < r.end; ++i) {
      tm += P.a[i].t;
      ym += y(i);
    }
    tm /= static_cast<double>(r.size());
    ym /= static_cast<double>(r.size());
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const double t = P.a[i].t;
      const double yi = y(i);
      num_ += (t - tm) * (yi - ym);
      den += (t - tm) * (t - tm);
    }
  }
  return den > 0.0 ? num_ / den : kNaN;
}

template <class Get>
double rmsOf(const std::vector<IndexRange>& ranges, Get e) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& r : ranges)
    for (std::size_t i = r.begin; i < r.end; ++i) {
      sum += e(i).squaredNorm();
      ++n;
    }
  return n ? std::sqrt(sum / static_cast<double>(n)) : kNaN;
}

/// Relative pose error over pairs (i, j) inside one range, j the first sample with
/// key(j) - key(i) >= window. Translation error |d_est - d_gt| with d = R_i^T (p_j - p_i) in each
/// trajectory's own base frame at i; rotation error angle((R_gt_i^T R_gt_j)^T R_est_i^T R_est_j).
struct RpeResult {
  double trans_rmse = kNaN;
  double rot_rmse_deg = kNaN;
  double pct_mean = kNaN;  ///< trans error / true path length * 100
  std::size_t pairs = 0;
};

template <class Key>
RpeResult rpe(const Prepared& P, const std::vector<IndexRange>& ranges, Key key, double window, bool with_pct) {
  double st = 0.0, sr = 0.0, sp = 0.0;
  std::size_t n = 0;
  for (const auto& r : ranges) {
    std::size_t j = r.begin;
    for (std::size_t i = r.begin; i < r.end; ++i) {
      if (j < i) j = i;
      const double key_i = key(i);
      while (j < r.end && key(j) - key_i < window - 1e-9) ++j;
      if (j >= r.end) break;
      const AssociatedSample ai = P.a[i], aj = P.a[j];
      const Mat3 Rg_i = ai.q_gt.toRotationMatrix(), Rg_j = aj.q_gt.toRotationMatrix();
      const Mat3 Re_i = ai.q_est.toRotationMatrix(), Re_j = aj.q_est.toRotationMatrix();
      const Vec3 d_gt = Rg_i.transpose() * (aj.p_gt - ai.p_gt);
      const Vec3 d_est = Re_i.transpose() * (aj.p_est - ai.p_est);
      const double et = (d_est - d_gt).norm();
      const double er = rotationAngleBetween(Rg_i.transpose() * Rg_j, Re_i.transpose() * Re_j);
      st += et * et;
      sr += er * er;
      if (with_pct) {
        const double len = P.rows[j].path - P.rows[i].path;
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
// Contact detection, as the rows come
// ------------------------------------------------------------------------------------------------
struct Event {
  double t;
  bool rising;  ///< 0 -> 1 (touchdown) or 1 -> 0 (lift-off)
};

struct Stance {
  double td, lo;        ///< true touchdown and lift-off [s]
  double win_a, win_b;  ///< window where estimated events are attributed to this stance
};

/// What one true stance gave: its touchdown (which set it belongs to) and the estimate's events.
struct StanceResult {
  double td = 0.0;
  double td_lat = kNaN, lo_lat = kNaN;  ///< NaN: missed
  double toggles = 0.0;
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

/// One foot with ground truth: the true events and stances, the estimate's events (those that a
/// stance still to be judged may need), the sample counts per metric set and the stances judged.
struct FootContacts {
  std::string foot;
  std::size_t est_row = 0, gt_row = 0;  ///< its row in the estimate and in the truth
  std::deque<Event> gt_events;          ///< the last few (a stance needs its neighbours)
  std::size_t gt_event_count = 0;
  std::deque<Stance> waiting;   ///< complete stances whose window the estimate has not passed yet
  std::deque<Event> est_events;
  bool have_prev = false, prev_est = false;
  std::vector<ContactCounts> per_set;  ///< sample counts only
  std::vector<StanceResult> stances;   ///< in order
};

/// The contact metrics' inputs, computed from the estimate's rows (its own stamps, inside the true
/// contact span) and the true contacts pulled as far as the stamps reach: per estimate stamp the
/// true flag is that of the last true sample at or before it.
class ContactStage {
 public:
  ContactStage(data::ContactTruthSource& truth, double window) : truth_(truth), window_(window) {}

  /// The estimate's feet (first rows): those with ground truth are evaluated.
  void setFeet(const std::vector<std::string>& est_feet) {
    est_feet_ = est_feet;
    const auto& gt_feet = truth_.feet();
    for (std::size_t fe = 0; fe < est_feet.size(); ++fe) {
      const auto it = std::find(gt_feet.begin(), gt_feet.end(), est_feet[fe]);
      if (it == gt_feet.end()) continue;
      FootContacts f;
      f.foot = est_feet[fe];
      f.est_row = fe;
      f.gt_row = static_cast<std::size_t>(it - gt_feet.begin());
      feet_.push_back(std::move(f));
    }
    flags_.resize(gt_feet.size());
    next_flags_.resize(gt_feet.size());
  }
  const std::vector<std::string>& estimateFeet() const { return est_feet_; }

  /// The metric sets, once known (sample counts need them).
  void setSets(const std::vector<SpanSet>& sets) {
    sets_ = sets;
    for (auto& f : feet_) f.per_set.assign(sets_.size(), ContactCounts{});
    for (std::size_t k = 0; k < buffered_t_.size(); ++k) process(buffered_t_[k], &buffered_alpha_[k * est_feet_.size()]);
    buffered_t_.clear();
    buffered_alpha_.clear();
  }

  void add(const data::ContactEstimates& c, std::size_t begin, std::size_t end) {
    const std::size_t nf = est_feet_.size();
    std::vector<std::uint8_t>& col = column_;
    col.resize(nf);
    for (std::size_t k = begin; k < end; ++k) {
      ++est_rows_;
      for (std::size_t f = 0; f < nf; ++f) col[f] = c.alpha(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(k)) != 0 ? 1 : 0;
      if (sets_.empty()) {  // before the first associated sample: a set's span may start there
        buffered_t_.push_back(c.t[k]);
        buffered_alpha_.insert(buffered_alpha_.end(), col.begin(), col.end());
      } else {
        process(c.t[k], col.data());
      }
    }
  }

  /// After the last rows: the rest of the truth, every stance judged. The feet evaluated (empty:
  /// no contact metrics) and, in `notes`, those without ground truth.
  const std::vector<FootContacts>& finish(std::vector<std::string>& notes) {
    pullTruthTo(kInf);
    for (auto& f : feet_) judge(f, kInf);
    if (gt_rows_ == 0 || est_rows_ == 0) {
      feet_.clear();
      return feet_;
    }
    for (const auto& name : est_feet_)
      if (std::none_of(feet_.begin(), feet_.end(), [&](const FootContacts& f) { return f.foot == name; }))
        notes.push_back("contact: foot '" + name + "' has no ground truth; not evaluated");
    return feet_;
  }

 private:
  void process(double t, const std::uint8_t* est) {
    pullTruthTo(t);
    // Inside the true span: a true sample at or before t, and t not after the last one.
    const bool in_span = have_cur_ && (have_next_ || t <= cur_t_);
    if (in_span) {
      for (auto& f : feet_) {
        const bool e = est[f.est_row] != 0, g = flags_[f.gt_row] != 0;
        for (std::size_t s = 0; s < sets_.size(); ++s) {
          if (!inSet(sets_[s], t)) continue;
          ContactCounts& c = f.per_set[s];
          (e && g ? c.tp : e && !g ? c.fp : !e && g ? c.fn : c.tn) += 1.0;
        }
        if (f.have_prev && e != f.prev_est) f.est_events.push_back({t, e});
        f.prev_est = e;
        f.have_prev = true;
      }
    }
    for (auto& f : feet_) judge(f, t);
  }

  /// Reads true samples while the next one is at or before t (one ahead), and their events.
  void pullTruthTo(double t) {
    if (!truth_started_) {
      truth_started_ = true;
      loadNext();
    }
    while (have_next_ && next_t_ <= t) {
      if (have_cur_) {
        for (auto& f : feet_) {
          const bool c0 = flags_[f.gt_row] != 0, c1 = next_flags_[f.gt_row] != 0;
          if (c0 != c1) addTrueEvent(f, {next_t_, c1});
        }
      }
      flags_.swap(next_flags_);
      cur_t_ = next_t_;
      have_cur_ = true;
      loadNext();
      if (!have_next_)  // the last stance has no event after it
        for (auto& f : feet_) formStance(f, false);
    }
  }
  void loadNext() {
    data::ContactTruthSample s;
    have_next_ = truth_.next(s);
    if (!have_next_) return;
    ++gt_rows_;
    next_t_ = s.t;
    std::copy(s.contact, s.contact + next_flags_.size(), next_flags_.begin());
  }

  void addTrueEvent(FootContacts& f, const Event& e) {
    f.gt_events.push_back(e);
    ++f.gt_event_count;
    formStance(f, true);
    while (f.gt_events.size() > 4) f.gt_events.pop_front();
  }
  /// The stance of events (m - 2, m - 1), m the newest (`with_next`) or one past the last.
  void formStance(FootContacts& f, bool with_next) {
    const auto& ev = f.gt_events;
    const std::size_t m = with_next ? ev.size() - 1 : ev.size();
    if (m < 2) return;
    const Event& a = ev[m - 2];
    const Event& b = ev[m - 1];
    if (!a.rising || b.rising) return;
    Stance s{a.t, b.t, a.t - window_, b.t + window_};
    const bool has_prev = f.gt_event_count - (with_next ? 1 : 0) >= 3;  // an event before a
    if (has_prev) s.win_a = std::max(s.win_a, 0.5 * (ev[m - 3].t + s.td));
    if (with_next) s.win_b = std::min(s.win_b, 0.5 * (s.lo + ev[m].t));
    f.waiting.push_back(s);
  }

  /// Judges the waiting stances whose window ends at or before t (every estimated event up to t
  /// is known), then forgets the estimated events no stance to come can use.
  void judge(FootContacts& f, double t) {
    while (!f.waiting.empty() && f.waiting.front().win_b <= t) {
      const Stance& s = f.waiting.front();
      // First estimated touchdown near the true one; last estimated lift-off near the true one.
      double td = kInf, lo = -kInf;
      int toggles = 0;
      for (const auto& e : f.est_events) {
        if (e.t < s.win_a || e.t > s.win_b) continue;
        ++toggles;
        if (e.rising && e.t <= s.td + window_ && td == kInf) td = e.t;
        if (!e.rising && e.t >= s.lo - window_) lo = e.t;
      }
      StanceResult r;
      r.td = s.td;
      if (td < kInf) r.td_lat = td - s.td;
      if (lo > -kInf) r.lo_lat = lo - s.lo;
      r.toggles = toggles;
      f.stances.push_back(r);
      f.waiting.pop_front();
    }
    // Windows start later from stance to stance: the next one starts at or after `keep`.
    double keep = cur_t_ - window_;
    if (!f.waiting.empty()) {
      keep = f.waiting.front().win_a;
    } else if (!f.gt_events.empty()) {
      const Event& last = f.gt_events.back();
      if (last.rising)
        keep = last.t - window_;
      else if (f.gt_events.size() >= 2)
        keep = f.gt_events[f.gt_events.size() - 2].t - window_;
    }
    if (!have_cur_) return;
    while (!f.est_events.empty() && f.est_events.front().t < keep) f.est_events.pop_front();
  }

  data::ContactTruthSource& truth_;
  double window_;
  std::vector<std::string> est_feet_;
  std::vector<FootContacts> feet_;
  std::vector<SpanSet> sets_;
  std::vector<double> buffered_t_;
  std::vector<std::uint8_t> buffered_alpha_, column_;
  bool truth_started_ = false, have_cur_ = false, have_next_ = false;
  double cur_t_ = -kInf, next_t_ = 0.0;
  std::vector<std::uint8_t> flags_, next_flags_;  ///< of the current and the next true sample
  std::size_t gt_rows_ = 0, est_rows_ = 0;
};

/// A foot's counts over one set: its sample counts and the stances whose touchdown is in the set.
ContactCounts contactCounts(const FootContacts& f, std::size_t set_index, const SpanSet& set) {
  ContactCounts c = f.per_set[set_index];
  for (const auto& s : f.stances) {
    if (!inSet(set, s.td)) continue;
    if (!std::isnan(s.td_lat)) c.td_lat.push_back(s.td_lat); else ++c.td_missed;
    if (!std::isnan(s.lo_lat)) c.lo_lat.push_back(s.lo_lat); else ++c.lo_missed;
    c.toggles.push_back(s.toggles);
  }
  return c;
}

double meanOf(const std::vector<double>& x) {
  if (x.empty()) return kNaN;
  double s = 0.0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double stdOf(const std::vector<double>& x) {
  if (x.size() < 2) return kNaN;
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

json metricsFor(const Prepared& P, std::size_t set_index, const SpanSet& set, const EvalOptions& o,
                const std::vector<FootContacts>* contacts, std::vector<std::string>* notes, TrajectoryMetricsCache& cache) {
  const auto ranges = P.ranges(set);
  // Notes are written only while computing: a call that wants them computes.
  const json* cached = notes ? nullptr : cache.find(ranges);
  json j = cached ? *cached : trajectoryMetrics(P, ranges, o, notes);
  if (!cached) cache.entries.emplace_back(ranges, j);

  if (contacts && !contacts->empty()) {
    ContactCounts all;
    json per_foot = json::object();
    for (const auto& f : *contacts) {
      const ContactCounts c = contactCounts(f, set_index, set);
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
  const auto& rows = P.rows;
  std::size_t n = 0;
  double duration = 0.0;
  for (const auto& r : ranges) {
    n += r.size();
    duration += a[r.end - 1].t - a[r.begin].t;
  }
  json j;
  j["samples"] = n;
  j["duration_s"] = num(duration);
  const bool ok = n >= 2;

  j["ate_m"] = num(rmsOf(ranges, [&](std::size_t i) { return rows[i].e_yt; }));
  j["ate_se3_m"] = num(rmsOf(ranges, [&](std::size_t i) { return rows[i].e_se3; }));
  if (P.with_sim3) j["ate_sim3_m"] = num(rmsOf(ranges, [&](std::size_t i) { return rows[i].e_sim3; }));

  // Drift: increments of d(t) inside each range, summed over the ranges.
  Vec3 final_drift = Vec3::Zero(), max_drift = Vec3::Zero();
  double distance = 0.0, yaw_drift = 0.0;
  for (const auto& r : ranges) {
    const PreparedRow first = rows[r.begin], last = rows[r.end - 1];
    final_drift += last.drift - first.drift;
    yaw_drift += last.yaw_err - first.yaw_err;
    distance += last.path - first.path;
    for (std::size_t i = r.begin; i < r.end; ++i) max_drift = max_drift.cwiseMax((rows[i].drift - first.drift).cwiseAbs());
  }
  j["final_drift_m"] = vec(final_drift, ok);
  j["max_drift_m"] = vec(max_drift, ok);
  j["xy_drift_m"] = ok ? num(final_drift.head<2>().norm()) : json(nullptr);
  j["drift_norm_m"] = ok ? num(final_drift.norm()) : json(nullptr);
  j["distance_m"] = num(distance);
  j["drift_pct_distance"] = ok && distance >= o.min_distance_for_pct_m ? num(100.0 * final_drift.norm() / distance) : json(nullptr);
  j["z_drift_rate_m_per_min"] = num(60.0 * pooledSlope(P, ranges, [&](std::size_t i) { return rows[i].drift.z(); }));
  j["final_yaw_drift_deg"] = ok ? num(yaw_drift * kRadToDeg) : json(nullptr);
  j["yaw_drift_deg_per_min"] = num(60.0 * kRadToDeg * pooledSlope(P, ranges, [&](std::size_t i) { return rows[i].yaw_err; }));

  Vec3 v2 = Vec3::Zero();
  double r2 = 0.0, p2 = 0.0;
  for (const auto& r : ranges)
    for (std::size_t i = r.begin; i < r.end; ++i) {
      const PreparedRow p = rows[i];
      v2 += p.v_err.cwiseAbs2();
      r2 += p.roll_err * p.roll_err;
      p2 += p.pitch_err * p.pitch_err;
    }
  const double nn = static_cast<double>(std::max<std::size_t>(n, 1));
  j["vel_rmse_mps"] = vec((v2 / nn).cwiseSqrt(), n > 0);
  j["roll_pitch_rmse_deg"] =
      n > 0 ? json::array({num(std::sqrt(r2 / nn) * kRadToDeg), num(std::sqrt(p2 / nn) * kRadToDeg)}) : json(nullptr);

  for (double w : o.rpe_windows_s) {
    const RpeResult r = rpe(P, ranges, [&](std::size_t i) { return a[i].t; }, w, false);
    const std::string k = "rpe_" + shortNumber(w) + "s";
    j[k + "_m"] = num(r.trans_rmse);
    j[k + "_deg"] = num(r.rot_rmse_deg);
    if (notes && r.pairs == 0) notes->push_back(k + ": the span is shorter than " + shortNumber(w) + " s");
  }
  for (double d : o.rpe_distances_m) {
    const RpeResult r = rpe(P, ranges, [&](std::size_t i) { return rows[i].path; }, d, true);
    const std::string k = "rpe_" + shortNumber(d) + "m";
    j[k + "_m"] = num(r.trans_rmse);
    j[k + "_deg"] = num(r.rot_rmse_deg);
    j[k + "_pct"] = num(r.pct_mean);
    if (notes && r.pairs == 0)
      notes->push_back(k + ": the robot travelled " + shortNumber(distance) + " m, less than " + shortNumber(d) +
                       " m (null)");
  }

  // NEES: the mean over the samples where it is available, and the fraction above the bound.
  auto nees = [&](double PreparedRow::*x, bool have, const char* key) {
    double sum = 0.0;
    std::size_t count = 0, above = 0;
    if (have)
      for (const auto& r : ranges)
        for (std::size_t i = r.begin; i < r.end; ++i) {
          const double v = rows[i].*x;
          if (!std::isfinite(v)) continue;
          sum += v;
          ++count;
          if (v > kChi2Dof3P95) ++above;
        }
    const std::string k(key);
    j[k + "_mean"] = count ? num(sum / static_cast<double>(count)) : json(nullptr);
    j[k + "_above_chi2_95"] = count ? num(static_cast<double>(above) / static_cast<double>(count)) : json(nullptr);
  };
  nees(&PreparedRow::nees_p, P.have_var_p, "nees_p");
  nees(&PreparedRow::nees_v, P.have_var_v, "nees_v");
  return j;
}

json similarityJson(const Similarity& S) {
  const Vec3 rpy = rollPitchYawFromRotation(S.R) * kRadToDeg;
  return {{"rpy_deg", vec(rpy)}, {"t_m", vec(S.t)}, {"scale", num(S.s)}};
}

/// A component of every associated sample, indexable as alignment.cpp's functions want.
template <class T, T AssociatedSample::*member>
struct Column {
  const AssocArray& a;
  std::size_t n;
  std::size_t size() const { return n; }
  T operator[](std::size_t i) const { return a[i].*member; }
};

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

// ------------------------------------------------------------------------------------------------
// RunEvaluator
// ------------------------------------------------------------------------------------------------

struct RunEvaluator::Impl {
  data::DatasetMeta meta;
  EvalOptions options;
  std::string estimator, gt_file, label;
  std::filesystem::path scratch_dir;
  AssocArray a;
  Associator assoc;
  std::optional<ContactStage> contacts;  ///< with contact estimates and a contacts.csv
  bool with_contact_estimates = false;
  bool layout_known = false, with_var_p = false, with_var_v = false;
  bool sets_known = false;
  bool finished = false;

  Impl(const data::DatasetMeta& m, data::GroundTruthSource& gt, data::ContactTruthSource* ct, std::string est,
       std::string gt_file_, const EvalOptions& o, const std::filesystem::path& dir, std::string label_)
      : meta(m),
        options(o),
        estimator(std::move(est)),
        gt_file(std::move(gt_file_)),
        label(std::move(label_)),
        scratch_dir(dir.empty() ? std::filesystem::temp_directory_path() : dir),
        a(scratch_dir, label),
        assoc(gt, (o.validate(), o.max_gap_s), [this](const AssociatedSample& s) { associated(s); }) {
    if (ct) contacts.emplace(*ct, o.contact_window_s);
  }

  void associated(const AssociatedSample& s) {
    a.push_back(s);
    if (!sets_known) setSets(s.t);
  }

  /// The metric sets: the whole span, each terrain segment (meta.segments, or the whole log
  /// labelled meta.terrain from the first associated sample `t_first` on), each terrain label.
  std::vector<SpanSet> sets;
  std::vector<data::TerrainSegment> segments;
  std::vector<std::string> label_order;
  std::map<std::string, std::size_t> label_set;  ///< label -> index in `sets`

  void setSets(double t_first) {
    sets_known = true;
    segments = meta.segments;
    if (segments.empty()) segments.push_back({t_first, kInf, meta.terrain});
    sets.push_back({TimeSpan{}});
    std::map<std::string, SpanSet> by_label;
    for (const auto& s : segments) {
      sets.push_back({TimeSpan{s.t_begin, s.t_end}});
      if (!by_label.count(s.label)) label_order.push_back(s.label);
      by_label[s.label].push_back({s.t_begin, s.t_end});
    }
    for (const auto& l : label_order) {
      label_set[l] = sets.size();
      sets.push_back(by_label[l]);
    }
    if (contacts && with_contact_estimates) contacts->setSets(sets);
  }
};

RunEvaluator::RunEvaluator(const data::DatasetMeta& meta, data::GroundTruthSource& gt, data::ContactTruthSource* contact_truth,
                           std::string estimator, std::string gt_file, const EvalOptions& options,
                           const std::filesystem::path& scratch_dir, std::string label)
    : impl_(std::make_unique<Impl>(meta, gt, contact_truth, std::move(estimator), std::move(gt_file), options, scratch_dir,
                                   std::move(label))) {}

RunEvaluator::~RunEvaluator() = default;

void RunEvaluator::addTrajectory(const data::Trajectory& rows, std::size_t begin, std::size_t end) {
  Impl& s = *impl_;
  if (s.finished) throw std::logic_error("RunEvaluator: rows after finish()");
  const std::size_t ne = rows.size();
  if (end > ne || begin > end || rows.p_w_b.size() != ne || rows.q_w_b.size() != ne || rows.v_w_b.size() != ne)
    throw std::invalid_argument("associate: trajectory blocks differ in size");
  const bool var_p = !rows.var_p.empty(), var_v = !rows.var_v.empty();
  if ((var_p && rows.var_p.size() != ne) || (var_v && rows.var_v.size() != ne))
    throw std::invalid_argument("associate: covariance blocks differ in size");
  if (!s.layout_known) {
    s.layout_known = true;
    s.with_var_p = var_p;
    s.with_var_v = var_v;
  } else if (var_p != s.with_var_p || var_v != s.with_var_v) {
    throw std::invalid_argument("RunEvaluator: the covariance blocks changed between rows");
  }
  EstimateSample e;
  for (std::size_t k = begin; k < end; ++k) {
    e.t = rows.t[k];
    e.p_w_b = rows.p_w_b[k];
    e.v_w_b = rows.v_w_b[k];
    e.q_w_b = rows.q_w_b[k];
    if (var_p) e.var_p = rows.var_p[k];
    if (var_v) e.var_v = rows.var_v[k];
    s.assoc.add(e);
  }
}

void RunEvaluator::addContacts(const data::ContactEstimates& rows, std::size_t begin, std::size_t end) {
  Impl& s = *impl_;
  if (s.finished) throw std::logic_error("RunEvaluator: rows after finish()");
  if (end > rows.size() || begin > end || rows.alpha.rows() != static_cast<Eigen::Index>(rows.feet.size()) ||
      rows.alpha.cols() != static_cast<Eigen::Index>(rows.size()))
    throw std::invalid_argument("RunEvaluator: contact blocks differ in size");
  if (!s.with_contact_estimates) {
    s.with_contact_estimates = true;
    if (s.contacts) {
      s.contacts->setFeet(rows.feet);
      if (s.sets_known) s.contacts->setSets(s.sets);
    }
  } else if (s.contacts && rows.feet != s.contacts->estimateFeet()) {
    throw std::invalid_argument("RunEvaluator: the feet changed between rows");
  }
  if (s.contacts) s.contacts->add(rows, begin, end);
}

json RunEvaluator::finish() {
  Impl& s = *impl_;
  if (s.finished) throw std::logic_error("RunEvaluator: finish() twice");
  s.finished = true;
  const EvalOptions& options = s.options;
  s.assoc.finish();
  if (s.assoc.gtTotal() < 2)
    throw InputError(ErrorKind::kMissingKey, s.gt_file, 0, 0, "the dataset has no ground truth (groundtruth.csv) to evaluate against");
  const AssocArray& a = s.a;
  if (a.size() < 2)
    throw InputError(ErrorKind::kBadValue, s.gt_file, 0, 0,
                     "the estimate '" + s.estimator + "' and the ground truth share fewer than 2 time stamps");
  std::vector<std::string> notes;
  const std::size_t n = a.size();

  // Start alignment over the first start_window_s seconds.
  std::size_t n0 = 0;
  const double t_front = a.front().t;
  while (n0 < n && a[n0].t < t_front + options.start_window_s) ++n0;
  n0 = std::max<std::size_t>(n0, 1);
  Similarity S0;
  {
    std::vector<Vec3> pe, pg;
    std::vector<Quat> qe, qg;
    for (std::size_t i = 0; i < n0; ++i) {
      const AssociatedSample x = a[i];
      pe.push_back(x.p_est);
      qe.push_back(x.q_est);
      pg.push_back(x.p_gt);
      qg.push_back(x.q_gt);
    }
    S0 = alignYawTranslationFromAttitude(pe, qe, pg, qg);
  }

  // Full-span alignments.
  const Column<Vec3, &AssociatedSample::p_est> p_est{a, n};
  const Column<Vec3, &AssociatedSample::p_gt> p_gt{a, n};
  const Column<Quat, &AssociatedSample::q_est> q_est{a, n};
  const Column<Quat, &AssociatedSample::q_gt> q_gt{a, n};
  Vec3 mean_xy = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) mean_xy += p_gt[i];
  mean_xy /= static_cast<double>(n);
  double spread2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) spread2 += (p_gt[i] - mean_xy).head<2>().squaredNorm();
  const double spread = std::sqrt(spread2 / static_cast<double>(n));
  const bool yaw_from_positions = spread >= options.min_spread_for_position_yaw_m;
  const Similarity Syt = yaw_from_positions ? detail::alignYawTranslation(p_est, p_gt)
                                            : detail::alignYawTranslationFromAttitude(p_est, q_est, p_gt, q_gt);
  if (!yaw_from_positions)
    notes.push_back("ate_m: ground truth spreads " + shortNumber(spread) + " m horizontally (< " +
                    shortNumber(options.min_spread_for_position_yaw_m) +
                    " m), so the yaw of the yaw+translation alignment comes from the attitudes");
  const Similarity Sse3 = detail::alignUmeyama(p_est, p_gt, false);
  const Similarity Ssim3 = options.with_sim3 ? detail::alignUmeyama(p_est, p_gt, true) : Similarity{};

  PreparedArray rows(s.scratch_dir, s.label);
  Prepared P{a, rows};
  P.with_sim3 = options.with_sim3;
  P.have_var_p = s.with_var_p;
  P.have_var_v = s.with_var_v;
  std::size_t nees_p_rejected = 0, nees_v_rejected = 0;
  CumulativePath path(a, options.path_step_s);
  double yaw_prev = 0.0, yaw_unwrapped = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const AssociatedSample x = a[i];
    PreparedRow r;
    const Mat3 R_est = x.q_est.toRotationMatrix(), R_gt = x.q_gt.toRotationMatrix();
    r.drift = S0.apply(x.p_est) - x.p_gt;
    r.v_err = S0.applyToVector(x.v_est) - x.v_gt;
    const Vec3 rpy_est = rollPitchYawFromRotation(S0.applyToRotation(R_est));
    const Vec3 rpy_gt = rollPitchYawFromRotation(R_gt);
    const double yaw = wrapAngle(rpy_est.z() - rpy_gt.z());
    yaw_unwrapped = i == 0 ? yaw : yaw_unwrapped + wrapAngle(yaw - yaw_prev);
    yaw_prev = yaw;
    r.yaw_err = yaw_unwrapped;
    r.roll_err = wrapAngle(rpy_est.x() - rpy_gt.x());
    r.pitch_err = wrapAngle(rpy_est.y() - rpy_gt.y());
    r.e_yt = Syt.apply(x.p_est) - x.p_gt;
    r.e_se3 = Sse3.apply(x.p_est) - x.p_gt;
    if (options.with_sim3) r.e_sim3 = Ssim3.apply(x.p_est) - x.p_gt;
    // NEES with the error rotated back into the estimator's world frame, where the covariance
    // diagonal is expressed.
    auto nees = [](const Vec3& e, const Vec3& var, std::size_t& rejected) {
      if (!(var.minCoeff() > 0.0)) {
        ++rejected;
        return kNaN;
      }
      return (e.cwiseAbs2().cwiseQuotient(var)).sum();
    };
    if (P.have_var_p) r.nees_p = nees(S0.R.transpose() * r.drift, x.var_p, nees_p_rejected);
    if (P.have_var_v) r.nees_v = nees(S0.R.transpose() * r.v_err, x.var_v, nees_v_rejected);
    r.path = path.at(x.t);
    rows.push_back(r);
  }
  if (!P.have_var_p) notes.push_back("nees_p: the trajectory has no position covariance (var_p); null");
  if (!P.have_var_v) notes.push_back("nees_v: the trajectory has no velocity covariance (var_v); null");
  if (nees_p_rejected)
    notes.push_back("nees_p: " + std::to_string(nees_p_rejected) + " samples with a non-positive variance left out");
  if (nees_v_rejected)
    notes.push_back("nees_v: " + std::to_string(nees_v_rejected) + " samples with a non-positive variance left out");
  if (!s.assoc.gtVelocityFromFile())
    notes.push_back("vel_rmse_mps: ground-truth velocity from central differences of groundtruth.csv positions");

  const std::vector<FootContacts> no_feet;
  const std::vector<FootContacts>* feet = &no_feet;
  if (s.with_contact_estimates && s.contacts) {
    feet = &s.contacts->finish(notes);
  } else if (!s.with_contact_estimates) {
    notes.push_back("contact metrics: the run has no contact estimates; null");
  } else {
    notes.push_back("contact metrics: the dataset has no contacts.csv ground truth; null");
  }

  json out;
  out["estimator"] = s.estimator;
  TrajectoryMetricsCache cache;
  out["overall"] = metricsFor(P, 0, s.sets[0], options, feet, &notes, cache);
  out["overall"]["t_begin"] = a.front().t;
  out["overall"]["t_end"] = a.back().t;

  json segs = json::array();
  for (std::size_t i = 0; i < s.segments.size(); ++i) {
    const auto& seg = s.segments[i];
    json js;
    js["label"] = seg.label;
    js["t_begin"] = num(seg.t_begin);
    js["t_end"] = std::isfinite(seg.t_end) ? json(seg.t_end) : json(a.back().t);
    js.update(metricsFor(P, 1 + i, s.sets[1 + i], options, feet, nullptr, cache));
    segs.push_back(js);
  }
  out["segments"] = segs;
  json terrains = json::object();
  for (const auto& l : s.label_order) {
    const std::size_t k = s.label_set.at(l);
    terrains[l] = metricsFor(P, k, s.sets[k], options, feet, nullptr, cache);
  }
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
      {"gt_samples", s.assoc.gtTotal()},
      {"used", n},
      {"skipped_outside_estimate", s.assoc.skippedOutside()},
      {"skipped_in_gap", s.assoc.skippedInGap()},
      {"max_gap_s", options.max_gap_s},
      {"gt_velocity", s.assoc.gtVelocityFromFile() ? "groundtruth.csv" : "central differences of positions"},
      {"t_begin", a.front().t},
      {"t_end", a.back().t},
  };
  out["options"] = {{"start_window_s", options.start_window_s},   {"max_gap_s", options.max_gap_s},
                    {"rpe_windows_s", options.rpe_windows_s},     {"rpe_distances_m", options.rpe_distances_m},
                    {"path_step_s", options.path_step_s},         {"min_distance_for_pct_m", options.min_distance_for_pct_m},
                    {"min_spread_for_position_yaw_m", options.min_spread_for_position_yaw_m},
                    {"with_sim3", options.with_sim3},             {"contact_window_s", options.contact_window_s}};
  out["notes"] = notes;
  return out;
}

json evaluateRun(const data::Dataset& dataset, const data::Trajectory& trajectory, const data::ContactEstimates* contacts,
                 const EvalOptions& options) {
  options.validate();
  const std::string gt_file = (dataset.dir / "groundtruth.csv").string();
  if (!dataset.groundtruth || dataset.groundtruth->size() < 2)
    throw InputError(ErrorKind::kMissingKey, gt_file, 0, 0, "the dataset has no ground truth (groundtruth.csv) to evaluate against");
  data::GroundTruthStreamSource gt(*dataset.groundtruth);
  std::optional<data::ContactStreamSource> ct;
  if (dataset.contacts) ct.emplace(*dataset.contacts);
  RunEvaluator ev(dataset.meta, gt, ct ? &*ct : nullptr, trajectory.estimator, gt_file, options);
  ev.addTrajectory(trajectory, 0, trajectory.size());
  if (contacts) ev.addContacts(*contacts, 0, contacts->size());
  return ev.finish();
}

}  // namespace proprio::eval
