#include "proprio/smoother/interval.hpp"

#include <stdexcept>

namespace proprio::smoother {

IntervalAccumulator::IntervalAccumulator(const factors::PreintegrationOptions* preintegration,
                                         const factors::LegOdometryFactorOptions& legodom)
    : pre_options_(preintegration), legodom_(legodom) {}

void IntervalAccumulator::start(const factors::NavBiasState& x_i, std::size_t expected_samples) {
  pre_ = std::make_unique<factors::ImuPreintegration>(pre_options_, x_i.b_g, x_i.b_a);
  pre_->reserve(expected_samples);
  leg_ = std::make_unique<factors::LegVelocityFactor>(legodom_, pre_options_->g_w, x_i.b_g, x_i.b_a);
  leg_->reserve(expected_samples);
}

void IntervalAccumulator::integrate(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt) {
  pre_->integrate(gyro, acc, domega_b, dt);
}

void IntervalAccumulator::integrateHeld(const Vec3& f_b_held, double dt) { pre_->integrateHeld(f_b_held, dt); }

void IntervalAccumulator::addLegSample(const Vec3& v_b, double weight, double base_weight) {
  leg_->addSample(pre_->deltaTime(), pre_->deltas(), v_b, weight, base_weight);
}

void IntervalAccumulator::addFootholdSample(long long stance_id,
                                            const std::shared_ptr<const factors::StanceSinkage>& sinkage,
                                            const factors::FootholdFactorOptions& options, const Vec3& p_b_foot,
                                            const Vec3& rolling, std::size_t force_index,
                                            double sigma_xy_scale) {
  auto& f = footholds_[stance_id];
  if (!f) {
    f = std::make_unique<factors::FootholdFactor>(options, sinkage, pre_options_->g_w, pre_->biasGyroLin(),
                                                  pre_->biasAccLin());
    f->reserve(16);
  }
  f->addSample(pre_->deltaTime(), pre_->deltas(), p_b_foot, rolling, force_index, sigma_xy_scale);
}

factors::NavBiasState IntervalAccumulator::predict(const factors::NavBiasState& x_i) const {
  const factors::PredictedState p = pre_->predict(x_i.R_w_b, x_i.p_w_b, x_i.v_w_b, x_i.b_g, x_i.b_a);
  factors::NavBiasState out = x_i;
  out.R_w_b = p.R_w_b;
  out.p_w_b = p.p_w_b;
  out.v_w_b = p.v_w_b;
  return out;
}

IntervalAccumulator::Terms IntervalAccumulator::close() {
  if (!pre_) throw std::logic_error("IntervalAccumulator::close without start");
  Terms t;
  t.imu.factor = std::make_unique<factors::ImuFactor>(pre_.get());
  t.imu.preintegration = std::move(pre_);
  if (leg_->numSamples() > 0) t.leg = LegVelocityTerm{std::move(leg_)};
  leg_.reset();
  for (auto& [id, f] : footholds_) {
    f->finalize();
    t.footholds.emplace_back(id, FootholdTerm{std::move(f)});
  }
  footholds_.clear();
  return t;
}

}  // namespace proprio::smoother
