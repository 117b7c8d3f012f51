// Printed tables and the estimator x terrain x metric comparison.
#include <gtest/gtest.h>

#include "proprio/eval/report.hpp"

namespace proprio::eval {
namespace {

using nlohmann::json;

json metricSet(double ate, double zrate) {
  return {{"ate_m", ate}, {"final_drift_m", {0.1, -0.2, zrate}}, {"z_drift_rate_m_per_min", zrate},
          {"roll_pitch_rmse_deg", {0.5, 0.25}}, {"nees_p_mean", nullptr}, {"samples", 10}};
}

TEST(Report, MetricFieldsFlattenArraysInDocumentedOrder) {
  const auto f = metricFields(metricSet(1.0, 2.0));
  std::vector<std::string> names;
  for (const auto& x : f) names.push_back(x.name);
  const std::vector<std::string> expected{"ate_m",         "final_drift_m_x",          "final_drift_m_y",
                                          "final_drift_m_z", "z_drift_rate_m_per_min", "roll_pitch_rmse_deg_roll",
                                          "roll_pitch_rmse_deg_pitch", "nees_p_mean"};
  EXPECT_EQ(names, expected);
  EXPECT_DOUBLE_EQ(fieldValue(metricSet(1.0, 2.0), f[3]), 2.0);
  EXPECT_TRUE(std::isnan(fieldValue(metricSet(1.0, 2.0), f.back())));
}

TEST(Report, ComparisonHasOneColumnPerEstimatorAndTerrain) {
  json a{{"overall", metricSet(1.0, 0.5)}, {"terrains", {{"rigid", metricSet(0.5, 0.1)}, {"soft", metricSet(2.0, 0.9)}}}};
  json b{{"overall", metricSet(3.0, 0.7)}, {"terrains", {{"soft", metricSet(3.0, 0.7)}}}};
  b["terrains"]["soft"]["samples"] = 7;  // soft covers part of the smoother's span: "all" stays
  const ComparisonTable t = buildComparison({{"filter", "out1", a}, {"smoother", "out1", b}});
  ASSERT_EQ(t.columns.size(), 5u);
  EXPECT_EQ(t.columns[0].estimator, "filter");
  EXPECT_EQ(t.columns[0].terrain, "all");
  EXPECT_EQ(t.columns[2].terrain, "soft");
  EXPECT_EQ(t.columns[4].estimator, "smoother");
  const std::string csv = comparisonCsv(t);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "estimator,terrain,ate_m,final_drift_m_x,final_drift_m_y,final_drift_m_z,z_drift_rate_m_per_min,"
            "roll_pitch_rmse_deg_roll,roll_pitch_rmse_deg_pitch,nees_p_mean");
  EXPECT_NE(csv.find("\nfilter,soft,2,0.1,-0.2,0.9,0.9,0.5,0.25,\n"), std::string::npos) << csv;
  const std::string md = comparisonMarkdown(t);
  EXPECT_NE(md.find("| metric | filter / all | filter / rigid | filter / soft | smoother / all | smoother / soft |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| nees_p_mean | - | - | - | - | - |"), std::string::npos) << md;
}

TEST(Report, SameEstimatorInTwoRunsIsTaggedWithTheRun) {
  // One terrain per run covering every sample: "all" would repeat it and is left out.
  json a{{"overall", metricSet(1.0, 0.5)}, {"terrains", {{"rigid", metricSet(1.0, 0.5)}}}};
  json b{{"overall", metricSet(2.0, 0.5)}, {"terrains", {{"soft", metricSet(2.0, 0.5)}}}};
  const ComparisonTable t = buildComparison({{"filter", "rigid_run", a}, {"filter", "soft_run", b}});
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[0].estimator, "filter [rigid_run]");
  EXPECT_EQ(t.columns[0].terrain, "rigid");
  EXPECT_EQ(t.columns[1].estimator, "filter [soft_run]");
  EXPECT_EQ(t.columns[1].terrain, "soft");
  EXPECT_DOUBLE_EQ(t.values[1][0], 2.0);
  // A terrain that covers only part of the run keeps the "all" column.
  json c = b;
  c["terrains"]["soft"]["samples"] = 4;
  EXPECT_EQ(buildComparison({{"filter", "x", c}}).columns.size(), 2u);
}

TEST(Report, PrintedTableHasOverallAndSegments) {
  auto segment = [](double ate, const char* label, double a, double b) {
    json s = metricSet(ate, 0.1);
    s["label"] = label;
    s["t_begin"] = a;
    s["t_end"] = b;
    return s;
  };
  json m{{"overall", metricSet(1.0, 0.5)}};
  m["segments"] = json::array({segment(0.5, "rigid", 0.0, 10.0), segment(0.7, "soft", 10.0, 20.0)});
  const std::string s = formatMetricsTable(m);
  EXPECT_NE(s.find("overall"), std::string::npos);
  EXPECT_NE(s.find("rigid [0, 10)"), std::string::npos) << s;
  EXPECT_NE(s.find("soft [10, 20)"), std::string::npos) << s;
  EXPECT_NE(s.find("ate_m"), std::string::npos);
}

}  // namespace
}  // namespace proprio::eval
