// Scenario events (events.hpp, SIMULATION.md §13).
#include "proprio/sim/events.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

namespace proprio::sim {

namespace {

[[noreturn]] void badEvent(std::string_view spec, const std::string& msg) {
  throw InputError(ErrorKind::kBadOption, "--event", 0, 0, "'" + std::string(spec) + "': " + msg);
}

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(out);
}

}  // namespace

const char* eventKindName(EventKind k) {
  return k == EventKind::kPush ? "push" : k == EventKind::kSlip ? "slip" : "lift";
}

std::string eventProblem(const SimEvent& e) {
  if (!(std::isfinite(e.t_s) && e.t_s >= 0.0)) return "'t' must be >= 0 [s]";
  if (e.kind == EventKind::kPush) {
    if (!(e.duration_s > 0.0 && e.duration_s <= 0.2)) return "'duration' must be in (0, 0.2] [s]";
    const double n = e.dv_w_mps.norm();
    if (!(n > 0.0 && n <= 3.0)) return "'dv' must have a norm in (0, 3] [m/s]";
  } else if (e.kind == EventKind::kLift) {
    if (!(e.duration_s > 0.0 && e.duration_s <= 2.0)) return "'duration' must be in (0, 2] [s]";
    if (!(e.height_m > 0.0 && e.height_m <= 0.3)) return "'height' must be in (0, 0.3] [m]";
  } else {
    if (!(e.duration_s > 0.0 && e.duration_s <= 0.4)) return "'duration' must be in (0, 0.4] [s] (within a stance)";
    if (e.leg.empty()) return "'leg' is required (a leg of the robot)";
    if (e.friction != 0.0) {
      if (e.distance_w_m != Vec3::Zero()) return "'distance' (a sliding ground) and 'friction' (a slippery patch) exclude each other";
      if (!(e.friction >= 0.01 && e.friction <= 0.5)) return "'friction' must be in [0.01, 0.5]";
      return "";
    }
    const double n = e.distance_w_m.norm();
    if (!(n > 0.0 && n <= 0.5) || e.distance_w_m.z() != 0.0) return "'distance' must be x, y with a norm in (0, 0.5] [m]";
  }
  return "";
}

SimEvent parseEvent(std::string_view spec) {
  const std::size_t colon = spec.find(':');
  if (colon == std::string_view::npos) badEvent(spec, "expected KIND:key=value,... (kinds: push, slip, lift)");
  const std::string kind(spec.substr(0, colon));
  SimEvent e;
  if (kind == "push") {
    e.kind = EventKind::kPush;
    e.duration_s = 0.02;
  } else if (kind == "slip") {
    e.kind = EventKind::kSlip;
    e.duration_s = 0.25;
  } else if (kind == "lift") {
    e.kind = EventKind::kLift;
    e.duration_s = 0.5;
  } else {
    badEvent(spec, "unknown event kind '" + kind + "' (one of push, slip, lift)");
  }
  // key=value tokens; a token without '=' continues the previous key's vector.
  std::vector<std::pair<std::string, std::vector<std::string>>> kv;
  std::stringstream ss{std::string(spec.substr(colon + 1))};
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    const std::size_t eq = tok.find('=');
    if (eq == std::string::npos) {
      if (kv.empty()) badEvent(spec, "expected key=value, got '" + tok + "'");
      kv.back().second.push_back(tok);
    } else {
      kv.push_back({tok.substr(0, eq), {tok.substr(eq + 1)}});
    }
  }
  bool have_t = false, have_vec = false;
  for (const auto& [key, vals] : kv) {
    const auto scalar = [&, &key = key, &vals = vals]() {
      double v = 0.0;
      if (vals.size() != 1 || !parseNumber(vals[0], v)) badEvent(spec, "'" + key + "': expected one number");
      return v;
    };
    const auto vec = [&, &key = key, &vals = vals](int n) {
      Vec3 v = Vec3::Zero();
      if (static_cast<int>(vals.size()) != n) badEvent(spec, "'" + key + "': expected " + std::to_string(n) + " numbers");
      for (int i = 0; i < n; ++i)
        if (!parseNumber(vals[static_cast<std::size_t>(i)], v[i])) badEvent(spec, "'" + key + "': expected numbers");
      return v;
    };
    if (key == "t") {
      e.t_s = scalar();
      have_t = true;
    } else if (key == "duration") {
      e.duration_s = scalar();
    } else if (key == "dv" && e.kind == EventKind::kPush) {
      e.dv_w_mps = vec(3);
      have_vec = true;
    } else if (key == "distance" && e.kind == EventKind::kSlip) {
      e.distance_w_m = vec(2);
      have_vec = true;
    } else if (key == "friction" && e.kind == EventKind::kSlip) {
      e.friction = scalar();
      if (e.friction == 0.0) badEvent(spec, "'friction' must be in [0.01, 0.5]");
      have_vec = true;
    } else if (key == "height" && e.kind == EventKind::kLift) {
      e.height_m = scalar();
    } else if (key == "leg" && e.kind == EventKind::kSlip) {
      if (vals.size() != 1) badEvent(spec, "'leg': expected one leg name");
      e.leg = vals[0];
    } else {
      badEvent(spec, "unknown key '" + key + "' for " + kind);
    }
  }
  if (!have_t) badEvent(spec, "'t' is required");
  if (!have_vec && e.kind != EventKind::kLift) badEvent(spec, e.kind == EventKind::kPush ? "'dv' is required" : "'distance' or 'friction' is required");
  if (const std::string p = eventProblem(e); !p.empty()) badEvent(spec, p);
  return e;
}

std::vector<SimEvent> readEventSpec(const std::filesystem::path& file) {
  const std::string name = file.string();
  const YAML::Node root = yaml::loadFile(file);
  if (!root.IsMap()) throw yaml::errorAt(root, name, ErrorKind::kBadValue, "expected a map with the key 'events'");
  yaml::rejectUnknownKeys(root, {"events"}, name, "the event spec");
  const YAML::Node list = yaml::require(root, "events", name);
  if (!list.IsSequence() || list.size() == 0)
    throw yaml::errorAt(list, name, ErrorKind::kBadValue, "'events': expected a non-empty list of events");
  std::vector<SimEvent> out;
  for (const YAML::Node& n : list) {
    if (!n.IsMap()) throw yaml::errorAt(n, name, ErrorKind::kBadValue, "an event: expected a map with 'kind' and 't'");
    const YAML::Node kind = yaml::require(n, "kind", name);
    const auto kind_s = yaml::as<std::string>(kind, name, "kind", "an event kind");
    SimEvent e;
    if (kind_s == "push") {
      e.kind = EventKind::kPush;
      e.duration_s = 0.02;
      yaml::rejectUnknownKeys(n, {"kind", "t", "duration", "dv"}, name, "a push");
      double dv[3];
      yaml::asVec3(yaml::require(n, "dv", name), name, "dv", dv);
      e.dv_w_mps = Vec3(dv[0], dv[1], dv[2]);
    } else if (kind_s == "slip") {
      e.kind = EventKind::kSlip;
      e.duration_s = 0.25;
      yaml::rejectUnknownKeys(n, {"kind", "t", "duration", "leg", "distance", "friction"}, name, "a slip");
      e.leg = yaml::as<std::string>(yaml::require(n, "leg", name), name, "leg", "a leg name");
      if (n["friction"] && !n["distance"]) {
        e.friction = yaml::asFiniteDouble(n["friction"], name, "friction");
        if (e.friction == 0.0) throw yaml::errorAt(n["friction"], name, ErrorKind::kBadValue, "'friction' must be in [0.01, 0.5]");
      } else {
        const YAML::Node d = yaml::require(n, "distance", name);
        if (!d.IsSequence() || d.size() != 2)
          throw yaml::errorAt(d, name, ErrorKind::kBadValue, "'distance': expected [x, y] [m]");
        e.distance_w_m = Vec3(yaml::asFiniteDouble(d[0], name, "distance"), yaml::asFiniteDouble(d[1], name, "distance"), 0.0);
        if (n["friction"]) e.friction = yaml::asFiniteDouble(n["friction"], name, "friction");
      }
    } else if (kind_s == "lift") {
      e.kind = EventKind::kLift;
      e.duration_s = 0.5;
      yaml::rejectUnknownKeys(n, {"kind", "t", "duration", "height"}, name, "a lift");
      if (n["height"]) e.height_m = yaml::asFiniteDouble(n["height"], name, "height");
    } else {
      throw yaml::errorAt(kind, name, ErrorKind::kBadValue, "unknown event kind '" + kind_s + "' (one of push, slip, lift)");
    }
    e.t_s = yaml::asFiniteDouble(yaml::require(n, "t", name), name, "t");
    if (n["duration"]) e.duration_s = yaml::asFiniteDouble(n["duration"], name, "duration");
    if (const std::string p = eventProblem(e); !p.empty()) throw yaml::errorAt(n, name, ErrorKind::kBadValue, p);
    out.push_back(e);
  }
  return out;
}

EventSchedule::EventSchedule(std::vector<SimEvent> events, const std::vector<std::string>& leg_names)
    : events_(std::move(events)), lift_z0_(events_.size(), std::nan("")) {
  for (const SimEvent& e : events_) {
    if (const std::string p = eventProblem(e); !p.empty())
      throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, std::string(eventKindName(e.kind)) + " event: " + p);
    if (e.kind != EventKind::kSlip) continue;
    const auto it = std::find(leg_names.begin(), leg_names.end(), e.leg);
    if (it == leg_names.end()) {
      std::string legs;
      for (const auto& l : leg_names) legs += (legs.empty() ? "" : ", ") + l;
      throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, "slip event: unknown leg '" + e.leg + "' (one of " + legs + ")");
    }
    Slip s;
    s.leg = static_cast<int>(it - leg_names.begin());
    s.t_s = e.t_s;
    s.duration_s = e.duration_s;
    s.v_w = e.distance_w_m / e.duration_s;
    s.friction = e.friction;
    slips_.push_back(s);
  }
}

bool EventSchedule::hasSlip() const { return !slips_.empty(); }

namespace {

/// smoothstep over [0, 1] of x (clamped) and its derivative in x.
void smoothstep(double x, double& s, double& ds) {
  if (x <= 0.0 || x >= 1.0) {
    s = x <= 0.0 ? 0.0 : 1.0;
    ds = 0.0;
    return;
  }
  s = x * x * (3.0 - 2.0 * x);
  ds = 6.0 * x * (1.0 - x);
}

}  // namespace

Vec3 EventSchedule::baseForce_w(double t, double robot_mass_kg, double g_mps2, double z_w_m, double vz_w_mps) {
  Vec3 F = Vec3::Zero();
  for (std::size_t i = 0; i < events_.size(); ++i) {
    const SimEvent& e = events_[i];
    if (e.kind == EventKind::kPush && t >= e.t_s && t < e.t_s + e.duration_s) F += robot_mass_kg * e.dv_w_mps / e.duration_s;
    if (e.kind != EventKind::kLift || t < e.t_s || t >= e.t_s + e.duration_s + 2.0 * kLiftRampS) continue;
    if (std::isnan(lift_z0_[i])) lift_z0_[i] = z_w_m;
    // w = s: up over the first ramp, 1 over the hold, down over the second ramp.
    const double tau = t - e.t_s, T = kLiftRampS;
    double s = 1.0, ds = 0.0;
    if (tau < T) {
      smoothstep(tau / T, s, ds);
      ds /= T;
    } else if (tau >= T + e.duration_s) {
      smoothstep((tau - T - e.duration_s) / T, s, ds);
      s = 1.0 - s;
      ds = -ds / T;
    }
    const double wn = 2.0 * std::numbers::pi * kLiftFreqHz, kp = wn * wn, kd = 2.0 * kLiftDamping * wn;
    const double z_sp = lift_z0_[i] + e.height_m * s, dz_sp = e.height_m * ds;
    F.z() += s * robot_mass_kg * (g_mps2 + kp * (z_sp - z_w_m) + kd * (dz_sp - vz_w_mps));
  }
  return F;
}

bool EventSchedule::active(Slip& s, double t, bool in_contact) {
  if (s.start < 0.0 && t >= s.t_s && in_contact && !s.was_in_contact) s.start = t;
  s.was_in_contact = in_contact;
  return s.start >= 0.0 && t < s.start + s.duration_s;
}

Vec3 EventSchedule::groundVelocity_w(int leg, double t, bool in_contact) {
  Vec3 v = Vec3::Zero();
  for (Slip& s : slips_)
    if (s.leg == leg && active(s, t, in_contact)) v += s.v_w;
  return v;
}

double EventSchedule::patchFriction(int leg, double t, bool in_contact) {
  double mu = std::nan("");
  for (Slip& s : slips_)
    if (s.leg == leg && active(s, t, in_contact) && s.friction > 0.0) mu = std::isnan(mu) ? s.friction : std::min(mu, s.friction);
  return mu;
}

}  // namespace proprio::sim
