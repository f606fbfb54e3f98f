#pragma once
// One evaluated sample, and its byte encoding (shared by the block files on disk and the
// MPI result messages, so both carry exactly the same bytes).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ftstune::exec {

/// What a sample function returns for one index.
///
/// Invariants (checked by the campaign store, campaign/blocks.hpp check_record): `row` holds no
/// '\n' or '\r'; every record of one campaign has `figures.size()` equal to the number of
/// figure names and sets no `fail_bits` bit at or above the number of criteria.
struct Record {
  std::string row;               ///< one CSV row, without its line break
  std::uint64_t fail_bits = 0;   ///< bit c set: criterion c failed; the sample passes iff 0
  std::vector<double> figures;   ///< numbers for the summary (quantiles), in spec order
};

/// Appends the little-endian encoding of (index, record) to `out`:
/// u64 index, u64 fail_bits, u32 n, n × f64 (IEEE bits), u32 len, len bytes of row.
void append_record(std::string& out, std::uint64_t index, const Record& record);

/// Decodes one record at `pos` of `in` and advances `pos`. Returns false (leaving the
/// outputs unspecified) if the bytes end early or a length is implausible.
bool parse_record(const std::string& in, std::size_t& pos, std::uint64_t& index, Record& record);

/// Little-endian fixed-width helpers used by every encoder of this library.
void put_u64(std::string& out, std::uint64_t v);
void put_u32(std::string& out, std::uint32_t v);
bool get_u64(const std::string& in, std::size_t& pos, std::uint64_t& v);
bool get_u32(const std::string& in, std::size_t& pos, std::uint32_t& v);

/// 64-bit FNV-1a of a byte string (the checksum of block files in the manifest).
std::uint64_t fnv1a64(const std::string& bytes);

}  // namespace ftstune::exec
