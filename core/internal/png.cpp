#include "core/internal/png.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/files.h"

namespace cylpose {
namespace {

// Symbols a block holds before its code is built, as zlib's level 1 (memLevel 8: 1 << 14).
constexpr int kBlockSymbols = 16384;
constexpr int kMaxRun = 258;         // deflate's longest copy
constexpr int kLitLenSymbols = 286;  // 0-255 literals, 256 end of block, 257-285 lengths
constexpr int kCodeLengthSymbols = 19;

// RFC 1951 3.2.5: the lengths' symbols 257 + i, their base lengths and extra bits.
constexpr std::array<int, 29> kLengthBase = {3,  4,  5,  6,   7,   8,   9,   10,  11, 13,
                                             15, 17, 19, 23,  27,  31,  35,  43,  51, 59,
                                             67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr std::array<int, 29> kLengthExtra = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                              2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
// RFC 1951 3.2.7: the order the code-length code's lengths are written in.
constexpr std::array<int, kCodeLengthSymbols> kCodeLengthOrder = {
    16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

// The length symbol's index (0-28) of a copy of `length` bytes (3-258).
constexpr std::array<std::uint8_t, 256> kLengthCode = [] {
  std::array<std::uint8_t, 256> code{};
  for (int length = 3; length <= kMaxRun; ++length) {
    int c = 28;
    if (length < kMaxRun) {
      c = 0;
      while (c + 1 < 28 && kLengthBase[c + 1] <= length) ++c;
    }
    code[length - 3] = static_cast<std::uint8_t>(c);
  }
  return code;
}();

// Bits written least significant first (RFC 1951 3.1.1), eight bytes stored at a time into a
// buffer with eight bytes to spare.
class BitWriter {
 public:
  explicit BitWriter(std::uint8_t* out) : out_(out) {}
  // count <= 32.
  void Put(std::uint64_t bits, int count) {
    acc_ |= bits << filled_;
    filled_ += count;
    std::memcpy(out_, &acc_, 8);
    out_ += filled_ >> 3;
    acc_ >>= filled_ & ~7;
    filled_ &= 7;
  }
  // The pointer past the last byte begun.
  std::uint8_t* Finish() {
    std::memcpy(out_, &acc_, 8);
    return out_ + (filled_ + 7) / 8;
  }

 private:
  std::uint8_t* out_;
  std::uint64_t acc_{0};
  int filled_{0};
};

}  // namespace

// At least two symbols, since zlib's inflate refuses an incomplete code of more than one.
// Minimum redundancy by Moffat and Katajainen's in-place method on the frequencies in increasing
// order; lengths over max_bits are moved to it and the code made complete again by deepening the
// deepest shorter leaves (as miniz does).
void internal::HuffmanCodeLengths(const std::uint32_t* freq, int n, int max_bits,
                                  std::uint8_t* lengths) {
  std::array<std::pair<std::uint32_t, int>, kLitLenSymbols> used;
  int m = 0;
  for (int s = 0; s < n; ++s) {
    lengths[s] = 0;
    if (freq[s] > 0) used[m++] = {freq[s], s};
  }
  for (int s = 0; m < 2; ++s) {  // a code of one symbol is incomplete: add one unused
    if (freq[s] == 0) used[m++] = {1, s};
  }
  std::sort(used.begin(), used.begin() + m);
  std::array<std::uint32_t, kLitLenSymbols> a;
  for (int i = 0; i < m; ++i) a[i] = used[i].first;
  // Moffat and Katajainen: a[] becomes the leaves' depths, a[0] the deepest.
  a[0] += a[1];
  int root = 0, leaf = 2;
  for (int next = 1; next < m - 1; ++next) {
    if (leaf >= m || a[root] < a[leaf]) {
      a[next] = a[root];
      a[root++] = static_cast<std::uint32_t>(next);
    } else {
      a[next] = a[leaf++];
    }
    if (leaf >= m || (root < next && a[root] < a[leaf])) {
      a[next] += a[root];
      a[root++] = static_cast<std::uint32_t>(next);
    } else {
      a[next] += a[leaf++];
    }
  }
  a[m - 2] = 0;
  for (int next = m - 3; next >= 0; --next) a[next] = a[a[next]] + 1;
  int available = 1, used_here = 0, depth = 0;
  root = m - 2;
  int next = m - 1;
  while (available > 0) {
    while (root >= 0 && static_cast<int>(a[root]) == depth) {
      ++used_here;
      --root;
    }
    while (available > used_here) {
      a[next--] = static_cast<std::uint32_t>(depth);
      --available;
    }
    available = 2 * used_here;
    ++depth;
    used_here = 0;
  }
  // Count the leaves per depth, the ones below max_bits moved up to it, and complete the code.
  std::array<int, kLitLenSymbols + 1> count{};
  for (int i = 0; i < m; ++i) ++count[std::min<std::uint32_t>(a[i], max_bits)];
  std::uint32_t kraft = 0;  // in units of 2^-max_bits
  for (int len = 1; len <= max_bits; ++len) kraft += count[len] << (max_bits - len);
  while (kraft != (1u << max_bits)) {
    --count[max_bits];
    for (int len = max_bits - 1; len > 0; --len) {
      if (count[len] != 0) {
        --count[len];
        count[len + 1] += 2;
        break;
      }
    }
    --kraft;
  }
  // The most frequent symbols take the shortest lengths.
  int j = m;
  for (int len = 1; len <= max_bits; ++len) {
    for (int k = count[len]; k > 0; --k) lengths[used[--j].second] = static_cast<std::uint8_t>(len);
  }
}

namespace {

using internal::HuffmanCodeLengths;

// Canonical codes (RFC 1951 3.2.2), bit-reversed for writing least significant bit first.
void CanonicalCodes(const std::uint8_t* lengths, int n, std::uint32_t* codes) {
  std::array<int, 16> count{};
  for (int s = 0; s < n; ++s) ++count[lengths[s]];
  count[0] = 0;
  std::array<std::uint32_t, 16> next{};
  std::uint32_t code = 0;
  for (int len = 1; len < 16; ++len) {
    code = (code + count[len - 1]) << 1;
    next[len] = code;
  }
  for (int s = 0; s < n; ++s) {
    const int len = lengths[s];
    if (len == 0) continue;
    const std::uint32_t c = next[len]++;
    std::uint32_t reversed = 0;
    for (int b = 0; b < len; ++b) reversed |= ((c >> b) & 1u) << (len - 1 - b);
    codes[s] = reversed;
  }
}

// One dynamic-Huffman block (RFC 1951 3.2.7) of symbols[0, count) with their literal/length
// frequencies `freq` (the end of block not yet counted). Distances are all 1: the distance code
// is codes 0 and 1 of one bit each, complete, of which 0 is the only one used.
void WriteBlock(const std::uint16_t* symbols, int count, std::uint32_t* freq, bool final,
                BitWriter* bits) {
  freq[256] = 1;
  std::array<std::uint8_t, kLitLenSymbols> lit_lengths;
  HuffmanCodeLengths(freq, kLitLenSymbols, 15, lit_lengths.data());
  std::array<std::uint32_t, kLitLenSymbols> lit_codes{};
  CanonicalCodes(lit_lengths.data(), kLitLenSymbols, lit_codes.data());
  int hlit = kLitLenSymbols;
  while (lit_lengths[hlit - 1] == 0) --hlit;
  constexpr int kHdist = 2;

  // The code lengths, literal/length then distance, run-length coded by symbols 16-18.
  std::array<std::uint8_t, kLitLenSymbols + kHdist> all;
  std::copy_n(lit_lengths.begin(), hlit, all.begin());
  all[hlit] = 1;
  all[hlit + 1] = 1;
  const int total = hlit + kHdist;
  std::array<std::pair<std::uint8_t, std::uint8_t>, kLitLenSymbols + kHdist> cl;  // symbol, extra
  int ncl = 0;
  std::array<std::uint32_t, kCodeLengthSymbols> cl_freq{};
  for (int i = 0; i < total;) {
    const std::uint8_t v = all[i];
    int run = 1;
    while (i + run < total && all[i + run] == v) ++run;
    if (v == 0 && run >= 3) {
      const int r = std::min(run, 138);
      cl[ncl++] = {static_cast<std::uint8_t>(r >= 11 ? 18 : 17),
                   static_cast<std::uint8_t>(r >= 11 ? r - 11 : r - 3)};
      i += r;
    } else {
      cl[ncl++] = {v, 0};
      ++i;
      for (--run; v != 0 && run >= 3;) {
        const int r = std::min(run, 6);
        cl[ncl++] = {16, static_cast<std::uint8_t>(r - 3)};
        i += r;
        run -= r;
      }
    }
  }
  for (int k = 0; k < ncl; ++k) ++cl_freq[cl[k].first];
  std::array<std::uint8_t, kCodeLengthSymbols> cl_lengths;
  HuffmanCodeLengths(cl_freq.data(), kCodeLengthSymbols, 7, cl_lengths.data());
  std::array<std::uint32_t, kCodeLengthSymbols> cl_codes{};
  CanonicalCodes(cl_lengths.data(), kCodeLengthSymbols, cl_codes.data());
  int hclen = kCodeLengthSymbols;
  while (hclen > 4 && cl_lengths[kCodeLengthOrder[hclen - 1]] == 0) --hclen;

  bits->Put(final ? 1 : 0, 1);
  bits->Put(2, 2);  // dynamic Huffman codes
  bits->Put(hlit - 257, 5);
  bits->Put(kHdist - 1, 5);
  bits->Put(hclen - 4, 4);
  for (int k = 0; k < hclen; ++k) bits->Put(cl_lengths[kCodeLengthOrder[k]], 3);
  static constexpr std::array<int, 3> kRepeatExtra = {2, 3, 7};  // symbols 16, 17, 18
  for (int k = 0; k < ncl; ++k) {
    const int s = cl[k].first;
    bits->Put(cl_codes[s], cl_lengths[s]);
    if (s >= 16) bits->Put(cl[k].second, kRepeatExtra[s - 16]);
  }

  // Every symbol's bits in one entry: a literal's code, or a length's code, its extra bits and
  // the distance's code (0, one bit: 0) after them.
  std::array<std::uint32_t, 512> entry_bits;
  std::array<std::uint8_t, 512> entry_count;
  for (int s = 0; s < 256; ++s) {
    entry_bits[s] = lit_codes[s];
    entry_count[s] = lit_lengths[s];
  }
  for (int length = 3; length <= kMaxRun; ++length) {
    const int c = kLengthCode[length - 3];
    const int len = lit_lengths[257 + c];
    entry_bits[256 + length - 3] =
        lit_codes[257 + c] | static_cast<std::uint32_t>(length - kLengthBase[c]) << len;
    entry_count[256 + length - 3] = static_cast<std::uint8_t>(len + kLengthExtra[c] + 1);
  }
  for (int k = 0; k < count; ++k) bits->Put(entry_bits[symbols[k]], entry_count[symbols[k]]);
  bits->Put(lit_codes[256], lit_lengths[256]);
}

// How many bytes from data[i] on (at most `limit`) equal `value`.
int RunLength(const std::uint8_t* data, int i, int limit, std::uint8_t value) {
  int run = 0;
#if defined(__SSE2__)
  const __m128i v = _mm_set1_epi8(static_cast<char>(value));
  while (run + 16 <= limit) {
    const __m128i chunk = _mm_loadu_si128(reinterpret_cast<const __m128i*>(data + i + run));
    const unsigned differ =
        ~static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(chunk, v))) & 0xFFFFu;
    if (differ != 0) return run + std::countr_zero(differ);
    run += 16;
  }
#endif
  while (run < limit && data[i + run] == value) ++run;
  return run;
}

}  // namespace

// zlib's checksum (RFC 1950 8.2) 16 bytes a step: the sums' update over a step is
// s1 += sum b_i, s2 += 16 s1 + sum (16 - i) b_i; over up to 347 steps (5,552 bytes, zlib's NMAX)
// no 32-bit lane overflows before the sums are reduced modulo 65521.
std::uint32_t internal::Adler32(const std::uint8_t* p, std::size_t n) {
  constexpr std::uint32_t kMod = 65521;
  std::uint64_t s1 = 1, s2 = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i weights_lo = _mm_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9);
  const __m128i weights_hi = _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1);
  const auto sum = [](__m128i v) {
    alignas(16) std::uint32_t lanes[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(lanes), v);
    return std::uint64_t{lanes[0]} + lanes[1] + lanes[2] + lanes[3];
  };
  while (n >= 16) {
    const std::size_t steps = std::min<std::size_t>(n / 16, 5552 / 16);
    __m128i v1 = zero, v2 = zero, vw = zero;
    for (std::size_t k = 0; k < steps; ++k, p += 16) {
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
      v2 = _mm_add_epi32(v2, v1);
      v1 = _mm_add_epi32(v1, _mm_sad_epu8(b, zero));
      vw = _mm_add_epi32(vw, _mm_madd_epi16(_mm_unpacklo_epi8(b, zero), weights_lo));
      vw = _mm_add_epi32(vw, _mm_madd_epi16(_mm_unpackhi_epi8(b, zero), weights_hi));
    }
    s2 = (s2 + 16 * steps * s1 + 16 * sum(v2) + sum(vw)) % kMod;
    s1 = (s1 + sum(v1)) % kMod;
    n -= steps * 16;
  }
#endif
  for (; n > 0; --n) {
    s1 += *p++;
    s2 += s1;
  }
  return static_cast<std::uint32_t>((s2 % kMod) << 16 | (s1 % kMod));
}

namespace {

// At most 15 bits a byte (a literal's longest code; a copy's 21 bits cover 3 bytes or more),
// a block's header at most 17 + 19 * 3 + 288 * 14 bits (under 520 bytes), a block per
// kBlockSymbols bytes or more; the zlib header and trailer and the bit writer's 8 bytes to spare.
size_t DeflateBound(int n) {
  return 2 + static_cast<size_t>(n) * 15 / 8 + (static_cast<size_t>(n) / kBlockSymbols + 1) * 520 +
         4 + 8;
}

// Scratch of n elements, whatever it held: a new vector when its capacity is short (no copy of
// the old elements), else resized within it (no bytes written).
template <class T>
void Reserve(UninitializedVector<T>* v, size_t n) {
  if (v->capacity() < n) {
    *v = UninitializedVector<T>(n);
  } else {
    v->resize(n);
  }
}

// The zlib stream of data[0, n) from o, DeflateBound(n) bytes at most; the end of the stream.
std::uint8_t* Deflate(const std::uint8_t* data, int n, PngScratch* scratch, std::uint8_t* o) {
  Reserve(&scratch->symbols, kBlockSymbols + 16);
  *o++ = 0x78;  // deflate, a 32 KiB window
  *o++ = 0x01;  // the fastest level, no dictionary (0x7801 is a multiple of 31)
  BitWriter bits(o);
  int i = 0;
  bool final = false;
  while (!final) {
    // Four histograms in turn, so that runs of one byte value do not wait on one counter.
    std::array<std::array<std::uint32_t, kLitLenSymbols>, 4> hist{};
    int count = 0;
    std::uint16_t* sym = scratch->symbols.data();
    while (i < n && count < kBlockSymbols) {
#if defined(__SSE2__)
      if (i >= 1 && i + 32 <= n && count + 16 <= kBlockSymbols) {
        // Runs start where a byte and the two after it equal the byte before.
        const auto* p = reinterpret_cast<const __m128i*>(data + i);
        const auto* q = reinterpret_cast<const __m128i*>(data + i - 1);
        const std::uint32_t eq =
            static_cast<std::uint32_t>(
                _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(p), _mm_loadu_si128(q)))) |
            static_cast<std::uint32_t>(
                _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(p + 1), _mm_loadu_si128(q + 1))))
                << 16;
        const std::uint32_t starts = eq & (eq >> 1) & (eq >> 2) & 0xFFFFu;
        const int literals = starts == 0 ? 16 : std::countr_zero(starts);
        for (int k = 0; k < literals; ++k) {
          const std::uint8_t b = data[i + k];
          sym[count + k] = b;
          ++hist[k & 3][b];
        }
        count += literals;
        i += literals;
        if (starts == 0) continue;
        const int run = RunLength(data, i, std::min(kMaxRun, n - i), data[i - 1]);
        sym[count++] = static_cast<std::uint16_t>(256 + run - 3);
        ++hist[0][257 + kLengthCode[run - 3]];
        i += run;
        continue;
      }
#endif
      const int run = i >= 1 ? RunLength(data, i, std::min(kMaxRun, n - i), data[i - 1]) : 0;
      if (run >= 3) {
        sym[count++] = static_cast<std::uint16_t>(256 + run - 3);
        ++hist[0][257 + kLengthCode[run - 3]];
        i += run;
      } else {
        sym[count++] = data[i];
        ++hist[0][data[i]];
        ++i;
      }
    }
    final = i == n;
    for (int s = 0; s < kLitLenSymbols; ++s) hist[0][s] += hist[1][s] + hist[2][s] + hist[3][s];
    WriteBlock(sym, count, hist[0].data(), final, &bits);
  }
  o = bits.Finish();
  const std::uint32_t adler = internal::Adler32(data, static_cast<size_t>(n));
  for (int b = 3; b >= 0; --b) *o++ = static_cast<std::uint8_t>(adler >> (8 * b));
  return o;
}

std::uint8_t* PutBigEndian(std::uint8_t* p, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) p[b] = static_cast<std::uint8_t>(v >> (24 - 8 * b));
  return p + 4;
}

// A chunk begun at `start` (its length and type, then its data) and its data ending at `end`:
// the length written, the CRC after the data; the chunk's end.
std::uint8_t* CloseChunk(std::uint8_t* start, std::uint8_t* end) {
  const size_t length = static_cast<size_t>(end - start) - 8;
  PutBigEndian(start, static_cast<std::uint32_t>(length));
  return PutBigEndian(
      end, static_cast<std::uint32_t>(crc32_z(crc32_z(0, nullptr, 0), start + 4, length + 4)));
}

}  // namespace

void EncodePng(const PngImage& image, PngScratch* scratch) {
  if (image.pixels == nullptr || image.width <= 0 || image.height <= 0 ||
      (image.channels != 1 && image.channels != 3) ||
      (image.bit_depth != 8 && image.bit_depth != 16) ||
      static_cast<std::int64_t>(image.width) * image.height * image.channels * 2 >
          (std::int64_t{1} << 30)) {
    throw std::invalid_argument("EncodePng: not an 8- or 16-bit grey or colour image under 1 GiB");
  }
  const int bytes_per_sample = image.bit_depth / 8;
  const int bpp = image.channels * bytes_per_sample;  // the SUB filter's distance
  const int row_bytes = image.width * bpp;
  const int n = image.height * (row_bytes + 1);
  Reserve(&scratch->filtered, static_cast<size_t>(n));
  std::uint8_t* const f = scratch->filtered.data();
  std::vector<std::uint8_t> row(static_cast<size_t>(row_bytes));
  const auto* pixels = static_cast<const std::uint8_t*>(image.pixels);
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* src = pixels + static_cast<size_t>(y) * row_bytes;
    // PNG's samples are big-endian and its colour RGB: this machine's order, and B, G, R when
    // `bgr`, swapped into them.
    const bool swap_colour = image.bgr && image.channels == 3;
    if (image.bit_depth == 16) {
      for (int k = 0; k < row_bytes; k += 2) {
        row[k] = src[k + 1];
        row[k + 1] = src[k];
      }
      if (swap_colour) {
        for (int k = 0; k < row_bytes; k += 6) {
          std::swap(row[k], row[k + 4]);
          std::swap(row[k + 1], row[k + 5]);
        }
      }
      src = row.data();
    } else if (swap_colour) {
      for (int k = 0; k < row_bytes; k += 3) {
        row[k] = src[k + 2];
        row[k + 1] = src[k + 1];
        row[k + 2] = src[k];
      }
      src = row.data();
    }
    std::uint8_t* dst = f + static_cast<size_t>(y) * (row_bytes + 1);
    dst[0] = 1;  // SUB
    for (int k = 0; k < bpp; ++k) dst[1 + k] = src[k];
    for (int k = bpp; k < row_bytes; ++k)
      dst[1 + k] = static_cast<std::uint8_t>(src[k] - src[k - bpp]);
  }

  // The signature, IHDR (13 bytes), IDAT, IEND; 12 bytes of length, type and CRC a chunk.
  UninitializedVector<std::uint8_t>& file = scratch->file;
  Reserve(&file, 8 + 25 + 12 + DeflateBound(n) + 12);
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::memcpy(file.data(), kSignature, 8);
  std::uint8_t* chunk = file.data() + 8;
  std::memcpy(chunk + 4, "IHDR", 4);
  std::uint8_t* o = PutBigEndian(chunk + 8, static_cast<std::uint32_t>(image.width));
  o = PutBigEndian(o, static_cast<std::uint32_t>(image.height));
  *o++ = static_cast<std::uint8_t>(image.bit_depth);
  *o++ = image.channels == 1 ? 0 : 2;  // grey, or RGB
  *o++ = 0;                            // deflate
  *o++ = 0;                            // the five filters
  *o++ = 0;                            // no interlace
  chunk = CloseChunk(chunk, o);
  std::memcpy(chunk + 4, "IDAT", 4);
  chunk = CloseChunk(chunk, Deflate(f, n, scratch, chunk + 8));
  std::memcpy(chunk + 4, "IEND", 4);
  chunk = CloseChunk(chunk, chunk + 8);
  file.resize(static_cast<size_t>(chunk - file.data()));
}

std::vector<std::uint8_t> EncodePng(const PngImage& image) {
  PngScratch scratch;
  EncodePng(image, &scratch);
  return std::vector<std::uint8_t>(scratch.file.begin(), scratch.file.end());
}

void WritePng(const std::filesystem::path& path, const PngImage& image, PngScratch* scratch) {
  PngScratch own;
  if (scratch == nullptr) scratch = &own;
  EncodePng(image, scratch);
  WriteFileBytes(path, scratch->file.data(), scratch->file.size());
}

}  // namespace cylpose
