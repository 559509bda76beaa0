#include "saic/channel_model.h"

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
  if (!err.str().empty()) throw InputError(err.str());
}

ChannelModel::ChannelModel(const ChannelParams& params) : params_(params) {
  Validate(params_);
  ideal_ = params_.erasure == 0.0 && params_.flip == 0.0;
}

void ChannelModel::set_params(const ChannelParams& params) {
  Validate(params);
  params_ = params;
  ideal_ = params_.erasure == 0.0 && params_.flip == 0.0;
}

Delivery ChannelModel::CarryGeneral(int code, int bits, Rng& rng) {
  SAIC_CHECK_GE(bits, 0);
  SAIC_CHECK(code >= 0 && code < (1 << bits));
  Delivery d;
  ++stats_.messages;
  d.bits = bits;
  d.code = code;
  if (bits > params_.budget) {
    d.bits = params_.budget;
    d.code = code >> (bits - params_.budget);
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
