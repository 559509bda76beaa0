// Scalar quantizers that turn per-cell numbers into codebooks.
//
//  - Exact weighted 1-D k-median (SAIC, the paper's eq. 11): minimise sum_o p(o) |v(o) - m_g|.
//    In one dimension an optimal partition consists of contiguous runs of the sorted values,
//    so dynamic programming over the sorted distinct values is exact: O(k n^2) after O(n^2 log n)
//    segment costs (the authors used a k-medoids heuristic).
//  - Weighted Lloyd-Max (CIC; Lloyd 1982, Max 1960): the minimum mean-squared-error scalar
//    quantizer with k levels, a local optimum found by alternating nearest-level partitions
//    and weighted centroids from a weighted-quantile start.
// Points with equal value always share a group; groups are numbered by ascending value.
#pragma once

#include <vector>

namespace saic {

struct Partition {
  std::vector<int> group;       // group[i] of point i, numbered by ascending value, 0..groups-1
  std::vector<double> centers;  // median (k-median) or level (Lloyd) per group
  double cost = 0.0;            // the weighted objective (sum |.| or sum (.)^2)
  int groups = 0;
};

// Values within `tolerance` (relative to max(1,|v|)) of each other count as equal.
// Points of zero weight take the group of the nearest center.
Partition KMedian(const std::vector<double>& values, const std::vector<double>& weights, int k,
                  double tolerance = 1e-9);

struct LloydOptions {
  int max_iterations = 1000;
  std::vector<double>* distortion_trace = nullptr;  // distortion after each iteration
};
Partition LloydMax(const std::vector<double>& values, const std::vector<double>& weights, int k,
                   const LloydOptions& options = {});

// The weighted k-median cost of a given grouping (each group at its best median).
double KMedianCost(const std::vector<double>& values, const std::vector<double>& weights,
                   const std::vector<int>& group);

}  // namespace saic
