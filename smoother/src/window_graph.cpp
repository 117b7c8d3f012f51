#include "proprio/smoother/window_graph.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "proprio/factors/marginalization.hpp"

namespace proprio::smoother {

namespace {
/// Pseudo-inverse of a symmetric positive semi-definite matrix (directions without information
/// get none: eigenvalues below 1e-12 of the largest are dropped).
Eigen::MatrixXd psdPseudoInverse(const Eigen::MatrixXd& A) {
  if (A.size() == 0) return A;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd& l = es.eigenvalues();
  const double floor = 1e-12 * std::max(l.maxCoeff(), 0.0);
  Eigen::VectorXd inv(l.size());
  for (Eigen::Index i = 0; i < l.size(); ++i) inv[i] = l[i] > floor && l[i] > 0.0 ? 1.0 / l[i] : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}
}  // namespace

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

double* WindowGraph::addVariable(const factors::TangentManifold* manifold, const double* initial) {
  if (window_.empty()) throw std::logic_error("WindowGraph::addVariable before the first keyframe");
  auto v = std::make_unique<Variable>();
  v->t = window_.back()->t;
  v->manifold = manifold;
  v->keyframe = false;
  v->anchor = newest();
  const int n = manifold->AmbientSize();
  v->data = std::make_unique<double[]>(static_cast<std::size_t>(n));
  std::copy(initial, initial + n, v->data.get());
  addToProblem(*v);
  variables_[v->data.get()] = v.get();
  aux_.push_back(std::move(v));
  return aux_.back()->data.get();
}

void WindowGraph::setAnchor(double* variable, const double* keyframe) {
  for (auto& v : aux_)
    if (v->data.get() == variable) {
      v->anchor = keyframe;
      return;
    }
  throw std::logic_error("WindowGraph::setAnchor: not an auxiliary variable of the window");
}

std::vector<WindowGraph::RetiredAux> WindowGraph::takeRetiredAux() {
  std::vector<RetiredAux> out;
  out.swap(retired_aux_);
  return out;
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

FactorRecord& WindowGraph::addFactor(FactorTerm term, std::vector<double*> blocks, bool causal_only) {
  auto f = std::make_unique<FactorRecord>();
  f->term = std::move(term);
  f->blocks = std::move(blocks);
  f->step = step_;
  f->sequence = next_sequence_++;
  f->causal_only = causal_only;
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
  if (frontier_.empty()) graveyard_.clear();  // no recursive information kept
  std::unique_ptr<Variable> oldest = std::move(window_.front());
  window_.pop_front();
  // The keyframe and the auxiliary variables anchored to it.
  std::vector<std::unique_ptr<Variable>> gone;
  for (auto it = aux_.begin(); it != aux_.end();) {
    if ((*it)->anchor == oldest->data.get()) {
      gone.push_back(std::move(*it));
      it = aux_.erase(it);
    } else {
      ++it;
    }
  }
  std::vector<double*> m_blocks{oldest->data.get()};
  for (const auto& v : gone) m_blocks.push_back(v->data.get());
  const auto isGone = [&](const double* b) { return std::find(m_blocks.begin(), m_blocks.end(), b) != m_blocks.end(); };
  std::vector<factors::FactorRef> refs;
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < factors_.size(); ++k) {
    const auto& f = factors_[k];
    if (std::any_of(f->blocks.begin(), f->blocks.end(), isGone)) {
      refs.push_back({f->cost(), nullptr, f->blocks});
      idx.push_back(k);
    }
  }
  const factors::ManifoldOf mof = [this](const double* b) { return manifoldOf(b); };
  factors::MarginalizationResult m = factors::marginalize(refs, m_blocks, mof);
  for (auto it = idx.rbegin(); it != idx.rend(); ++it) {
    problem_->RemoveResidualBlock(factors_[*it]->id);
    if (keep_history_ && !factors_[*it]->isMarginal()) archive_.push_back(std::move(factors_[*it]));
    factors_.erase(factors_.begin() + static_cast<std::ptrdiff_t>(*it));
  }
  const auto retire = [&](std::unique_ptr<Variable>& v, std::vector<std::unique_ptr<Variable>>& history) {
    double* b = v->data.get();
    problem_->RemoveParameterBlock(b);
    if (v->split) problem_->RemoveParameterBlock(b + factors::kP);
    if (keep_history_) {
      history.push_back(std::move(v));
    } else {
      // Freed after the next recursive update: until then the frontier may still name it, and a
      // new variable must not reuse its address.
      variables_.erase(b);
      graveyard_.push_back(std::move(v));
    }
  };
  double* b0 = oldest->data.get();
  retired_.push_back({oldest->t, std::vector<double>(b0, b0 + oldest->manifold->AmbientSize())});
  for (auto& v : gone) retired_aux_.push_back({v->data.get(), std::vector<double>(v->data.get(), v->data.get() + v->manifold->AmbientSize())});
  retire(oldest, history_);
  for (auto& v : gone) retire(v, aux_history_);
  if (m.prior) addFactor(MarginalTerm{std::move(m.prior)}, m.kept_blocks);
  ++marginalizations_;
}

bool WindowGraph::updateRecursiveInformation() {
  const factors::ManifoldOf mof = [this](const double* b) { return manifoldOf(b); };
  // The new frontier N: the newest keyframe and the auxiliary variables in the window.
  std::vector<double*> N{newest()};
  for (const auto& v : aux_) N.push_back(v->data.get());
  // U = P ∪ N, P first (the previous frontier's information is in P's order).
  std::vector<double*> U = frontier_;
  for (double* b : N)
    if (std::find(U.begin(), U.end(), b) == U.end()) U.push_back(b);
  const auto inU = [&](const double* b) { return std::find(U.begin(), U.end(), b) != U.end(); };
  std::vector<factors::FactorRef> refs;
  for (const auto& f : factors_) {
    if (f->sequence < recursion_sequence_ || f->isMarginal()) continue;  // already in the frontier
    if (std::all_of(f->blocks.begin(), f->blocks.end(), inU)) refs.push_back({f->cost(), nullptr, f->blocks});
  }
  struct ClearGraveyard {
    std::vector<std::unique_ptr<Variable>>& g;
    ~ClearGraveyard() { g.clear(); }
  } clear_graveyard{graveyard_};
  if (refs.empty() && frontier_.empty()) return false;
  // The previous frontier may hold variables that have since left the graph (marginalized): their
  // manifolds are gone from the index, but their tangent sizes are those of the information.
  std::vector<int> size, off;
  int n = 0;
  for (std::size_t k = 0; k < U.size(); ++k) {
    const factors::TangentManifold* m = manifoldOf(U[k]);
    int t = 0;
    if (m != nullptr) {
      t = m->TangentSize();
    } else {
      t = frontier_sizes_[k];  // a previous frontier variable (k < frontier_.size())
    }
    size.push_back(t);
    off.push_back(n);
    n += t;
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  if (!frontier_.empty()) {
    const Eigen::Index p = frontier_info_.rows();
    H.topLeftCorner(p, p) = frontier_info_;
  }
  if (!refs.empty()) {
    // The step's factors only touch variables that are in the graph.
    std::vector<double*> live;
    for (double* b : U)
      if (manifoldOf(b) != nullptr) live.push_back(b);
    Eigen::MatrixXd Hf;
    Eigen::VectorXd g;
    if (!factors::linearize(refs, live, mof, Hf, g)) return false;
    int r = 0;
    std::vector<int> live_off;
    for (std::size_t k = 0; k < U.size(); ++k)
      if (manifoldOf(U[k]) != nullptr) live_off.push_back(off[k]);
    std::vector<int> live_size;
    for (double* b : live) live_size.push_back(manifoldOf(b)->TangentSize());
    for (std::size_t a2 = 0; a2 < live.size(); ++a2) {
      int c = 0;
      for (std::size_t b2 = 0; b2 < live.size(); ++b2) {
        H.block(live_off[a2], live_off[b2], live_size[a2], live_size[b2]) += Hf.block(r, c, live_size[a2], live_size[b2]);
        c += live_size[b2];
      }
      r += live_size[a2];
    }
  }
  // Eliminate E = U \ N: kept in N's order (the new frontier's), eliminated the rest.
  std::vector<int> keep_idx, elim_idx;
  for (double* b : N) {
    const auto k = static_cast<std::size_t>(std::find(U.begin(), U.end(), b) - U.begin());
    for (int j = 0; j < size[k]; ++j) keep_idx.push_back(off[k] + j);
  }
  for (std::size_t k = 0; k < U.size(); ++k)
    if (std::find(N.begin(), N.end(), U[k]) == N.end())
      for (int j = 0; j < size[k]; ++j) elim_idx.push_back(off[k] + j);
  const auto sub = [&](const std::vector<int>& rows, const std::vector<int>& cols) {
    Eigen::MatrixXd M(rows.size(), cols.size());
    for (std::size_t i = 0; i < rows.size(); ++i)
      for (std::size_t j = 0; j < cols.size(); ++j) M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = H(rows[i], cols[j]);
    return M;
  };
  Eigen::MatrixXd info = sub(keep_idx, keep_idx);
  if (!elim_idx.empty()) {
    const Eigen::MatrixXd Hke = sub(keep_idx, elim_idx);
    info -= Hke * psdPseudoInverse(sub(elim_idx, elim_idx)) * Hke.transpose();
  }
  info = 0.5 * (info + info.transpose()).eval();
  if (!info.allFinite()) return false;
  // The newest keyframe's covariance: the auxiliary variables eliminated from the frontier's
  // information (a new foothold may still lack information in some directions: a
  // pseudo-inverse), then the keyframe's block inverted.
  const int t0 = manifoldOf(N[0])->TangentSize();
  Eigen::MatrixXd Lk = info.topLeftCorner(t0, t0);
  const Eigen::Index na = info.rows() - t0;
  if (na > 0) Lk -= info.topRightCorner(t0, na) * psdPseudoInverse(info.bottomRightCorner(na, na)) * info.bottomLeftCorner(na, t0);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(0.5 * (Lk + Lk.transpose()));
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(t0, t0));
  if (!cov.allFinite() || cov.diagonal().minCoeff() <= 0.0) return false;
  recursion_sequence_ = next_sequence_;
  frontier_ = N;
  frontier_sizes_.clear();
  for (double* b : N) frontier_sizes_.push_back(manifoldOf(b)->TangentSize());
  frontier_info_ = std::move(info);
  frontier_cov_valid_ = false;
  newest_cov_ = std::move(cov);
  return true;
}

Eigen::MatrixXd WindowGraph::frontierCovariance(const double* block) const {
  if (!frontier_cov_valid_) {
    frontier_cov_ = psdPseudoInverse(frontier_info_);
    frontier_cov_valid_ = true;
  }
  int o = 0;
  for (std::size_t k = 0; k < frontier_.size(); ++k) {
    if (frontier_[k] == block) return frontier_cov_.block(o, o, frontier_sizes_[k], frontier_sizes_[k]);
    o += frontier_sizes_[k];
  }
  return {};
}

void WindowGraph::restoreFullProblem() {
  if (!keep_history_) throw std::logic_error("WindowGraph::restoreFullProblem needs keep_history");
  for (auto& f : factors_)
    if (!f->isMarginal()) archive_.push_back(std::move(f));
  factors_.clear();
  std::erase_if(archive_, [](const auto& f) { return f->causal_only; });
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
  for (auto& v : aux_history_) {
    addToProblem(*v);
    aux_.push_back(std::move(v));
  }
  aux_history_.clear();
  factors_ = std::move(archive_);
  archive_.clear();
  // In the order they were added (the archive holds them in the order they left the window).
  std::stable_sort(factors_.begin(), factors_.end(), [](const auto& a, const auto& b) { return a->step < b->step; });
  for (auto& f : factors_) addToProblem(*f);
}

}  // namespace proprio::smoother
