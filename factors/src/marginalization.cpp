#include "proprio/factors/marginalization.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>

#include "proprio/factors/robust.hpp"

namespace proprio::factors {

namespace {
std::vector<int> tangentOffsets(const std::vector<double*>& blocks, const ManifoldOf& manifold_of, int& total) {
  std::vector<int> off;
  total = 0;
  for (double* b : blocks) {
    off.push_back(total);
    total += manifold_of(b)->TangentSize();
  }
  return off;
}

/// Pseudo-inverse of a symmetric positive semi-definite matrix.
Eigen::MatrixXd psdPseudoInverse(const Eigen::MatrixXd& A, double rel_floor) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd& l = es.eigenvalues();
  const double floor = rel_floor * std::max(l.maxCoeff(), 0.0);
  Eigen::VectorXd inv(l.size());
  for (int i = 0; i < l.size(); ++i) inv[i] = l[i] > floor && l[i] > 0.0 ? 1.0 / l[i] : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}
}  // namespace

bool linearize(const std::vector<FactorRef>& factors, const std::vector<double*>& blocks, const ManifoldOf& manifold_of,
               Eigen::MatrixXd& H, Eigen::VectorXd& g) {
  int n = 0;
  const std::vector<int> off = tangentOffsets(blocks, manifold_of, n);
  H.setZero(n, n);
  g.setZero(n);
  std::vector<RowMajorMatrix> Ja, Jt;
  std::vector<double*> jac_ptrs;
  std::vector<int> col;
  for (const FactorRef& f : factors) {
    const int m = f.cost->num_residuals();
    const auto& sizes = f.cost->parameter_block_sizes();
    const std::size_t nb = f.blocks.size();
    Ja.resize(nb);
    Jt.resize(nb);
    jac_ptrs.resize(nb);
    col.resize(nb);
    int width = 0;
    for (std::size_t k = 0; k < nb; ++k) {
      Ja[k].resize(m, sizes[k]);
      jac_ptrs[k] = Ja[k].data();
      const auto it = std::find(blocks.begin(), blocks.end(), f.blocks[k]);
      if (it == blocks.end()) throw std::logic_error("linearize: a factor touches a block not in the list");
      col[k] = off[static_cast<std::size_t>(it - blocks.begin())];
      width += manifold_of(f.blocks[k])->TangentSize();
    }
    Eigen::VectorXd r(m);
    std::vector<const double*> params(f.blocks.begin(), f.blocks.end());
    if (!f.cost->Evaluate(params.data(), r.data(), jac_ptrs.data())) return false;
    // Tangent Jacobians, stacked side by side for the robust correction.
    RowMajorMatrix J(m, width);
    int c = 0;
    for (std::size_t k = 0; k < nb; ++k) {
      const TangentManifold* man = manifold_of(f.blocks[k]);
      RowMajorMatrix P(man->AmbientSize(), man->TangentSize());
      man->PlusJacobian(f.blocks[k], P.data());
      J.middleCols(c, man->TangentSize()) = Ja[k] * P;
      c += man->TangentSize();
    }
    applyRobustCorrection(f.loss, r, &J);
    c = 0;
    for (std::size_t a = 0; a < nb; ++a) {
      const int ta = manifold_of(f.blocks[a])->TangentSize();
      int d = 0;
      for (std::size_t b = 0; b < nb; ++b) {
        const int tb = manifold_of(f.blocks[b])->TangentSize();
        H.block(col[a], col[b], ta, tb) += J.middleCols(c, ta).transpose() * J.middleCols(d, tb);
        d += tb;
      }
      g.segment(col[a], ta) += J.middleCols(c, ta).transpose() * r;
      c += ta;
    }
  }
  return true;
}

MarginalizationResult marginalize(const std::vector<FactorRef>& factors, const std::vector<double*>& marginalized,
                                  const ManifoldOf& manifold_of, double rel_eigen_floor) {
  MarginalizationResult out;
  std::vector<double*> order = marginalized;
  for (const FactorRef& f : factors)
    for (double* b : f.blocks)
      if (std::find(order.begin(), order.end(), b) == order.end()) {
        order.push_back(b);
        out.kept_blocks.push_back(b);
      }
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  if (!linearize(factors, order, manifold_of, H, g)) throw std::runtime_error("marginalize: a factor failed to evaluate");
  if (out.kept_blocks.empty()) return out;
  int nm = 0;
  for (double* b : marginalized) nm += manifold_of(b)->TangentSize();
  const int nk = static_cast<int>(H.rows()) - nm;
  const Eigen::MatrixXd Hmm_inv = psdPseudoInverse(H.topLeftCorner(nm, nm), 1e-14);
  const Eigen::MatrixXd Hkm = H.bottomLeftCorner(nk, nm);
  Eigen::MatrixXd Hs = H.bottomRightCorner(nk, nk) - Hkm * Hmm_inv * Hkm.transpose();
  const Eigen::VectorXd gs = g.tail(nk) - Hkm * (Hmm_inv * g.head(nm));
  Hs = 0.5 * (Hs + Hs.transpose()).eval();

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs);
  const Eigen::VectorXd& l = es.eigenvalues();
  const double floor = rel_eigen_floor * std::max(l.maxCoeff(), 0.0);
  std::vector<int> keep;
  for (int i = 0; i < l.size(); ++i)
    if (l[i] > floor && l[i] > 0.0) keep.push_back(i);
  RowMajorMatrix S(static_cast<int>(keep.size()), nk);
  Eigen::VectorXd r0(static_cast<int>(keep.size()));
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const double li = l[keep[i]];
    const auto u = es.eigenvectors().col(keep[i]);
    S.row(static_cast<int>(i)) = std::sqrt(li) * u.transpose();
    r0[static_cast<int>(i)] = u.dot(gs) / std::sqrt(li);
  }
  std::vector<const TangentManifold*> manifolds;
  std::vector<std::vector<double>> x_bar;
  for (double* b : out.kept_blocks) {
    const TangentManifold* m = manifold_of(b);
    manifolds.push_back(m);
    x_bar.emplace_back(b, b + m->AmbientSize());
  }
  out.prior = std::make_unique<LinearizedPriorFactor>(std::move(manifolds), std::move(x_bar), std::move(S), std::move(r0));
  return out;
}

Eigen::MatrixXd marginalCovariance(const std::vector<FactorRef>& factors, const std::vector<double*>& blocks,
                                   const double* target, const ManifoldOf& manifold_of) {
  std::vector<double*> order;
  double* t = nullptr;
  for (double* b : blocks) {
    if (b == target)
      t = b;
    else
      order.push_back(b);
  }
  if (t == nullptr) throw std::logic_error("marginalCovariance: target not in blocks");
  order.push_back(t);
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  if (!linearize(factors, order, manifold_of, H, g)) throw std::runtime_error("marginalCovariance: evaluation failed");
  // Σ_target = [H⁻¹]_tt: solve H X = E_t with a Cholesky (LDLT for semi-definite safety).
  const int nt = manifold_of(t)->TangentSize();
  const int n = static_cast<int>(H.rows());
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, nt);
  E.bottomRows(nt).setIdentity();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  const Eigen::MatrixXd X = ldlt.solve(E);
  Eigen::MatrixXd cov = X.bottomRows(nt);
  return 0.5 * (cov + cov.transpose());
}

}  // namespace proprio::factors
