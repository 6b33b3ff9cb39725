#pragma once
// The share of real-time speed a test can count on. A sanitizer build (PD_SANITIZE,
// scripts/sanitize.sh) runs the programs several times slower: ASan with UBSan about 3x,
// TSan 5-15x. The tests that run the programs in real time check what they do the same in
// every build, and only the rates they ask for (views, frames, commands over a fixed time)
// scale with this; speed itself is measured by the benchmarks, in the plain build.
namespace pd::test {

#if defined(__SANITIZE_THREAD__)
inline constexpr double kPace = 0.05;
#elif defined(PD_SANITIZE)
inline constexpr double kPace = 0.2;
#else
inline constexpr double kPace = 1.0;
#endif

// `n` scaled by the pace, never below 1.
inline int at_pace(int n) { return n * kPace < 1 ? 1 : static_cast<int>(n * kPace); }

}  // namespace pd::test
