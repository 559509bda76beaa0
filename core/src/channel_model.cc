#include "saic/channel_model.h"

#include <algorithm>
#include <numeric>
#include <sstream>

#include "saic/check.h"

namespace saic {

void Validate(const ChannelParams& p) {
  std::ostringstream err;
  if (p.budget < 0 || p.budget > kMaxBudget)
    err << "channel budget " << p.budget << " is outside 0.." << kMaxBudget;
  else if (!(p.erasure >= 0.0 && p.erasure <= 1.0))
    err << "erasure probability " << p.erasure << " is outside [0,1]";
  else if (!(p.flip >= 0.0 && p.flip <= 1.0))
    err << "flip probability " << p.flip << " is outside [0,1]";
  else if (!p.sender_budgets.empty()) {
    if (p.sender_budgets.size() > static_cast<std::size_t>(kMaxSenders))
      err << p.sender_budgets.size() << " budgets per sender, at most " << kMaxSenders;
    for (std::size_t j = 0; j < p.sender_budgets.size() && err.str().empty(); ++j)
      if (p.sender_budgets[j] < 0 || p.sender_budgets[j] > kMaxBudget)
        err << "channel budget of agent " << j + 1 << ", " << p.sender_budgets[j]
            << ", is outside 0.." << kMaxBudget;
    if (err.str().empty() &&
        *std::min_element(p.sender_budgets.begin(), p.sender_budgets.end()) != p.budget)
      err << "channel budget " << p.budget << " is not the smallest of the budgets per sender";
  }
  if (!err.str().empty()) throw InputError(err.str());
}

ChannelParams WithSenderBudgets(ChannelParams p, std::span<const int> budgets) {
  p.sender_budgets.clear();
  if (budgets.empty()) return p;
  p.budget = *std::min_element(budgets.begin(), budgets.end());
  if (std::any_of(budgets.begin(), budgets.end(), [&](int c) { return c != budgets[0]; }))
    p.sender_budgets.assign(budgets.begin(), budgets.end());
  return p;
}

std::size_t ChooseCombination(std::span<const std::vector<int>> trained,
                              std::span<const int> budgets) {
  SAIC_CHECK(!trained.empty());
  auto total = [](const std::vector<int>& w) { return std::accumulate(w.begin(), w.end(), 0); };
  std::size_t best = trained.size(), smallest = 0;
  for (std::size_t k = 0; k < trained.size(); ++k) {
    const std::vector<int>& w = trained[k];
    SAIC_CHECK_EQ(w.size(), budgets.size());
    if (total(w) < total(trained[smallest])) smallest = k;
    bool fits = true;
    for (std::size_t j = 0; j < w.size(); ++j) fits = fits && w[j] <= budgets[j];
    if (fits && (best == trained.size() || total(w) > total(trained[best]))) best = k;
  }
  return best == trained.size() ? smallest : best;
}

ChannelModel::ChannelModel(const ChannelParams& params) { set_params(params); }

void ChannelModel::set_params(const ChannelParams& params) {
  Validate(params);
  params_ = params;
  ideal_ = params_.erasure == 0.0 && params_.flip == 0.0;
  for (std::size_t j = 0; j < budget_of_.size(); ++j)  // (beyond the team: its one budget)
    budget_of_[j] = j < params_.sender_budgets.size() ? params_.sender_budgets[j] : params_.budget;
}

Delivery ChannelModel::CarryGeneral(int code, int bits, int budget, Rng& rng) {
  SAIC_CHECK_GE(bits, 0);
  SAIC_CHECK(code >= 0 && code < (1 << bits));
  Delivery d;
  ++stats_.messages;
  d.bits = bits;
  d.code = code;
  if (bits > budget) {
    d.bits = budget;
    d.code = code >> (bits - budget);
    ++stats_.truncated;
  }
  if (params_.erasure > 0.0 && rng.Uniform() < params_.erasure) {
    ++stats_.erased;
    d.erased = true;
    d.code = 0;
    return d;
  }
  stats_.bits += static_cast<std::uint64_t>(d.bits);
  if (params_.flip > 0.0) {
    for (int b = 0; b < d.bits; ++b) {
      if (rng.Uniform() < params_.flip) {
        d.code ^= 1 << b;
        ++stats_.flipped_bits;
      }
    }
  }
  return d;
}

}  // namespace saic
