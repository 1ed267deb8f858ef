// mpc3's Controller<3,q> and <8,q> of bench_host for q = BENCH_Q (bench/CMakeLists.txt), and
// their ICC QPs for the peers: one translation unit per q.
#include "bench_host.hpp"

#define BENCH_CAT2(a, b) a##b
#define BENCH_CAT(a, b) BENCH_CAT2(a, b)

namespace bench {
void BENCH_CAT(add_mpc3_, BENCH_Q)(double horizon, std::vector<std::unique_ptr<Contender>>& cs, DenseQp* icc) {
  add_mpc3_q<BENCH_Q>(horizon, cs, icc);
}
}  // namespace bench
