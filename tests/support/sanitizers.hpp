#pragma once
// Whether this test build runs under AddressSanitizer. GCC defines
// __SANITIZE_ADDRESS__; clang answers __has_feature(address_sanitizer).
// Instrumented code runs ~8x slower and needs several times the memory, so
// a few heavy statistical tests shrink their sample there: their statistics
// are checked in the release build, the sanitizers check the code paths.

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROTKIT_TEST_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(ROTKIT_TEST_UNDER_ASAN)
#define ROTKIT_TEST_UNDER_ASAN 1
#endif

namespace rotkit_test {
#if defined(ROTKIT_TEST_UNDER_ASAN)
constexpr bool kUnderSanitizer = true;
#else
constexpr bool kUnderSanitizer = false;
#endif
}  // namespace rotkit_test
