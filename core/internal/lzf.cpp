#include "core/internal/lzf.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>

namespace cylpose::internal {
namespace {

constexpr int kHashLog = 13;  // as Debian builds PCL 1.13 (its lzf.cpp in git says 16)
constexpr std::uint32_t kMaxLiterals = 32;                 // a literal run's most bytes
constexpr std::size_t kMaxBack = std::size_t{1} << 13;     // a copy reaches 8192 bytes back
constexpr std::uint32_t kMaxCopy = (1u << 8) + (1u << 3);  // and copies at most 264

// The table slot of the three bytes in h's low 24 bits (the bits above do not reach it), as
// PCL's IDX computes it: close to a multiplicative hash.
std::uint32_t Slot(std::uint32_t h) {
  return ((h >> (24 - kHashLog)) - h) & ((1u << kHashLog) - 1);
}

// The first j in [from, to) where a[j] != b[j], or `to`; reads a and b in [from, to) only.
std::uint32_t FirstDifference(const std::uint8_t* a, const std::uint8_t* b, std::uint32_t from,
                              std::uint32_t to) {
  std::uint32_t j = from;
  for (; j + 8 <= to; j += 8) {
    std::uint64_t x, y;
    std::memcpy(&x, a + j, 8);
    std::memcpy(&y, b + j, 8);
    if (x != y) return j + static_cast<std::uint32_t>(std::countr_zero(x ^ y)) / 8;
  }
  while (j < to && a[j] == b[j]) ++j;
  return j;
}

}  // namespace

std::size_t LzfCompress(const void* in_data, std::size_t in_size, void* out_data,
                        std::size_t out_capacity) {
  if (in_size == 0 || out_capacity == 0) return 0;
  const auto* const in = static_cast<const std::uint8_t*>(in_data);
  const std::uint8_t* const end = in + in_size;
  auto* const out = static_cast<std::uint8_t*>(out_data);
  // Where each hashed triple was last seen, as an offset into `in` (0: never, which also keeps
  // the first byte from being a copy's source, as in PCL). 32 KiB, kept per thread.
  static thread_local std::array<std::uint32_t, std::size_t{1} << kHashLog> last;
  last.fill(0);

  const std::uint8_t* ip = in;
  // The next output byte; a full run's new length byte may take it one past the end, after
  // which every test below fails, as PCL's do.
  std::ptrdiff_t op = 0;
  std::ptrdiff_t run = 0;  // the open literal run's length byte
  std::uint32_t lit = 0;   // and its bytes so far
  ++op;
  const auto room = [&] { return static_cast<std::ptrdiff_t>(out_capacity) - op; };
  const auto close_run = [&] {  // the run's length, or its byte given back when it is empty
    if (lit > 0) {
      out[run] = static_cast<std::uint8_t>(lit - 1);
    } else {
      op = run;
    }
  };
  const auto open_run = [&] {
    run = op++;
    lit = 0;
  };
  std::uint32_t h = in_size > 1 ? (std::uint32_t{in[0]} << 8) | in[1] : 0;
  while (end - ip > 2) {
    h = (h << 8) | ip[2];
    std::uint32_t& slot = last[Slot(h)];
    const std::uint8_t* ref = in + slot;
    slot = static_cast<std::uint32_t>(ip - in);
    if (ref < ip && static_cast<std::size_t>(ip - ref - 1) < kMaxBack && ref > in &&
        ref[2] == ip[2] && ref[0] == ip[0] && ref[1] == ip[1]) {
      const std::size_t back = static_cast<std::size_t>(ip - ref - 1);
      const std::uint32_t limit = std::min(static_cast<std::uint32_t>(end - ip) - 2, kMaxCopy);
      // At most four bytes for the copy and the next run's length byte (three when the open
      // run is empty and gives its byte back).
      if (room() + (lit == 0 ? 1 : 0) <= 4) return 0;
      close_run();
      // The match's length: PCL first tests bytes 3 to 18 whenever `limit` exceeds 16 (so a
      // match may end up to two bytes past it, at 19), then goes on to `limit`. The same
      // length, found eight bytes at a time.
      std::uint32_t len;
      if (limit <= 16) {
        len = FirstDifference(ref, ip, 3, limit);
      } else {
        len = FirstDifference(ref, ip, 3, 19);
        if (len == 19 && limit > 19) len = FirstDifference(ref, ip, 19, limit);
      }
      len -= 2;  // the stream's length field
      ++ip;
      if (len < 7) {
        out[op++] = static_cast<std::uint8_t>((back >> 8) + (len << 5));
      } else {
        out[op++] = static_cast<std::uint8_t>((back >> 8) + (7u << 5));
        out[op++] = static_cast<std::uint8_t>(len - 7);
      }
      out[op++] = static_cast<std::uint8_t>(back);
      open_run();
      ip += len + 1;
      if (end - ip <= 2) break;
      // The triple that starts at the copy's last byte goes into the table too.
      --ip;
      h = (std::uint32_t{ip[0]} << 8) | ip[1];
      h = (h << 8) | ip[2];
      last[Slot(h)] = static_cast<std::uint32_t>(ip - in);
      ++ip;
    } else {
      if (room() <= 0) return 0;
      ++lit;
      out[op++] = *ip++;
      if (lit == kMaxLiterals) {
        close_run();
        open_run();
      }
    }
  }
  if (room() < 3) return 0;  // the last (at most two) bytes and a run's length byte
  while (ip < end) {
    ++lit;
    out[op++] = *ip++;
    if (lit == kMaxLiterals) {
      close_run();
      open_run();
    }
  }
  close_run();
  return static_cast<std::size_t>(op);
}

std::size_t LzfDecompress(const void* in_data, std::size_t in_size, void* out_data,
                          std::size_t out_capacity) {
  const auto* ip = static_cast<const std::uint8_t*>(in_data);
  const std::uint8_t* const end = ip + in_size;
  auto* const out = static_cast<std::uint8_t*>(out_data);
  std::size_t op = 0;
  if (in_size == 0) return 0;
  while (ip < end) {
    const std::uint32_t control = *ip++;
    if (control < kMaxLiterals) {  // control + 1 literal bytes
      const std::size_t n = control + 1;
      if (n > out_capacity - op || n > static_cast<std::size_t>(end - ip)) return 0;
      std::memcpy(out + op, ip, n);
      op += n;
      ip += n;
      continue;
    }
    std::size_t n = control >> 5;  // a copy
    if (ip == end) return 0;
    if (n == 7) {
      n += *ip++;
      if (ip == end) return 0;
    }
    n += 2;
    const std::size_t back = ((std::size_t{control} & 0x1f) << 8) + *ip++ + 1;
    if (n > out_capacity - op || back > op) return 0;
    const std::uint8_t* ref = out + op - back;
    if (back >= n) {  // disjoint
      std::memcpy(out + op, ref, n);
      op += n;
    } else {  // overlapping: byte by byte, each copied byte read again
      for (std::size_t k = 0; k < n; ++k) out[op + k] = ref[k];
      op += n;
    }
  }
  return op;
}

}  // namespace cylpose::internal
