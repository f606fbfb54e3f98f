#include "exec/record.hpp"

#include <cstring>

namespace ftstune::exec {

void put_u64(std::string& out, std::uint64_t v) {
  char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xffu);
  out.append(b, 8);
}

void put_u32(std::string& out, std::uint32_t v) {
  char b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xffu);
  out.append(b, 4);
}

bool get_u64(const std::string& in, std::size_t& pos, std::uint64_t& v) {
  if (in.size() < pos || in.size() - pos < 8) return false;
  v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(static_cast<unsigned char>(in[pos + i])) << (8 * i);
  pos += 8;
  return true;
}

bool get_u32(const std::string& in, std::size_t& pos, std::uint32_t& v) {
  if (in.size() < pos || in.size() - pos < 4) return false;
  v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(in[pos + i])) << (8 * i);
  pos += 4;
  return true;
}

void append_record(std::string& out, std::uint64_t index, const Record& record) {
  put_u64(out, index);
  put_u64(out, record.fail_bits);
  put_u32(out, static_cast<std::uint32_t>(record.figures.size()));
  for (double x : record.figures) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, 8);
    put_u64(out, bits);
  }
  put_u32(out, static_cast<std::uint32_t>(record.row.size()));
  out.append(record.row);
}

bool parse_record(const std::string& in, std::size_t& pos, std::uint64_t& index, Record& record) {
  std::uint32_t n = 0, len = 0;
  if (!get_u64(in, pos, index) || !get_u64(in, pos, record.fail_bits) || !get_u32(in, pos, n)) return false;
  if ((in.size() - pos) / 8 < n) return false;
  record.figures.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint64_t bits;
    get_u64(in, pos, bits);
    std::memcpy(&record.figures[i], &bits, 8);
  }
  if (!get_u32(in, pos, len) || in.size() - pos < len) return false;
  record.row.assign(in, pos, len);
  pos += len;
  return true;
}

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace ftstune::exec
