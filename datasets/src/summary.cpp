// summarize(): per-stream rows, span, median rate, largest step and gaps.
#include <algorithm>

#include "proprio/datasets/io.hpp"

namespace proprio::data {

namespace {

StreamSummary summarizeStream(const std::string& file, std::vector<std::string> columns, const std::vector<double>& t) {
  StreamSummary s;
  s.file = file;
  s.columns = std::move(columns);
  s.rows = t.size();
  if (t.empty()) return s;
  s.t_first = t.front();
  s.t_last = t.back();
  if (t.size() < 2) return s;
  std::vector<double> dt(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) dt[k - 1] = t[k] - t[k - 1];
  s.max_dt = *std::max_element(dt.begin(), dt.end());
  // Median step (lower median for an even count, so the result is one of the steps).
  std::vector<double> sorted = dt;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>((sorted.size() - 1) / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  const double median = *mid;
  s.rate_hz = median > 0.0 ? 1.0 / median : 0.0;
  const double threshold = 1.5 * median;
  for (std::size_t k = 0; k < dt.size(); ++k)
    if (dt[k] > threshold) s.gaps.emplace_back(t[k], t[k + 1]);
  return s;
}

std::vector<std::string> vec3Columns(std::initializer_list<const char*> names) { return {names.begin(), names.end()}; }

}  // namespace

DatasetSummary summarize(const Dataset& ds) {
  DatasetSummary out;
  out.streams.push_back(summarizeStream("imu.csv", vec3Columns({"t", "gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z"}), ds.imu.t));
  std::vector<std::string> jc{"t"};
  if (ds.robot) {
    for (const auto& j : ds.robot->jointNames())
      for (const char* s : {".q", ".qd", ".tau"})
        if (ds.joints.has_tau || std::string(s) != ".tau") jc.push_back(j + s);
  }
  out.streams.push_back(summarizeStream("joints.csv", jc, ds.joints.t));
  if (ds.feet && ds.robot) {
    std::vector<std::string> fc{"t"};
    for (const auto& leg : ds.robot->legs()) {
      if (ds.feet->has_force) fc.push_back(leg.name + ".force");
      if (ds.feet->has_contact) fc.push_back(leg.name + ".contact");
    }
    out.streams.push_back(summarizeStream("feet.csv", fc, ds.feet->t));
  }
  if (ds.groundtruth) {
    std::vector<std::string> gc = vec3Columns({"t", "px", "py", "pz", "qw", "qx", "qy", "qz"});
    if (ds.groundtruth->hasVelocity()) gc.insert(gc.end(), {"vx", "vy", "vz"});
    out.streams.push_back(summarizeStream("groundtruth.csv", gc, ds.groundtruth->t));
  }
  if (ds.contacts) {
    std::vector<std::string> cc{"t"};
    for (const auto& f : ds.contacts->feet)
      for (const char* s : {".contact", ".fx", ".fy", ".fz"}) cc.push_back(f + s);
    out.streams.push_back(summarizeStream("contacts.csv", cc, ds.contacts->t));
  }
  if (!ds.imu.t.empty() && !ds.joints.t.empty()) {
    out.t_begin = std::max(ds.imu.t.front(), ds.joints.t.front());
    out.t_end = std::min(ds.imu.t.back(), ds.joints.t.back());
  }
  return out;
}

}  // namespace proprio::data
