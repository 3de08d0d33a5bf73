#pragma once
// Run-time choice between an AVX2 build and the default build (SSE2 on x86-64) of a hot loop, so
// that one portable binary uses AVX2 where the CPU has it. Used by the grid, HD and DG cores.
//
// Element-wise loops: write the body once as a struct with an always_inline static Run and call
// Dispatch<Kernel>::Best()(...). Both builds compile the same source with the same sum order and
// neither emits FMA (the target adds AVX2 only), so their floats are the same.
// Loops written with intrinsics: mark the AVX2 function COGMAP_TARGET_AVX2 and pick it with
// CpuHasAvx2().
#if defined(__x86_64__) && defined(__GNUC__)
#define COGMAP_SIMD_X86 1
#define COGMAP_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define COGMAP_SIMD_X86 0
#define COGMAP_TARGET_AVX2
#endif

namespace cogmap::simd {

// True when this CPU executes AVX2 (false off x86-64).
inline bool CpuHasAvx2() {
#if COGMAP_SIMD_X86
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

template <typename Kernel, typename Signature = decltype(Kernel::Run)>
struct Dispatch;

template <typename Kernel, typename R, typename... Args>
struct Dispatch<Kernel, R(Args...)> {
  using Fn = R (*)(Args...);
  static R Default(Args... args) { return Kernel::Run(args...); }
#if COGMAP_SIMD_X86
  COGMAP_TARGET_AVX2 static R Avx2(Args... args) { return Kernel::Run(args...); }
#endif
  // Kernel::Run built for this CPU.
  static Fn Best() {
#if COGMAP_SIMD_X86
    static const Fn best = CpuHasAvx2() ? &Avx2 : &Default;
    return best;
#else
    return &Default;
#endif
  }
};

}  // namespace cogmap::simd
