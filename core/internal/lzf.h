#pragma once
// LZF, the compression of a PCD's DATA binary_compressed, as PCL 1.13's lzfCompress and
// lzfDecompress (io/src/lzf.cpp, after Marc Lehmann's liblzf) do it: the same stream, byte for
// byte, written here so that no cylpose program loads libpcl_io, which brings VTK and 55 more
// shared libraries to every start-up (117 -> 81 ms for an empty program linked with cylpose's
// libraries, this VM). PCL's functions stay the reference in the tests (tests/core/lzf_test.cpp).
// Internal to cylpose's libraries.
//
// The stream is a sequence of
//   000LLLLL, then L + 1 literal bytes                      (L + 1 = 1..32)
//   LLLooooo oooooooo          a copy of L + 2 bytes         (L = 1..6)
//   111ooooo LLLLLLLL oooooooo a copy of L + 9 bytes
// where a copy starts o + 1 = 1..8192 bytes back in the output.

#include <cstddef>

namespace cylpose::internal {

// Compresses in[0, in_size) into out[0, out_capacity); the stream's size, or 0 when it does
// not fit there (or either size is 0), as PCL's lzfCompress.
std::size_t LzfCompress(const void* in, std::size_t in_size, void* out, std::size_t out_capacity);

// Decompresses in[0, in_size) into out[0, out_capacity); the bytes written, or 0 when the stream
// is malformed (cut short, a copy from before the output's start) or does not fit.
std::size_t LzfDecompress(const void* in, std::size_t in_size, void* out, std::size_t out_capacity);

}  // namespace cylpose::internal
