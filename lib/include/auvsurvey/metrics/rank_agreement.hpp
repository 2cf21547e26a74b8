#pragma once
// How well one score ranks places the way another quantity does, for judging
// a prior's fast rugosity against the truth (examples/experiments/
// prior-fidelity.sh): Spearman's rank correlation is metrics::spearman
// (infogain.hpp); these are the two other figures the experiment reports.

#include <vector>

namespace auvsurvey::metrics {

// The Mann-Whitney estimate of the area under the ROC curve: the
// probability that a value drawn from `positive` exceeds one drawn from
// `negative`, a tie counting one half. 0.5 is chance, 1 a perfect
// separation. NaN when either set is empty or holds a non-finite value.
double mann_whitney_auc(const std::vector<double>& positive, const std::vector<double>& negative);

// The share of the total of `weight` that falls in the floor(fraction * n)
// entries with the highest `score` (ties in score broken by position, first
// first): what a choice of that many places by the score collects, 0.25 for
// fraction 0.25 when the score knows nothing. NaN when the lengths differ,
// nothing is chosen, or the weights sum to zero or less.
double top_fraction_share(const std::vector<double>& score, const std::vector<double>& weight, double fraction);

}  // namespace auvsurvey::metrics
