#include <auvsurvey/metrics/infogain.hpp>
#include <auvsurvey/metrics/rank_agreement.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace auvsurvey;

TEST(MannWhitneyAuc, SeparatedSetsGiveOneOrZero) {
  EXPECT_DOUBLE_EQ(metrics::mann_whitney_auc({3, 4, 5}, {0, 1, 2}), 1.0);
  EXPECT_DOUBLE_EQ(metrics::mann_whitney_auc({0, 1}, {3, 4, 5}), 0.0);
}

TEST(MannWhitneyAuc, TiesCountHalf) {
  // Every pair ties: 0.5. One of two positives ties the single negative, the
  // other wins: (0.5 + 1) / 2.
  EXPECT_DOUBLE_EQ(metrics::mann_whitney_auc({1, 1}, {1, 1, 1}), 0.5);
  EXPECT_DOUBLE_EQ(metrics::mann_whitney_auc({1, 2}, {1}), 0.75);
}

TEST(MannWhitneyAuc, MatchesPairCount) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> d(0, 9);  // integers: many ties
  std::vector<double> p(37), n(23);
  for (double& v : p) v = d(rng) + 2;
  for (double& v : n) v = d(rng);
  double wins = 0.0;
  for (double a : p)
    for (double b : n) wins += a > b ? 1.0 : a == b ? 0.5 : 0.0;
  EXPECT_NEAR(metrics::mann_whitney_auc(p, n), wins / (37.0 * 23.0), 1e-12);
}

TEST(MannWhitneyAuc, EmptyOrNonFiniteIsNaN) {
  EXPECT_TRUE(std::isnan(metrics::mann_whitney_auc({}, {1})));
  EXPECT_TRUE(std::isnan(metrics::mann_whitney_auc({1}, {})));
  EXPECT_TRUE(std::isnan(metrics::mann_whitney_auc({1, NAN}, {0})));
}

TEST(TopFractionShare, CollectsTheHighestScores) {
  // Eight entries, the quarter is two: scores pick entries 1 and 6.
  const std::vector<double> score = {0, 9, 1, 2, 3, 4, 8, 5};
  const std::vector<double> weight = {1, 10, 1, 1, 1, 1, 6, 1};
  EXPECT_DOUBLE_EQ(metrics::top_fraction_share(score, weight, 0.25), 16.0 / 22.0);
  // A score that knows nothing (all tied) takes the first entries in order.
  EXPECT_DOUBLE_EQ(metrics::top_fraction_share(std::vector<double>(8, 1.0), weight, 0.25), 11.0 / 22.0);
}

TEST(TopFractionShare, DegenerateInputsAreNaN) {
  EXPECT_TRUE(std::isnan(metrics::top_fraction_share({1, 2, 3}, {1, 1, 1}, 0.25)));  // floor(0.75) = 0 chosen
  EXPECT_TRUE(std::isnan(metrics::top_fraction_share({1, 2, 3, 4}, {0, 0, 0, 0}, 0.25)));
  EXPECT_TRUE(std::isnan(metrics::top_fraction_share({1, 2}, {1}, 0.5)));
}
