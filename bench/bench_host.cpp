// bench_host: mpc3 against the peers, native, on the task of bench/task.py (the same scenario,
// plant, limits and disturbance in C++), all contenders in this one process, their closed loops
// interleaved loop by loop. bench/README.md says what is measured and how; bench_host.hpp has the contenders.
//
//   bench_host [--quick] [--reps N] [--steps N] [--out results_native.json]
//
// Each sweep point (q, p) is compiled in its own translation unit (bench_host_point.cpp).
#include "bench_host.hpp"

#include <malloc.h>
#include <sys/utsname.h>

// ---- heap allocation counter (glibc): calls of malloc/calloc/realloc while counting ------------
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
namespace bench {
long g_allocs = 0;
bool g_counting = false;
}  // namespace bench
using bench::g_allocs;
using bench::g_counting;
extern "C" void* malloc(std::size_t n) {
  if (g_counting) ++g_allocs;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  if (g_counting) ++g_allocs;
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (g_counting) ++g_allocs;
  return __libc_realloc(p, n);
}
void* operator new(std::size_t n) {
  if (g_counting) ++g_allocs;
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }


namespace bench {
#define BENCH_DECLARE_POINT(q, p) void point_##q##_##p(Output&, const Params&);
BENCH_POINTS(BENCH_DECLARE_POINT)
#define BENCH_DECLARE_Q(q) void add_mpc3_##q(double, std::vector<std::unique_ptr<Contender>>&, DenseQp*);
BENCH_QS(BENCH_DECLARE_Q)
void add_mpc3(int q, double horizon, std::vector<std::unique_ptr<Contender>>& cs, DenseQp* icc) {
#define BENCH_CASE_Q(q_) \
  if (q == q_) return add_mpc3_##q_(horizon, cs, icc);
  BENCH_QS(BENCH_CASE_Q)
  std::fprintf(stderr, "bench_host: q = %d not compiled in\n", q);
  std::exit(2);
}
}  // namespace bench

namespace {
std::string machine() {
  std::string s;
  utsname u;
  if (uname(&u) == 0) s += std::string(u.sysname) + " " + u.release + " " + u.machine;
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model;
  int cores = 0;
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) {
      ++cores;
      if (model.empty()) model = line.substr(line.find(':') + 2);
    }
  return s + ", " + model + " (" + std::to_string(cores) + " logical CPUs)";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace bench;
  Params prm;
  std::string out_path = "results_native.json";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") prm.quick = true, prm.reps = 2;
    else if (a == "--reps" && i + 1 < argc) prm.reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--steps" && i + 1 < argc) prm.steps = std::max(2, std::atoi(argv[++i]));
    else if (a == "--out" && i + 1 < argc) out_path = argv[++i];
    else {
      std::printf("usage: %s [--quick] [--reps N] [--steps N] [--out FILE]\n", argv[0]);
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  std::printf("bench_host: %s\ncompiler: %s, flags: %s\nDAQP %s, OSQP %s, TinyMPC %s\n", machine().c_str(),
              __VERSION__, BENCH_CXX_FLAGS, BENCH_DAQP_VERSION, BENCH_OSQP_VERSION, BENCH_TINYMPC_VERSION);
  std::printf("loop: %d steps, %d repetitions; ns per step: median/p99/worst of the per-step minimum over the "
              "repetitions\n", prm.steps, prm.reps);
  Output out;
  // The paper's Fig. 4: q = 1..6 at p = 5; p = 5..200 at q = 3 and q = 6 (BENCH_POINTS, set in
  // bench/CMakeLists.txt). --quick: q = 1, 3, 6 at p = 5 and p = 5, 20, 200.
  auto quick_point = [](int q, int p) {
    return (p == 5 && (q == 1 || q == 3 || q == 6)) || ((q == 3 || q == 6) && (p == 20 || p == 200));
  };
#define BENCH_RUN_POINT(q, p) \
  if (!prm.quick || quick_point(q, p)) bench::point_##q##_##p(out, prm);
  BENCH_POINTS(BENCH_RUN_POINT)
  std::ofstream f(out_path);
  f << "{\"kind\":\"host_native\",\"machine\":\"" << json_escape(machine()) << "\",\"compiler\":\"" << __VERSION__
    << "\",\"flags\":\"" << BENCH_CXX_FLAGS << "\",\"daqp\":\"" << BENCH_DAQP_VERSION << "\",\"osqp\":\""
    << BENCH_OSQP_VERSION << "\",\"tinympc\":\"" << BENCH_TINYMPC_VERSION << "\",\"steps\":" << prm.steps
    << ",\"reps\":" << prm.reps << ",\"points\":" << out.json << "\n]}\n";
  std::printf("\nresults: %s\n", out_path.c_str());
  return 0;
}
