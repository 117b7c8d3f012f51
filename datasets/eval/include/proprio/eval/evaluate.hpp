// Metrics of one estimator run against a dataset's ground truth (docs/evaluation.md).
//
// evaluateRun() associates the estimate with the ground truth (association.hpp), aligns it
// (alignment.hpp) and computes every metric over the whole common span ("overall"), over each
// terrain segment of meta.yaml ("segments"; one segment = the whole span with meta.terrain when
// the dataset has none) and over the union of the segments of each terrain label ("terrains").
//
// Alignments and which metric uses which (all map the estimate into the ground-truth world):
//   start  yaw + translation from the first `start_window_s` seconds (attitude yaw, mean
//          translation): "drift" is  d(t) = S_start(p_est(t)) - p_gt(t),  the error of an
//          estimator that starts where the truth starts. Used by: final/max drift, xy drift,
//          z drift rate, drift % of distance, yaw drift, velocity RMSE, NEES.
//   yaw_translation  4-DoF least squares over the whole span (position-based, or attitude-based
//          when the ground truth spreads less than `min_spread_for_position_yaw_m`): ate_m.
//   se3 / sim3  Umeyama over the whole span: ate_se3_m, ate_sim3_m.
//   RPE, roll/pitch RMSE: invariant to these alignments (none needed).
// Over a span [a, b) drift metrics are increments, d(t) - d(a): the drift accumulated inside the
// span (for "overall", a is the first associated sample, where d is ~0 by construction).
//
// Every metric that does not apply (no covariance, no contacts, robot did not travel far enough
// for a distance window) is JSON null and explained in "notes"; no NaN is ever written.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/outputs.hpp"
#include "proprio/datasets/stream.hpp"

namespace proprio::eval {

struct EvalOptions {
  double start_window_s = 1.0;     ///< [s] span of the start alignment (> 0)
  double max_gap_s = 0.05;         ///< [s] longest estimate step interpolated across (> 0)
  std::vector<double> rpe_windows_s{1.0, 10.0};    ///< [s] time windows of the RPE (each > 0)
  std::vector<double> rpe_distances_m{1.0, 5.0};   ///< [m] distance windows of the RPE (each > 0)
  /// [s] the path length ("distance travelled") is the length of the ground-truth polyline
  /// through key points every path_step_s, each the mean position over +-path_step_s/2; this
  /// removes gait sway and mocap noise (> 0).
  double path_step_s = 1.0;
  double min_distance_for_pct_m = 1.0;  ///< [m] drift % of distance is null below this distance
  /// [m] RMS horizontal spread of the ground truth below which the full-span yaw is taken from
  /// the attitudes instead of the positions (a robot trotting in place).
  double min_spread_for_position_yaw_m = 0.5;
  bool with_sim3 = true;             ///< also report the Sim(3) ATE and scale
  double contact_window_s = 0.1;     ///< [s] an estimated contact event matches a true one within this
  void validate() const;
};

/// Evaluates one estimator's output. `contacts` may be null (no contact metrics). Throws
/// InputError(kMissingKey) when the dataset has no ground truth, kBadValue when the estimate and
/// the ground truth do not overlap in time, kBadOption for bad options.
///
/// Returns {"estimator", "overall": {...}, "segments": [{"label", "t_begin", "t_end", ...}],
/// "terrains": {label: {...}}, "alignment": {...}, "association": {...}, "options": {...},
/// "notes": [...]}; the metric keys are listed in docs/evaluation.md. The same numbers, bit for
/// bit, as a RunEvaluator fed the same rows (this is one).
nlohmann::json evaluateRun(const data::Dataset& dataset, const data::Trajectory& trajectory,
                           const data::ContactEstimates* contacts /*nullable*/, const EvalOptions& options = {});

/// evaluateRun while an estimator runs: its rows are added in time order as they are produced,
/// the ground truth and the true contacts are pulled from their sources as far as the rows reach,
/// and finish() returns the metrics. Memory does not grow with the log but for a few numbers per
/// true stance (the contact latencies, 32 bytes per stance and foot): the samples at ground-truth
/// rate that the whole-span metrics need (alignments, ATE, slopes, RPE) are kept in an unnamed
/// temporary file in `scratch_dir` (about 0.4 kB per ground-truth sample: 350 MB per hour at 250
/// Hz; it disappears with the evaluator), and the contact metrics are computed as the rows come.
/// Not thread-safe: one thread feeds and finishes it.
class RunEvaluator {
 public:
  /// `meta`: the dataset's (segments, terrain); `contact_truth` null when the dataset has no
  /// contacts.csv; `estimator` is the "estimator" of the result; `gt_file` names groundtruth.csv
  /// in errors; `label` names what I/O errors of the temporary file concern (never its path).
  /// Throws kBadOption for bad options.
  RunEvaluator(const data::DatasetMeta& meta, data::GroundTruthSource& gt, data::ContactTruthSource* contact_truth,
               std::string estimator, std::string gt_file, const EvalOptions& options = {},
               const std::filesystem::path& scratch_dir = {}, std::string label = "metrics");
  ~RunEvaluator();
  RunEvaluator(const RunEvaluator&) = delete;
  RunEvaluator& operator=(const RunEvaluator&) = delete;

  /// Rows [begin, end) of the trajectory (after the rows added before; its optional var_p and
  /// var_v blocks present in every call or in none).
  void addTrajectory(const data::Trajectory& rows, std::size_t begin, std::size_t end);
  /// Rows [begin, end) of the contact estimates (the same feet in every call). Never called: the
  /// run has no contact estimates.
  void addContacts(const data::ContactEstimates& rows, std::size_t begin, std::size_t end);
  /// After the last rows: reads the sources to their ends and computes the metrics (evaluateRun's
  /// result and errors). Call once.
  nlohmann::json finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proprio::eval
