// What both engines write: the log's buffers, the per-foot terrain truth and ground statistics,
// and meta.yaml (terrain segments with their ground parameters, description, provenance).
// Internal header of proprio::sim.
#pragma once

#include <memory>
#include <string>

#include "proprio/sim/simulator.hpp"

namespace proprio::sim::detail {

/// Sizes every stream of the dataset and every truth vector for n samples of `model`.
void allocateLog(SimResult& res, std::shared_ptr<const RobotModel> model, std::size_t n);

/// Shortest round-trip text of a double.
std::string shortest(double v);

/// The secant stiffness of a ground kind at load F [N] (GroundStats::secant_stiffness_npm); the
/// home engine's kFoam uses the SLS foam's static law `sls_compression(F)`.
double secantStiffness(const GroundKind& kind, double F, Engine engine, const std::function<double(double)>& sls_compression);

/// Ground statistics per kind from the truth (contact flags, forces, sinkage, terrain labels).
void groundStats(SimResult& res, Engine engine, const std::function<double(double)>& sls_compression);
/// feet.csv of the log (res.dataset.feet): per sample and foot the foot force sensor's reading of
/// the true ground force |F_w_foot| (FootForceSensor, seed o.seed) and the true contact flag.
void footSensorLog(SimResult& res, const SimOptions& o);

/// meta.yaml of a scenario run (both engines; the legacy home runs keep their own meta):
/// terrain label, segments (the kind under the base origin) with each kind's parameters, the
/// per-foot segments, description and provenance.
void scenarioMeta(SimResult& res, const SimOptions& o, const std::string& imu_name, const data::DatasetMeta& base_meta);

}  // namespace proprio::sim::detail
