#include "proprio/datasets/faults.hpp"

#include <algorithm>
#include <cmath>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

namespace proprio::data {

namespace {

struct KindName {
  FaultKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {FaultKind::kImuGap, "imu_gap"},
    {FaultKind::kJointGap, "joint_gap"},
    {FaultKind::kClockJump, "clock_jump"},
    {FaultKind::kStuckEncoder, "stuck_encoder"},
    {FaultKind::kEncoderSpike, "encoder_spike"},
    {FaultKind::kDeadTorque, "dead_torque"},
    {FaultKind::kGyroSaturation, "gyro_saturation"},
    {FaultKind::kAccSaturation, "acc_saturation"},
};

bool hasDuration(FaultKind k) {
  return k != FaultKind::kClockJump && k != FaultKind::kEncoderSpike;
}
bool hasJoint(FaultKind k) {
  return k == FaultKind::kStuckEncoder || k == FaultKind::kEncoderSpike || k == FaultKind::kDeadTorque;
}
bool hasValue(FaultKind k) {
  return k == FaultKind::kEncoderSpike || k == FaultKind::kGyroSaturation || k == FaultKind::kAccSaturation;
}

InputError bad(const std::string& spec, const Fault& f, const std::string& what) {
  return InputError(ErrorKind::kBadOption, spec, 0, 0, std::string(faultKindName(f.kind)) + " at t = " +
                                                                  std::to_string(f.t_s) + " s: " + what);
}

/// Keeps the rows whose stamp is outside [t0, t1) (IMU).
std::size_t removeImu(ImuStream& s, double t0, double t1) {
  ImuStream out;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s.t[k] >= t0 && s.t[k] < t1) continue;
    out.t.push_back(s.t[k]);
    out.gyro.push_back(s.gyro[k]);
    out.acc.push_back(s.acc[k]);
  }
  const std::size_t removed = s.size() - out.size();
  s = std::move(out);
  return removed;
}

std::size_t removeJoints(JointStream& s, double t0, double t1) {
  std::vector<Eigen::Index> keep;
  for (std::size_t k = 0; k < s.size(); ++k)
    if (!(s.t[k] >= t0 && s.t[k] < t1)) keep.push_back(static_cast<Eigen::Index>(k));
  JointStream out;
  const auto n = static_cast<Eigen::Index>(keep.size());
  out.q.resize(s.q.rows(), n);
  out.qd.resize(s.qd.rows(), n);
  out.tau.resize(s.tau.rows(), n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.t.push_back(s.t[static_cast<std::size_t>(keep[static_cast<std::size_t>(i)])]);
    out.q.col(i) = s.q.col(keep[static_cast<std::size_t>(i)]);
    out.qd.col(i) = s.qd.col(keep[static_cast<std::size_t>(i)]);
    out.tau.col(i) = s.tau.col(keep[static_cast<std::size_t>(i)]);
  }
  const std::size_t removed = s.size() - out.size();
  s = std::move(out);
  return removed;
}

template <class Stream>
std::size_t shift(Stream& s, double t0, double by) {
  std::size_t n = 0;
  for (double& t : s.t)
    if (t >= t0) {
      t += by;
      ++n;
    }
  return n;
}

/// Rows of a stamp vector in [t0, t1).
template <class F>
std::size_t forRows(const std::vector<double>& t, double t0, double t1, F&& f) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t0 && t[k] < t1) {
      f(static_cast<Eigen::Index>(k));
      ++n;
    }
  return n;
}

}  // namespace

const char* faultKindName(FaultKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.name;
  return "?";
}

std::vector<Fault> readFaultSpec(const std::filesystem::path& file) {
  const std::string name = file.string();
  const YAML::Node root = yaml::loadFile(file);
  if (!root.IsMap()) throw yaml::errorAt(root, name, ErrorKind::kBadValue, "expected a map with the key 'faults'");
  yaml::rejectUnknownKeys(root, {"faults"}, name, "the fault spec");
  const YAML::Node list = yaml::require(root, "faults", name);
  if (!list.IsSequence() || list.size() == 0)
    throw yaml::errorAt(list, name, ErrorKind::kBadValue, "'faults': expected a non-empty list of faults");
  std::vector<Fault> out;
  for (const YAML::Node& n : list) {
    if (!n.IsMap()) throw yaml::errorAt(n, name, ErrorKind::kBadValue, "a fault: expected a map with 'kind' and 't'");
    yaml::rejectUnknownKeys(n, {"kind", "t", "duration", "joint", "value", "jump"}, name, "a fault");
    Fault f;
    const YAML::Node kind = yaml::require(n, "kind", name);
    const auto kind_s = yaml::as<std::string>(kind, name, "kind", "a fault kind");
    const auto* it = std::find_if(std::begin(kKinds), std::end(kKinds), [&](const KindName& k) { return kind_s == k.name; });
    if (it == std::end(kKinds)) {
      std::string kinds;
      for (const auto& k : kKinds) kinds += std::string(kinds.empty() ? "" : ", ") + k.name;
      throw yaml::errorAt(kind, name, ErrorKind::kBadValue, "unknown fault kind '" + kind_s + "' (one of " + kinds + ")");
    }
    f.kind = it->kind;
    const YAML::Node t = yaml::require(n, "t", name);
    f.t_s = yaml::asFiniteDouble(t, name, "t");
    if (f.t_s < 0.0) throw yaml::errorAt(t, name, ErrorKind::kBadValue, "'t' must be >= 0 [s from the log's start]");
    const auto positive = [&](const char* key, double& v) {
      const YAML::Node x = yaml::require(n, key, name);
      v = yaml::asFiniteDouble(x, name, key);
      if (!(v > 0.0)) throw yaml::errorAt(x, name, ErrorKind::kBadValue, std::string("'") + key + "' must be > 0");
    };
    const auto unexpected = [&](const char* key) {
      if (n[key]) throw yaml::errorAt(n[key], name, ErrorKind::kBadValue, std::string("'") + key + "' does not apply to " + kind_s);
    };
    if (hasDuration(f.kind)) positive("duration", f.duration_s); else unexpected("duration");
    if (f.kind == FaultKind::kClockJump) positive("jump", f.value); else unexpected("jump");
    if (hasJoint(f.kind)) f.joint = yaml::as<std::string>(yaml::require(n, "joint", name), name, "joint", "a joint name");
    else unexpected("joint");
    if (f.kind == FaultKind::kEncoderSpike) {
      const YAML::Node x = yaml::require(n, "value", name);
      f.value = yaml::asFiniteDouble(x, name, "value");
      if (f.value == 0.0) throw yaml::errorAt(x, name, ErrorKind::kBadValue, "'value' must not be 0 [rad]");
    } else if (hasValue(f.kind)) {
      positive("value", f.value);
    } else if (f.kind != FaultKind::kClockJump) {
      unexpected("value");
    }
    out.push_back(f);
  }
  return out;
}

Dataset injectFaults(const Dataset& in, const std::vector<Fault>& faults, std::vector<FaultEffect>* effects,
                     const std::string& spec_name) {
  Dataset out = in;
  if (in.imu.size() == 0) throw InputError(ErrorKind::kBadOption, spec_name, 0, 0, "the log has no IMU rows");
  const double t_first = in.imu.t.front();
  for (const Fault& f : faults) {
    const double t0 = t_first + f.t_s, t1 = t0 + f.duration_s;
    if (t0 > in.imu.t.back()) throw bad(spec_name, f, "starts after the log's end (" + std::to_string(in.imu.t.back() - t_first) + " s)");
    Eigen::Index j = -1;
    if (hasJoint(f.kind) && !(f.kind == FaultKind::kDeadTorque && f.joint == "all")) {
      const auto& names = in.robot->jointNames();
      const auto it = std::find(names.begin(), names.end(), f.joint);
      if (it == names.end()) throw bad(spec_name, f, "unknown joint '" + f.joint + "'");
      j = static_cast<Eigen::Index>(it - names.begin());
    }
    FaultEffect e;
    e.fault = f;
    JointStream& js = out.joints;
    switch (f.kind) {
      case FaultKind::kImuGap:
        e.imu_rows = removeImu(out.imu, t0, t1);
        break;
      case FaultKind::kJointGap:
        e.joint_rows = removeJoints(js, t0, t1);
        break;
      case FaultKind::kClockJump:
        e.imu_rows = shift(out.imu, t0, f.value);
        e.joint_rows = shift(js, t0, f.value);
        if (out.groundtruth) shift(*out.groundtruth, t0, f.value);
        if (out.contacts) shift(*out.contacts, t0, f.value);
        break;
      case FaultKind::kStuckEncoder: {
        // The reading of the last row before the fault, held; its velocity reads zero.
        const auto first = std::lower_bound(js.t.begin(), js.t.end(), t0) - js.t.begin();
        const double q_held = js.q(j, std::max<Eigen::Index>(0, first - 1));
        e.joint_rows = forRows(js.t, t0, t1, [&](Eigen::Index k) {
          js.q(j, k) = q_held;
          js.qd(j, k) = 0.0;
        });
        break;
      }
      case FaultKind::kEncoderSpike: {
        const auto k = std::lower_bound(js.t.begin(), js.t.end(), t0) - js.t.begin();
        if (k < static_cast<Eigen::Index>(js.size())) {
          js.q(j, k) += f.value;
          e.joint_rows = 1;
        }
        break;
      }
      case FaultKind::kDeadTorque:
        e.joint_rows = forRows(js.t, t0, t1, [&](Eigen::Index k) {
          if (j < 0)
            js.tau.col(k).setZero();
          else
            js.tau(j, k) = 0.0;
        });
        break;
      case FaultKind::kGyroSaturation:
        e.imu_rows = forRows(out.imu.t, t0, t1, [&](Eigen::Index k) {
          Vec3& g = out.imu.gyro[static_cast<std::size_t>(k)];
          g = g.cwiseMax(-f.value).cwiseMin(f.value);
        });
        break;
      case FaultKind::kAccSaturation:
        e.imu_rows = forRows(out.imu.t, t0, t1, [&](Eigen::Index k) {
          Vec3& a = out.imu.acc[static_cast<std::size_t>(k)];
          a = a.cwiseMax(-f.value).cwiseMin(f.value);
        });
        break;
    }
    if (effects) effects->push_back(e);
  }
  return out;
}

}  // namespace proprio::data
