#pragma once
// manifest.txt of a campaign directory: the identity, the shard, and each complete block's
// sample count, size and FNV-1a, as lines of text ("key value"), escaped where a value may
// hold any byte. Written last and atomically by the store; read on resume and merge.

#include <cstdint>
#include <string>
#include <vector>

#include "campaign/spec.hpp"

namespace ftstune::campaign {

inline constexpr const char* kManifestName = "manifest.txt";

struct Manifest {
  CampaignSpec spec;
  Shard shard;
  struct Block {
    std::uint64_t id = 0, samples = 0, bytes = 0, hash = 0;
  };
  std::vector<Block> blocks;  ///< sorted by id
  bool complete = false;      ///< every block of the shard is listed (and, unsharded, outputs written)
};

std::string format_manifest(const Manifest& m);
/// Parses format_manifest's text; throws ProblemError naming the line and the rule.
Manifest parse_manifest(const std::string& text);
/// DIR/manifest.txt.
std::string manifest_path(const std::string& dir);
/// The manifest of the campaign in `dir`: throws ProblemError naming the file when there is
/// none (not a campaign directory) or it is damaged, FileError when it cannot be read.
Manifest read_manifest(const std::string& dir);

}  // namespace ftstune::campaign
