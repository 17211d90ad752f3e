// cpu_clones.hpp: AUGUR_AVX2_CLONES, which compiles a function for AVX2 and for the baseline and
// lets the loader pick one for the CPU (GCC's target_clones).
#pragma once

// Clang 14 (Debian bookworm's, which builds the fuzz preset) names a target_clones function
// "<name>.ifunc" and leaves the callers in other files unresolved at link time; under clang
// only the baseline is built. Both builds give the same bits (the callers say why).
#if defined(__clang__)
#define AUGUR_AVX2_CLONES
#else
#define AUGUR_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#endif
