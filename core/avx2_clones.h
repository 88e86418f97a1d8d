#pragma once
// CYLPOSE_AVX2_CLONES on a function's definition: GCC builds it twice, for AVX2 and for the
// baseline x86-64, and the loader binds the one the CPU runs (target_clones; callers see one
// symbol, so it goes on the definition only). Neither target has FMA, so the two clones make the
// same operations and give the same bits. Elsewhere the function is built once.

#if defined(__x86_64__) && defined(__GNUC__)
#define CYLPOSE_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CYLPOSE_AVX2_CLONES
#endif
