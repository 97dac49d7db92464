#pragma once
// Eigen as every regbench translation unit must see it: the same heap allocator and the same
// alignment as Debian's prebuilt libceres.a (compiled for baseline x86-64: 16-byte alignment, heap
// blocks straight from malloc).
//
// Why it matters: Eigen's allocation functions (internal::aligned_malloc, PlainObjectBase::resize,
// …) are inline, so every object file carries its own copy and the linker keeps one of them for the
// whole program. Compiled with AVX or AVX-512, Eigen switches to its own over-aligning allocator
// (the malloc'd pointer stored just before the block, freed with free(p[-1])) — even when
// EIGEN_MAX_ALIGN_BYTES=16 limits what it assumes. A matrix allocated by Ceres's copy and freed by
// ours then passes a malloc chunk header to free(); which copy wins depends on inlining and link
// order, so an unrelated edit can move the crash. The build (CMakeLists.txt) therefore defines
// EIGEN_MAX_ALIGN_BYTES=16 for every file and, with -march=native, EIGEN_DONT_VECTORIZE (our hot
// loops are plain arrays that GCC vectorises for the host; Eigen's own kernels stay generic).
#include <Eigen/Core>

static_assert(EIGEN_DEFAULT_ALIGN_BYTES == 16 && EIGEN_MALLOC_ALREADY_ALIGNED == 1 &&
                  EIGEN_MAX_STATIC_ALIGN_BYTES == 16,
              "Eigen's allocator differs from libceres.a's: see regbench/core/eigen_abi.hpp");
