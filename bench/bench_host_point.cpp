// One sweep point of bench_host, (BENCH_Q, BENCH_P) from bench/CMakeLists.txt: its contenders'
// templates are instantiated here, one translation unit per point (compile time and memory).
#include "bench_host.hpp"

#define BENCH_CAT2(a, b, c) a##b##_##c
#define BENCH_CAT(a, b, c) BENCH_CAT2(a, b, c)

namespace bench {
void BENCH_CAT(point_, BENCH_Q, BENCH_P)(Output& out, const Params& prm) { point<BENCH_Q, BENCH_P>(out, prm); }
}  // namespace bench
