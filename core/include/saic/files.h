// Files on disk: configs (protobuf text format), codebooks, Q-tables and results (binary
// protobuf plus the proto3 JSON mapping). Separate from saic_core so that the core has no
// serialization in it.
//
// Error policy: anything read from a file is outside input. A bad file raises InputError with
// one message that names the file, the line where one exists, the field and what is wrong;
// nothing is written half (write to a temporary file in the same folder, then rename).
#pragma once

#include <string>

#include "artifacts.pb.h"
#include "config.pb.h"
#include "saic/codebook.h"
#include "saic/experiment.h"
#include "saic/learner.h"

namespace saic {

inline constexpr unsigned kFormatVersion = 1;

// Parses and validates a text-format experiment config. The returned params carry the spec's
// defaults for every field the file does not set.
ExperimentParams LoadConfig(const std::string& path, pb::ExperimentConfig* raw = nullptr);
ExperimentParams ParseConfig(const std::string& text, const std::string& name,
                             pb::ExperimentConfig* raw = nullptr);
// The built-in defaults (the spec's values), as a config message.
pb::ExperimentConfig DefaultConfig();

LearnerParams ToLearnerParams(const pb::LearnerConfig& c);

pb::Codebook CodebookToProto(const Codebook& cb, const Rendezvous& env, const std::string& scheme,
                             int agent_id, const std::vector<double>& values = {});
// Checks the format version, the grid and the codes; throws InputError naming `path`.
Codebook CodebookFromProto(const pb::Codebook& msg, const Rendezvous& env,
                           const std::string& path);

// A Q-table file: layout "joint" (the centralized learner) or "own_code" (a decentralized one).
pb::QTable QTableProto(const std::string& scheme, std::vector<unsigned> agents, int states,
                       int actions, const std::string& layout, int received,
                       const std::vector<double>& q, const std::vector<double>& visits,
                       const Rendezvous& env);

// Atomic writes: `path` appears complete or not at all.
void WriteFileAtomically(const std::string& path, const std::string& bytes);
// Writes base + ".pb" (binary) and base + ".json" (proto3 JSON mapping).
void WriteMessage(const std::string& base, const google::protobuf::Message& msg);
void WriteJson(const std::string& path, const google::protobuf::Message& msg);
// Reads a binary message; throws InputError naming the file if it cannot be parsed.
void ReadMessage(const std::string& path, google::protobuf::Message* msg);
std::string ReadFile(const std::string& path);

}  // namespace saic
