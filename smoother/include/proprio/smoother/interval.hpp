// The measurements between the newest keyframe i and the next one j, accumulated sample by sample
// until j is created: the IMU readings, preintegrated about the biases of i
// (factors/imu_preintegration.hpp), every leg-odometry sample of the interval with its contact
// weight (factors/leg_odometry_factor.hpp), and (terrain-aware) the contact-point samples of each
// stance (factors/terrain_factors.hpp), all predicted from i through the preintegration up to the
// sample. close() hands them over as factor terms for the window graph.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "proprio/factors/imu_preintegration.hpp"
#include "proprio/factors/leg_odometry_factor.hpp"
#include "proprio/factors/state_manifold.hpp"
#include "proprio/smoother/window_graph.hpp"

namespace proprio::smoother {

class IntervalAccumulator {
 public:
  /// `preintegration` must outlive the accumulator and the factors it hands over.
  IntervalAccumulator(const factors::PreintegrationOptions* preintegration,
                      const factors::LegOdometryFactorOptions& legodom);

  /// Starts an interval at keyframe state x_i (its biases are the linearisation point);
  /// `expected_samples` reserves room so that no sample allocates.
  void start(const factors::NavBiasState& x_i, std::size_t expected_samples);
  /// One IMU reading held over dt [s] (IMU frame; domega_b the base angular acceleration).
  void integrate(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt);
  /// A hold across a hole in the IMU stream (factors::propagateHeld), f_b_held base frame.
  void integrateHeld(const Vec3& f_b_held, double dt);
  /// A leg-odometry sample at the interval's current end: v_b [m/s] base frame, weight W in
  /// [0, 1] and the part of W that does not depend on the estimate (kept by re-weighting).
  void addLegSample(const Vec3& v_b, double weight, double base_weight);

  /// A contact-point sample of stance `stance_id` at the interval's current end: the foot's FK
  /// p_b_foot [m], its rolling since touchdown (world) [m], the sample's force bin and the scale
  /// of its horizontal sigma (FootholdFactor::addSample).
  void addFootholdSample(long long stance_id, const std::shared_ptr<const factors::StanceSinkage>& sinkage,
                         const factors::FootholdFactorOptions& options, const Vec3& p_b_foot, const Vec3& rolling,
                         std::size_t force_index, double sigma_xy_scale = 1.0);

  /// The state at the interval's current end predicted from x_i (biases held).
  factors::NavBiasState predict(const factors::NavBiasState& x_i) const;
  std::size_t numReadings() const { return pre_ ? pre_->numReadings() : 0; }
  std::size_t numLegSamples() const { return leg_ ? leg_->numSamples() : 0; }

  struct Terms {
    ImuTerm imu;                         ///< between i and j
    std::optional<LegVelocityTerm> leg;  ///< on i, when the interval has leg samples
    /// Per stance with samples in the interval (stance id, factor on i and the stance block).
    std::vector<std::pair<long long, FootholdTerm>> footholds;
  };
  /// Hands over the interval's factors (the accumulator is empty afterwards).
  Terms close();

 private:
  const factors::PreintegrationOptions* pre_options_;
  factors::LegOdometryFactorOptions legodom_;
  std::unique_ptr<factors::ImuPreintegration> pre_;
  std::unique_ptr<factors::LegVelocityFactor> leg_;
  std::map<long long, std::unique_ptr<factors::FootholdFactor>> footholds_;
};

}  // namespace proprio::smoother
