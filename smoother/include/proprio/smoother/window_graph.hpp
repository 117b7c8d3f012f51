// The factor graph of a fixed-lag (or batch) smoother: keyframe variables in time order, the
// factors between them as typed records, one Ceres problem, Schur-complement marginalization of
// the oldest keyframe, and the recursive marginal information of the newest keyframe.
//
// Generic in the variables: a keyframe is any block with a TangentManifold (factors/
// state_manifold.hpp); navigation states (16 doubles) are handed to Ceres split into a quaternion
// and a Euclidean block (factors/split_state.hpp). The linear-Gaussian tests drive the same class
// with VectorManifold blocks and LinearGaussianFactor.
//
// Marginalization of the oldest keyframe K (marginalizeOldest): every factor touching K is
// linearised at the current values and K is eliminated by the Schur complement
// (factors/marginalization.hpp); the result is a LinearizedPriorFactor on the other variables
// those factors touch, added to the window as a marginal prior. Exact for linear-Gaussian
// factors: the window's solution then equals the batch solution of all factors so far.
//
// Auxiliary variables (e.g. the smoother's stance blocks: a foothold and its ground's compliance)
// live in the window beside the keyframes. Each is anchored to a keyframe (setAnchor) and is
// marginalized together with it: when the oldest keyframe K is marginalized, so is every
// auxiliary variable anchored to K.
//
// Recursive information of the frontier (updateRecursiveInformation, after the factors of a step
// have been added): the frontier is the newest keyframe and every auxiliary variable in the
// window. With P the previous frontier (keyframe i, ...) and N the new one (keyframe j, ...),
//   Λ_N = Schur_{P \ N}( Λ_P  +  H of the factors added since the last update, on P ∪ N ),
// and at the first keyframe Λ = the information of the step-0 factors. Λ_N is the frontier's
// marginal information given every factor so far (exact in the linear case, up to
// re-linearisation otherwise) at the cost of one small dense elimination per step; its inverse
// gives the newest keyframe's covariance (and any frontier variable's).
//
// Batch: with keep_history, the factors and keyframes that leave the window are kept, and
// restoreFullProblem() rebuilds one problem with every keyframe and every factor except the
// marginal priors (the batch problem over the whole log).
#pragma once

#include <ceres/ceres.h>

#include <deque>
#include <memory>
#include <unordered_map>
#include <variant>
#include <vector>

#include "proprio/factors/imu_factor.hpp"
#include "proprio/factors/leg_odometry_factor.hpp"
#include "proprio/factors/priors.hpp"
#include "proprio/factors/split_state.hpp"
#include "proprio/factors/state_manifold.hpp"
#include "proprio/factors/terrain_factors.hpp"

namespace proprio::smoother {

/// The factor kinds a window holds, each with the objects it owns.
struct ImuTerm {  ///< IMU preintegration between two keyframes (owns its interval)
  std::unique_ptr<factors::ImuPreintegration> preintegration;
  std::unique_ptr<factors::ImuFactor> factor;
};
struct LegVelocityTerm {  ///< the leg-odometry samples of an interval, on its first keyframe
  std::unique_ptr<factors::LegVelocityFactor> factor;
};
struct PriorTerm {  ///< a prior (the gauge at the first keyframe)
  std::unique_ptr<factors::LinearizedPriorFactor> factor;
};
struct MarginalTerm {  ///< the prior left by marginalization
  std::unique_ptr<factors::LinearizedPriorFactor> factor;
};
struct FootholdTerm {  ///< one stance's contact-point samples of an interval, on its first keyframe
  std::unique_ptr<factors::FootholdFactor> factor;
};
struct TerrainTerm {  ///< between stances: compliance random walk, height continuity, their priors
  std::unique_ptr<ceres::CostFunction> factor;
};
struct GenericTerm {  ///< any other cost function (tests, linear problems)
  std::unique_ptr<ceres::CostFunction> factor;
};
using FactorTerm =
    std::variant<ImuTerm, LegVelocityTerm, PriorTerm, MarginalTerm, FootholdTerm, TerrainTerm, GenericTerm>;

/// One factor of the graph.
struct FactorRecord {
  FactorTerm term;
  std::vector<double*> blocks;  ///< the variables of the cost function, in its order
  std::size_t step = 0;         ///< index of the newest keyframe when it was added
  long long sequence = 0;       ///< order of addition (the recursion takes those added since its last update)
  bool causal_only = false;     ///< dropped by WindowGraph::restoreFullProblem()
  /// What Ceres sees when a block is a split navigation state (null otherwise).
  std::unique_ptr<factors::SplitStateCost> split;
  ceres::ResidualBlockId id = nullptr;
  const ceres::CostFunction* cost() const;
  bool isMarginal() const { return std::holds_alternative<MarginalTerm>(term); }
};

struct SolveOptions {
  int max_iterations = 1;
  bool dense = false;  ///< DENSE_NORMAL_CHOLESKY instead of SPARSE_NORMAL_CHOLESKY (SuiteSparse)
  /// Warm-started, nearly linear problems: start with (almost) Gauss-Newton steps.
  double initial_trust_region_radius = 1e10;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
};

struct SolveSummary {
  int iterations = 0;
  double seconds = 0.0;  ///< wall time inside ceres::Solve
};

class WindowGraph {
 public:
  /// keep_history: batch (keyframes and factors that leave the window are kept).
  explicit WindowGraph(bool keep_history);
  ~WindowGraph();
  WindowGraph(const WindowGraph&) = delete;
  WindowGraph& operator=(const WindowGraph&) = delete;

  /// Adds the newest keyframe at time t [s]: `initial` (manifold->AmbientSize() values) on
  /// `manifold`, which must outlive the graph; `split_state`: a 16-double navigation state given
  /// to Ceres as (q, e). Returns its storage (stable until the graph is destroyed).
  double* addKeyframe(double t, const factors::TangentManifold* manifold, const double* initial, bool split_state);

  /// Adds an auxiliary variable (`initial`: manifold->AmbientSize() values), anchored to the
  /// newest keyframe. Returns its storage (stable until the graph is destroyed).
  double* addVariable(const factors::TangentManifold* manifold, const double* initial);
  /// Anchors an auxiliary variable to a keyframe of the window: it is marginalized with it.
  void setAnchor(double* variable, const double* keyframe);

  /// Adds a factor on `blocks` (variables of this graph), tagged with the current step.
  /// causal_only: a factor restoreFullProblem() drops (a stand-in for information the batch
  /// problem holds as factors of its own).
  FactorRecord& addFactor(FactorTerm term, std::vector<double*> blocks, bool causal_only = false);

  /// Solves the current problem.
  SolveSummary solve(const SolveOptions& options);

  /// Marginalizes the oldest keyframe (see the top of the file). Requires two keyframes or more.
  void marginalizeOldest();

  /// Updates the frontier's recursive information (see the top) with the current step's
  /// factors; false (unchanged) when they do not give a positive-definite information.
  bool updateRecursiveInformation();
  /// The newest keyframe's covariance (tangent size square) from the frontier's information.
  const Eigen::MatrixXd& newestCovariance() const { return newest_cov_; }
  /// The covariance of a frontier variable (tangent size square), or an empty matrix.
  Eigen::MatrixXd frontierCovariance(const double* block) const;

  /// Auxiliary variables that left the window since the last call (their values then; fixed-lag
  /// and batch alike), oldest first.
  struct RetiredAux {
    const double* block;
    std::vector<double> x;
  };
  std::vector<RetiredAux> takeRetiredAux();

  /// Batch: one problem with every keyframe and every non-marginal factor (keep_history).
  void restoreFullProblem();

  std::size_t numKeyframes() const { return window_.size(); }
  double* keyframe(std::size_t i) const { return window_[i]->data.get(); }
  double keyframeTime(std::size_t i) const { return window_[i]->t; }
  double* newest() const { return window_.back()->data.get(); }
  double* oldest() const { return window_.front()->data.get(); }
  std::size_t step() const { return step_; }
  long long marginalizations() const { return marginalizations_; }

  /// Keyframes that left the window (fixed-lag: their values then), oldest first.
  struct Retired {
    double t;
    std::vector<double> x;
  };
  const std::vector<Retired>& retired() const { return retired_; }

  /// The factors now in the problem.
  const std::vector<std::unique_ptr<FactorRecord>>& factors() const { return factors_; }
  /// The manifold of a variable of this graph (nullptr for an unknown block).
  const factors::TangentManifold* manifoldOf(const double* block) const;

 private:
  struct Variable {
    double t = 0.0;
    std::unique_ptr<double[]> data;
    const factors::TangentManifold* manifold = nullptr;
    bool split = false;
    bool keyframe = true;
    const double* anchor = nullptr;  ///< auxiliary: the keyframe it is marginalized with
  };
  void addToProblem(Variable& v);
  void addToProblem(FactorRecord& f);
  bool isSplit(const double* block) const;
  std::unique_ptr<ceres::Problem> newProblem() const;

  bool keep_history_;
  std::unique_ptr<ceres::Problem> problem_;
  std::unordered_map<const double*, const Variable*> variables_;  // every variable, by its storage
  std::deque<std::unique_ptr<Variable>> window_;
  std::vector<std::unique_ptr<Variable>> aux_;            // auxiliary variables in the window
  std::vector<std::unique_ptr<Variable>> history_;        // batch: keyframes that left the window
  std::vector<std::unique_ptr<Variable>> aux_history_;    // batch: auxiliary variables that left it
  std::vector<RetiredAux> retired_aux_;
  std::vector<std::unique_ptr<Variable>> graveyard_;     // fixed-lag: retired, freed after the next recursion
  std::vector<std::unique_ptr<FactorRecord>> factors_;
  std::vector<std::unique_ptr<FactorRecord>> archive_;    // batch: factors that left the window
  std::vector<Retired> retired_;
  factors::QuaternionManifold quat_manifold_;
  std::size_t step_ = 0;  // index of the newest keyframe
  long long next_sequence_ = 0;       // sequence number of the next factor
  long long recursion_sequence_ = 0;  // factors from this number on are not in the frontier yet
  long long marginalizations_ = 0;
  std::vector<double*> frontier_;     // the frontier's variables (newest keyframe first)
  std::vector<int> frontier_sizes_;   // their tangent sizes
  Eigen::MatrixXd frontier_info_;     // their information
  mutable Eigen::MatrixXd frontier_cov_;  // its pseudo-inverse, when asked for (frontierCovariance)
  mutable bool frontier_cov_valid_ = false;
  Eigen::MatrixXd newest_cov_;
};

/// Throws std::runtime_error with a clear message when Ceres was built without SuiteSparse.
void requireSuiteSparse();

}  // namespace proprio::smoother
