#include "campaign/blocks.hpp"

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "src/atomic_file.hpp"
#include "src/errors.hpp"

namespace ftstune::campaign {
namespace fs = std::filesystem;

namespace {
constexpr char kBlockMagic[9] = "FTSBLK01";
constexpr std::size_t kHeaderBytes = 8 + 24;
}  // namespace

std::string block_path(const std::string& dir, std::uint64_t id) {
  char name[64];
  std::snprintf(name, sizeof name, "block-%08" PRIu64 ".bin", id);
  return (fs::path(dir) / "blocks" / name).string();
}

std::string block_header(std::uint64_t id, std::uint64_t first, std::uint64_t count) {
  std::string h(kBlockMagic, 8);
  exec::put_u64(h, id);
  exec::put_u64(h, first);
  exec::put_u64(h, count);
  return h;
}

std::string check_block(const CampaignSpec& spec, const Manifest::Block& b, const std::string& bytes) {
  if (bytes.size() != b.bytes) return "size " + std::to_string(bytes.size()) + " != " + std::to_string(b.bytes);
  if (exec::fnv1a64(bytes) != b.hash) return "checksum mismatch";
  if (bytes.compare(0, 8, kBlockMagic) != 0) return "bad magic";
  std::size_t pos = 8;
  std::uint64_t id, first, count;
  exec::get_u64(bytes, pos, id);
  exec::get_u64(bytes, pos, first);
  exec::get_u64(bytes, pos, count);
  if (id != b.id || first != block_first(spec, b.id) || count != block_samples(spec, b.id) || count != b.samples)
    return "header does not match block " + std::to_string(b.id);
  return {};
}

std::string check_record(const CampaignSpec& spec, const exec::Record& r) {
  if (r.row.find_first_of("\r\n") != std::string::npos) return "its CSV row contains a line break";
  if (r.figures.size() != spec.summary.figures.size())
    return "it has " + std::to_string(r.figures.size()) + " figures, the summary spec names " +
           std::to_string(spec.summary.figures.size());
  const std::size_t nc = spec.summary.criteria.size();
  if (nc < 64 && (r.fail_bits >> nc) != 0)
    return "fail_bits sets a bit at or above the " + std::to_string(nc) + " criteria";
  return {};
}

void finalize(const std::string& dir, const Manifest& m, bool durable, const Finisher& finisher,
              CampaignSummary& summary) {
  const CampaignSpec& spec = m.spec;
  const std::size_t nc = spec.summary.criteria.size(), nf = spec.summary.figures.size();
  std::vector<std::uint64_t> fail_counts(nc, 0);
  std::uint64_t failed = 0;
  std::vector<std::vector<double>> figures(nf);
  for (auto& v : figures) v.reserve(static_cast<std::size_t>(spec.samples));
  AtomicFile csv((fs::path(dir) / "samples.csv").string(), durable);
  csv.write(spec.csv_header);
  csv.write("\n", 1);
  exec::Record rec;
  std::uint64_t expect = 0;
  for (const Manifest::Block& b : m.blocks) {
    const std::string path = block_path(dir, b.id);
    const std::string bytes = read_file(path);
    if (std::string why = check_block(spec, b, bytes); !why.empty()) throw FileError(path + ": " + why + " (damaged since it was written)");
    std::size_t pos = kHeaderBytes;
    for (std::uint64_t j = 0; j < b.samples; ++j) {
      std::uint64_t index = 0;
      if (!exec::parse_record(bytes, pos, index, rec) || index != expect)
        throw FileError(path + ": record " + std::to_string(j) + " is malformed");
      csv.write(rec.row);
      csv.write("\n", 1);
      if (rec.fail_bits) ++failed;
      for (std::size_t c = 0; c < nc; ++c) fail_counts[c] += (rec.fail_bits >> c) & 1u;
      for (std::size_t k = 0; k < nf; ++k) figures[k].push_back(rec.figures[k]);
      if (finisher.record) finisher.record(index, rec);
      ++expect;
    }
    if (pos != bytes.size()) throw FileError(path + ": trailing bytes");
  }
  if (expect != spec.samples)
    throw FileError("blocks hold " + std::to_string(expect) + " samples, not " + std::to_string(spec.samples));
  csv.commit();
  summary = summarize_records(spec.summary, spec.samples, fail_counts, failed, figures);
  write_file_atomic((fs::path(dir) / "summary.json").string(), summary_json(spec, summary), durable);
  if (finisher.write) finisher.write(dir, summary);
}

}  // namespace ftstune::campaign
