// FORESIGHT_ASAN is 1 in a build with AddressSanitizer (GCC or clang), where
// the stress and limit tests run fewer steps and allow more memory.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define FORESIGHT_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FORESIGHT_ASAN 1
#endif
#endif
