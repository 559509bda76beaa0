#include "saic/quantizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "saic/check.h"

namespace saic {
namespace {

struct Atom {
  double value;
  double weight;
  std::vector<int> points;
};

// Sorted distinct values of the positive-weight points, equal values merged.
std::vector<Atom> Atoms(const std::vector<double>& values, const std::vector<double>& weights,
                        double tolerance) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(values.size()); ++i)
    if (weights[i] > 0.0) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  std::vector<Atom> atoms;
  for (int i : order) {
    const double v = values[i];
    if (!atoms.empty() &&
        std::abs(v - atoms.back().value) <= tolerance * std::max(1.0, std::abs(v))) {
      atoms.back().weight += weights[i];
      atoms.back().points.push_back(i);
    } else {
      atoms.push_back({v, weights[i], {i}});
    }
  }
  return atoms;
}

void CheckInputs(const std::vector<double>& values, const std::vector<double>& weights, int k) {
  SAIC_CHECK_EQ(values.size(), weights.size());
  SAIC_CHECK_GE(k, 1);
  for (std::size_t i = 0; i < values.size(); ++i) {
    SAIC_CHECK(std::isfinite(values[i]));
    SAIC_CHECK(weights[i] >= 0.0 && std::isfinite(weights[i]));
  }
}

// Zero-weight points join the group of a weighted point of equal value if there is one (equal
// values always share a group), else the group with the nearest center (lower on a tie).
void AssignUnweighted(const std::vector<double>& values, const std::vector<double>& weights,
                      double tolerance, Partition& p) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (weights[i] > 0.0) continue;
    int equal = -1;
    for (std::size_t j = 0; j < values.size() && equal < 0; ++j)
      if (weights[j] > 0.0 &&
          std::abs(values[i] - values[j]) <= tolerance * std::max(1.0, std::abs(values[i])))
        equal = p.group[j];
    if (equal >= 0) {
      p.group[i] = equal;
      continue;
    }
    int best = 0;
    for (int g = 1; g < p.groups; ++g)
      if (std::abs(values[i] - p.centers[g]) < std::abs(values[i] - p.centers[best])) best = g;
    p.group[i] = best;
  }
}

}  // namespace

Partition KMedian(const std::vector<double>& values, const std::vector<double>& weights, int k,
                  double tolerance) {
  CheckInputs(values, weights, k);
  Partition p;
  p.group.assign(values.size(), 0);
  const std::vector<Atom> atoms = Atoms(values, weights, tolerance);
  const int n = static_cast<int>(atoms.size());
  if (n == 0) {
    p.groups = 1;
    p.centers = {values.empty() ? 0.0 : values[0]};
    return p;
  }
  const int groups = std::min(k, n);
  std::vector<double> w(n + 1, 0.0), s(n + 1, 0.0);
  for (int i = 0; i < n; ++i) {
    w[i + 1] = w[i] + atoms[i].weight;
    s[i + 1] = s[i] + atoms[i].weight * atoms[i].value;
  }
  // Segment [i, j]: its weighted median atom and cost.
  std::vector<double> cost(static_cast<std::size_t>(n) * n, 0.0);
  std::vector<int> median(static_cast<std::size_t>(n) * n, 0);
  for (int i = 0; i < n; ++i) {
    int m = i;
    for (int j = i; j < n; ++j) {
      const double half = 0.5 * (w[j + 1] - w[i]);
      while (w[m + 1] - w[i] < half) ++m;  // first atom where the cumulative weight reaches half
      const double v = atoms[m].value;
      const double c =
          v * (w[m] - w[i]) - (s[m] - s[i]) + (s[j + 1] - s[m + 1]) - v * (w[j + 1] - w[m + 1]);
      cost[static_cast<std::size_t>(i) * n + j] = std::max(0.0, c);
      median[static_cast<std::size_t>(i) * n + j] = m;
    }
  }
  // dp[g][j]: best cost of atoms 0..j in g+1 groups; from[g][j]: first atom of the last group.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> dp(groups, std::vector<double>(n, inf));
  std::vector<std::vector<int>> from(groups, std::vector<int>(n, 0));
  for (int j = 0; j < n; ++j) dp[0][j] = cost[j];
  for (int g = 1; g < groups; ++g)
    for (int j = g; j < n; ++j)
      for (int i = g; i <= j; ++i) {
        const double c = dp[g - 1][i - 1] + cost[static_cast<std::size_t>(i) * n + j];
        if (c < dp[g][j]) {
          dp[g][j] = c;
          from[g][j] = i;
        }
      }
  p.groups = groups;
  p.cost = dp[groups - 1][n - 1];
  p.centers.assign(groups, 0.0);
  int j = n - 1;
  for (int g = groups - 1; g >= 0; --g) {
    const int i = g == 0 ? 0 : from[g][j];
    p.centers[g] = atoms[median[static_cast<std::size_t>(i) * n + j]].value;
    for (int a = i; a <= j; ++a)
      for (int pt : atoms[a].points) p.group[pt] = g;
    j = i - 1;
  }
  AssignUnweighted(values, weights, tolerance, p);
  return p;
}

double KMedianCost(const std::vector<double>& values, const std::vector<double>& weights,
                   const std::vector<int>& group) {
  SAIC_CHECK_EQ(values.size(), group.size());
  const int groups = group.empty() ? 0 : *std::max_element(group.begin(), group.end()) + 1;
  double total = 0.0;
  for (int g = 0; g < groups; ++g) {
    std::vector<std::pair<double, double>> pts;
    for (std::size_t i = 0; i < values.size(); ++i)
      if (group[i] == g && weights[i] > 0.0) pts.push_back({values[i], weights[i]});
    if (pts.empty()) continue;
    std::sort(pts.begin(), pts.end());
    double wsum = 0.0;
    for (auto& pw : pts) wsum += pw.second;
    double acc = 0.0, med = pts.back().first;
    for (auto& pw : pts) {
      acc += pw.second;
      if (acc >= 0.5 * wsum) {
        med = pw.first;
        break;
      }
    }
    for (auto& pw : pts) total += pw.second * std::abs(pw.first - med);
  }
  return total;
}

Partition LloydMax(const std::vector<double>& values, const std::vector<double>& weights, int k,
                   const LloydOptions& options) {
  CheckInputs(values, weights, k);
  Partition p;
  p.group.assign(values.size(), 0);
  const std::vector<Atom> atoms = Atoms(values, weights, 0.0);
  const int n = static_cast<int>(atoms.size());
  if (n == 0) {
    p.groups = 1;
    p.centers = {values.empty() ? 0.0 : values[0]};
    return p;
  }
  double total = 0.0;
  for (const Atom& a : atoms) total += a.weight;
  // Start at the weighted quantiles (g + 1/2) / k, on distinct atoms: a quantile that falls on
  // an atom already taken takes the nearest free one, so no two levels start together (and
  // k >= n distinct values starts, and ends, lossless).
  const int levels = std::min(k, n);
  std::vector<double> level(static_cast<std::size_t>(levels));
  {
    std::vector<bool> taken(static_cast<std::size_t>(n), false);
    double acc = 0.0;
    int a = 0;
    for (int g = 0; g < levels; ++g) {
      const double target = (g + 0.5) / levels * total;
      while (a < n - 1 && acc + atoms[a].weight < target) acc += atoms[a++].weight;
      int pick = a;
      for (int d = 1; taken[pick]; ++d) {
        if (a + d < n && !taken[a + d])
          pick = a + d;
        else if (a - d >= 0 && !taken[a - d])
          pick = a - d;
      }
      taken[pick] = true;
      level[g] = atoms[pick].value;
    }
    std::sort(level.begin(), level.end());
  }
  std::vector<int> assign(n, -1);
  double distortion = 0.0;
  for (int it = 0; it < options.max_iterations; ++it) {
    // Nearest level (levels stay sorted, ties go to the lower level).
    bool changed = false;
    for (int a = 0; a < n; ++a) {
      int best = 0;
      for (int g = 1; g < levels; ++g)
        if (std::abs(atoms[a].value - level[g]) < std::abs(atoms[a].value - level[best])) best = g;
      if (best != assign[a]) changed = true;
      assign[a] = best;
    }
    // Weighted centroids; an empty cell keeps its level.
    std::vector<double> sw(levels, 0.0), sv(levels, 0.0);
    std::vector<int> count(levels, 0), only(levels, 0);
    for (int a = 0; a < n; ++a) {
      sw[assign[a]] += atoms[a].weight;
      sv[assign[a]] += atoms[a].weight * atoms[a].value;
      ++count[assign[a]];
      only[assign[a]] = a;
    }
    for (int g = 0; g < levels; ++g)  // a single atom is its own centroid, exactly
      if (count[g] == 1)
        level[g] = atoms[only[g]].value;
      else if (sw[g] > 0.0)
        level[g] = sv[g] / sw[g];
    distortion = 0.0;
    for (int a = 0; a < n; ++a) {
      const double d = atoms[a].value - level[assign[a]];
      distortion += atoms[a].weight * d * d;
    }
    if (options.distortion_trace) options.distortion_trace->push_back(distortion);
    if (!changed && it > 0) break;
  }
  // Number the used levels by ascending value.
  std::vector<int> used;
  for (int a = 0; a < n; ++a)
    if (std::find(used.begin(), used.end(), assign[a]) == used.end()) used.push_back(assign[a]);
  std::sort(used.begin(), used.end(), [&](int a, int b) { return level[a] < level[b]; });
  p.groups = static_cast<int>(used.size());
  p.centers.resize(used.size());
  for (std::size_t g = 0; g < used.size(); ++g) p.centers[g] = level[used[g]];
  for (int a = 0; a < n; ++a) {
    const int g = static_cast<int>(std::find(used.begin(), used.end(), assign[a]) - used.begin());
    for (int pt : atoms[a].points) p.group[pt] = g;
  }
  p.cost = distortion;
  AssignUnweighted(values, weights, 0.0, p);
  return p;
}

}  // namespace saic
