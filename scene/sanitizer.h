// Whether this translation unit is built with a sanitizer (GCC's or clang's
// ASan, TSan or MSan): code that swaps the allocator, or tests whose cost
// grows tenfold under one, ask here.
#pragma once

namespace toonbake {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kUnderSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
inline constexpr bool kUnderSanitizer = true;
#else
inline constexpr bool kUnderSanitizer = false;
#endif
#else
inline constexpr bool kUnderSanitizer = false;
#endif

}  // namespace toonbake
