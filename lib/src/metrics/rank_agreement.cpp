#include "auvsurvey/metrics/rank_agreement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace auvsurvey::metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double mann_whitney_auc(const std::vector<double>& positive, const std::vector<double>& negative) {
  if (positive.empty() || negative.empty()) return kNaN;
  // Rank the pooled values (1-based, ties their mean rank); the positives'
  // rank sum less its least possible value counts the pairs a positive wins,
  // a tie adding one half (the U statistic).
  struct Entry {
    double value;
    bool positive;
  };
  std::vector<Entry> pooled;
  pooled.reserve(positive.size() + negative.size());
  for (double v : positive) pooled.push_back({v, true});
  for (double v : negative) pooled.push_back({v, false});
  for (const Entry& e : pooled)
    if (!std::isfinite(e.value)) return kNaN;
  std::sort(pooled.begin(), pooled.end(), [](const Entry& a, const Entry& b) { return a.value < b.value; });
  double rank_sum = 0.0;
  for (std::size_t s = 0; s < pooled.size();) {
    std::size_t e = s;
    while (e + 1 < pooled.size() && pooled[e + 1].value == pooled[s].value) ++e;
    const double rank = 0.5 * static_cast<double>(s + e) + 1.0;
    for (std::size_t t = s; t <= e; ++t)
      if (pooled[t].positive) rank_sum += rank;
    s = e + 1;
  }
  const double np = static_cast<double>(positive.size()), nn = static_cast<double>(negative.size());
  return (rank_sum - 0.5 * np * (np + 1.0)) / (np * nn);
}

double top_fraction_share(const std::vector<double>& score, const std::vector<double>& weight, double fraction) {
  if (score.size() != weight.size() || !(fraction > 0.0 && fraction <= 1.0)) return kNaN;
  const auto chosen = static_cast<std::size_t>(std::floor(fraction * static_cast<double>(score.size())));
  const double total = std::accumulate(weight.begin(), weight.end(), 0.0);
  if (chosen == 0 || !(total > 0.0)) return kNaN;
  std::vector<std::size_t> order(score.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
  double top = 0.0;
  for (std::size_t k = 0; k < chosen; ++k) top += weight[order[k]];
  return top / total;
}

}  // namespace auvsurvey::metrics
