#include "proprio/smoother/window_graph.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "proprio/factors/marginalization.hpp"

namespace proprio::smoother {

const ceres::CostFunction* FactorRecord::cost() const {
  return std::visit([](const auto& t) -> const ceres::CostFunction* { return t.factor.get(); }, term);
}

void requireSuiteSparse() {
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
    throw std::runtime_error(
        "this Ceres build has no SuiteSparse: SPARSE_NORMAL_CHOLESKY with SUITE_SPARSE is required by the "
        "smoothers (install libsuitesparse-dev and a Ceres built against it)");
}

WindowGraph::WindowGraph(bool keep_history) : keep_history_(keep_history), problem_(newProblem()) {}

WindowGraph::~WindowGraph() {
  problem_.reset();  // before the cost functions it references
}

std::unique_ptr<ceres::Problem> WindowGraph::newProblem() const {
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = true;
  return std::make_unique<ceres::Problem>(po);
}

void WindowGraph::addToProblem(Variable& v) {
  double* x = v.data.get();
  if (v.split) {
    // Two Ceres blocks over the 16 doubles (split_state.hpp): Ceres then multiplies only the
    // 4 x 3 quaternion PlusJacobian; the Euclidean rest has no manifold.
    problem_->AddParameterBlock(x, factors::kQuatBlockSize, &quat_manifold_);
    problem_->AddParameterBlock(x + factors::kP, factors::kEuclidBlockSize);
  } else {
    problem_->AddParameterBlock(x, v.manifold->AmbientSize(), const_cast<factors::TangentManifold*>(v.manifold));
  }
}

double* WindowGraph::addKeyframe(double t, const factors::TangentManifold* manifold, const double* initial,
                                 bool split_state) {
  if (split_state && manifold->AmbientSize() != factors::kStateSize)
    throw std::logic_error("WindowGraph: a split state has 16 doubles");
  auto v = std::make_unique<Variable>();
  v->t = t;
  v->manifold = manifold;
  v->split = split_state;
  const int n = manifold->AmbientSize();
  v->data = std::make_unique<double[]>(static_cast<std::size_t>(n));
  std::copy(initial, initial + n, v->data.get());
  addToProblem(*v);
  variables_[v->data.get()] = v.get();
  if (!window_.empty()) ++step_;
  window_.push_back(std::move(v));
  return window_.back()->data.get();
}

bool WindowGraph::isSplit(const double* block) const {
  const auto it = variables_.find(block);
  return it != variables_.end() && it->second->split;
}

const factors::TangentManifold* WindowGraph::manifoldOf(const double* block) const {
  const auto it = variables_.find(block);
  return it == variables_.end() ? nullptr : it->second->manifold;
}

void WindowGraph::addToProblem(FactorRecord& f) {
  std::vector<bool> is_state;
  bool any = false;
  for (double* b : f.blocks) {
    is_state.push_back(isSplit(b));
    any = any || is_state.back();
  }
  auto* cost = const_cast<ceres::CostFunction*>(f.cost());
  if (any) {
    if (!f.split) f.split = std::make_unique<factors::SplitStateCost>(cost, is_state);
    f.id = problem_->AddResidualBlock(f.split.get(), nullptr, f.split->outerBlocks(f.blocks));
  } else {
    f.id = problem_->AddResidualBlock(cost, nullptr, f.blocks);
  }
}

FactorRecord& WindowGraph::addFactor(FactorTerm term, std::vector<double*> blocks) {
  auto f = std::make_unique<FactorRecord>();
  f->term = std::move(term);
  f->blocks = std::move(blocks);
  f->step = step_;
  for (double* b : f->blocks)
    if (manifoldOf(b) == nullptr) throw std::logic_error("WindowGraph::addFactor: a block that is not a variable");
  addToProblem(*f);
  factors_.push_back(std::move(f));
  return *factors_.back();
}

SolveSummary WindowGraph::solve(const SolveOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = options.dense ? ceres::DENSE_NORMAL_CHOLESKY : ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.initial_trust_region_radius = options.initial_trust_region_radius;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, problem_.get(), &summary);
  SolveSummary out;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.iterations = static_cast<int>(summary.iterations.size());
  return out;
}

void WindowGraph::marginalizeOldest() {
  if (window_.size() < 2) throw std::logic_error("WindowGraph::marginalizeOldest: fewer than two keyframes");
  std::unique_ptr<Variable> oldest = std::move(window_.front());
  window_.pop_front();
  double* b0 = oldest->data.get();
  std::vector<factors::FactorRef> refs;
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < factors_.size(); ++k) {
    const auto& f = factors_[k];
    if (std::find(f->blocks.begin(), f->blocks.end(), b0) != f->blocks.end()) {
      refs.push_back({f->cost(), nullptr, f->blocks});
      idx.push_back(k);
    }
  }
  const factors::TangentManifold* m0 = oldest->manifold;
  const factors::ManifoldOf mof = [this, b0, m0](const double* b) { return b == b0 ? m0 : manifoldOf(b); };
  factors::MarginalizationResult m = factors::marginalize(refs, {b0}, mof);
  for (auto it = idx.rbegin(); it != idx.rend(); ++it) {
    problem_->RemoveResidualBlock(factors_[*it]->id);
    if (keep_history_ && !factors_[*it]->isMarginal()) archive_.push_back(std::move(factors_[*it]));
    factors_.erase(factors_.begin() + static_cast<std::ptrdiff_t>(*it));
  }
  problem_->RemoveParameterBlock(b0);
  if (oldest->split) problem_->RemoveParameterBlock(b0 + factors::kP);
  retired_.push_back({oldest->t, std::vector<double>(b0, b0 + oldest->manifold->AmbientSize())});
  if (keep_history_)
    history_.push_back(std::move(oldest));
  else
    variables_.erase(b0);
  if (m.prior) addFactor(MarginalTerm{std::move(m.prior)}, m.kept_blocks);
  ++marginalizations_;
}

bool WindowGraph::updateRecursiveInformation() {
  const factors::ManifoldOf mof = [this](const double* b) { return manifoldOf(b); };
  std::vector<factors::FactorRef> refs;
  if (window_.size() == 1) {
    double* b = newest();
    for (const auto& f : factors_)
      if (f->step == step_ && !f->isMarginal() && f->blocks.size() == 1 && f->blocks[0] == b)
        refs.push_back({f->cost(), nullptr, f->blocks});
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
    if (refs.empty() || !factors::linearize(refs, {b}, mof, H, g)) return false;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    newest_info_ = H;
    newest_cov_ = ldlt.solve(Eigen::MatrixXd::Identity(H.rows(), H.cols()));
    return true;
  }
  if (newest_info_.size() == 0) return false;
  double* bi = window_[window_.size() - 2]->data.get();
  double* bj = newest();
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (newest_info_ + newest_info_.transpose()));
  if (llt.info() != Eigen::Success) return false;
  const factors::RowMajorMatrix S = llt.matrixU();
  const factors::TangentManifold* mi = manifoldOf(bi);
  std::vector<std::vector<double>> xbar{std::vector<double>(bi, bi + mi->AmbientSize())};
  factors::LinearizedPriorFactor prior_i({mi}, xbar, S, Eigen::VectorXd::Zero(S.rows()));
  refs.push_back({&prior_i, nullptr, {bi}});
  for (const auto& f : factors_) {
    if (f->step != step_ || f->isMarginal()) continue;
    const bool only_ij =
        std::all_of(f->blocks.begin(), f->blocks.end(), [&](const double* b) { return b == bi || b == bj; });
    if (only_ij) refs.push_back({f->cost(), nullptr, f->blocks});
  }
  const factors::MarginalizationResult m = factors::marginalize(refs, {bi}, mof);
  if (!m.prior || m.kept_blocks.size() != 1 || m.kept_blocks[0] != bj) return false;
  const auto& Sj = m.prior->sqrtInformation();
  const Eigen::MatrixXd info = Sj.transpose() * Sj;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(info);
  if (ldlt.info() != Eigen::Success) return false;
  newest_info_ = info;
  newest_cov_ = ldlt.solve(Eigen::MatrixXd::Identity(info.rows(), info.cols()));
  return true;
}

void WindowGraph::restoreFullProblem() {
  if (!keep_history_) throw std::logic_error("WindowGraph::restoreFullProblem needs keep_history");
  for (auto& f : factors_)
    if (!f->isMarginal()) archive_.push_back(std::move(f));
  factors_.clear();
  problem_ = newProblem();
  for (auto& v : window_) history_.push_back(std::move(v));
  window_.clear();
  std::stable_sort(history_.begin(), history_.end(), [](const auto& a, const auto& b) { return a->t < b->t; });
  for (auto& v : history_) {
    addToProblem(*v);
    window_.push_back(std::move(v));
  }
  history_.clear();
  retired_.clear();
  factors_ = std::move(archive_);
  archive_.clear();
  // In the order they were added (the archive holds them in the order they left the window).
  std::stable_sort(factors_.begin(), factors_.end(), [](const auto& a, const auto& b) { return a->step < b->step; });
  for (auto& f : factors_) addToProblem(*f);
}

}  // namespace proprio::smoother
