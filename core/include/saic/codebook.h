// Codebooks: the communication policy pi_i^c(o_i) of one agent, a B-bit code per cell.
//
// Two special codebooks make every decentralized scheme one learner type:
//   full information: the code is the cell itself (B = ceil(log2(N*N))), CIC's first phase;
//   no communication: B = 0, every cell sends code 0.
#pragma once

#include <string>
#include <vector>

#include "saic/environment.h"

namespace saic {

// The widest code a codebook has, in bits.
inline constexpr int kMaxCodeBits = 16;

struct Codebook {
  int bits = 0;
  std::vector<int> code;  // code[cell], 0-based cells, values in [0, 2^bits)

  int num_codes() const { return 1 << bits; }
  int Encode(int cell) const { return code[cell]; }
  // Number of codes actually used.
  int NumUsed() const;
};

Codebook FullInformationCodebook(const Rendezvous& env);
Codebook NoCommunicationCodebook(const Rendezvous& env);
// Checks sizes and ranges; throws InputError naming what is wrong.
void Validate(const Codebook& cb, const Rendezvous& env);

// The ASCII map of a codebook on the grid (top row printed first, as on a page).
std::string CodebookMap(const Rendezvous& env, const Codebook& cb);

int CeilLog2(int n);

}  // namespace saic
