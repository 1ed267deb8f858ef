// The extern "C" API (mpc3.h): argument checks, dispatch of (n, q) / (P, q) through tables of the
// compiled sizes, and the dense QP solver at a static capacity.
#include <cmath>
#include <cstddef>
#include <limits>
#include <new>

#include "capi_impl.hpp"
#include "mpc3.h"

namespace mpc3 {
namespace capi {

#define MPC3_CONTROLLER_SIZE(N, Q) template <> MpcBase* create_controller<N, Q>();
#define MPC3_DISCRETE_SIZE(P, Q) template <> MpcBase* create_discrete<P, Q>();
#include "mpc3_sizes.inc"
#undef MPC3_CONTROLLER_SIZE
#undef MPC3_DISCRETE_SIZE

struct SizeEntry {
  int a, q;
  MpcBase* (*create)();
};

const SizeEntry kControllerSizes[] = {
#define MPC3_CONTROLLER_SIZE(N, Q) {N, Q, &create_controller<N, Q>},
#define MPC3_DISCRETE_SIZE(P, Q)
#include "mpc3_sizes.inc"
#undef MPC3_CONTROLLER_SIZE
#undef MPC3_DISCRETE_SIZE
};
const SizeEntry kDiscreteSizes[] = {
#define MPC3_CONTROLLER_SIZE(N, Q)
#define MPC3_DISCRETE_SIZE(P, Q) {P, Q, &create_discrete<P, Q>},
#include "mpc3_sizes.inc"
#undef MPC3_CONTROLLER_SIZE
#undef MPC3_DISCRETE_SIZE
};

template <int K>
const SizeEntry* find(const SizeEntry (&table)[K], int a, int q) {
  for (const SizeEntry& e : table)
    if (e.a == a && e.q == q) return &e;
  return nullptr;
}

template <int K>
int list(const SizeEntry (&table)[K], int* a_out, int* q_out, int capacity) {
  for (int i = 0; i < K && i < capacity; ++i) {
    if (a_out) a_out[i] = table[i].a;
    if (q_out) q_out[i] = table[i].q;
  }
  return K;
}

// Chebyshev operators for n = 1..16, built on demand.
constexpr int kMaxOperatorOrder = 16;

template <int N>
void write_operators(double* nodes, double* T, double* T_start, double* beta, double* gamma,
                     double* weights) {
  const ChebyshevOperators<N, double> ops;
  const int m = N + 1;
  for (int k = 0; k < m; ++k) {
    if (nodes) nodes[k] = ops.nodes(k);
    if (T_start) T_start[k] = ops.T_start(k);
    if (weights) weights[k] = ops.fejer_weights(k);
    for (int j = 0; j < m; ++j) {
      if (T) T[k * m + j] = ops.T(k, j);
      if (beta) beta[k * m + j] = ops.beta(k, j);
      if (gamma) gamma[k * m + j] = ops.gamma(k, j);
    }
  }
}

template <int N>
bool operators_upto(int n, double* nodes, double* T, double* T_start, double* beta, double* gamma,
                    double* weights) {
  if (n == N) {
    write_operators<N>(nodes, T, T_start, beta, gamma, weights);
    return true;
  }
  if constexpr (N < kMaxOperatorOrder) {
    return operators_upto<N + 1>(n, nodes, T, T_start, beta, gamma, weights);
  } else {
    return false;
  }
}

// The dense solver's static capacity: enough for the controller QP at n = 12, q = 6
// (79 variables, 2(n+2)q = 168 two-sided rows), inside Eigen's and a stack's comfort.
constexpr int kQpMaxVars = 80;
constexpr int kQpMaxRows = 200;
using CapiQp = DenseQp<kQpMaxVars, kQpMaxRows, double>;

bool finite(const double* p, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

}  // namespace capi
}  // namespace mpc3

using mpc3::capi::MpcBase;

// Every handle starts with a tag of its kind (cleared by destroy), so that a handle of another
// kind -- and usually a destroyed one -- is refused instead of being used (mpc3.h).
enum : unsigned {
  kControllerTag = 0x6d703363u,  // "mp3c"
  kDiscreteTag = 0x6d703364u,    // "mp3d"
  kQpTag = 0x6d703371u,          // "mp3q"
  kDeadTag = 0u,
};

struct mpc3_controller {
  unsigned tag;
  MpcBase* impl;
  int n;
  double* io = nullptr;  // mpc3_controller_io's block, allocated on its first call
};
struct mpc3_discrete {
  unsigned tag;
  MpcBase* impl;
  int p;
};
struct mpc3_qp {
  unsigned tag;
  mpc3::capi::CapiQp solver;
  int vars, rows;
  bool ready;
};

namespace {
// The tag is read through the handle's own type; a foreign handle has a different tag there
// (every handle struct starts with it).
bool live(const mpc3_controller* c) { return c->tag == kControllerTag; }
bool live(const mpc3_discrete* m) { return m->tag == kDiscreteTag; }
bool live(const mpc3_qp* q) { return q->tag == kQpTag; }
}  // namespace

// NULL -> MPC3_NULL_ARGUMENT, a foreign or destroyed handle -> MPC3_INVALID_DATA.
#define MPC3_CHECK_HANDLE(h)                   \
  do {                                         \
    if (!(h)) return MPC3_NULL_ARGUMENT;       \
    if (!live(h)) return MPC3_INVALID_DATA;    \
  } while (0)

namespace {

template <unsigned Tag, typename Handle>
mpc3_status create(const mpc3::capi::SizeEntry* e, int a, const mpc3_options* options,
                   Handle** out) {
  if (!out || !options) return MPC3_NULL_ARGUMENT;
  if (!e) return MPC3_UNSUPPORTED_SIZE;
  MpcBase* impl = e->create();
  if (!impl) return MPC3_NUMERICAL_FAILURE;  // out of memory
  const mpc3_status s = impl->configure(*options);
  if (s != MPC3_OPTIMAL) {
    delete impl;
    return s;
  }
  Handle* h = new (std::nothrow) Handle{Tag, impl, a};
  if (!h) {
    delete impl;
    return MPC3_NUMERICAL_FAILURE;
  }
  *out = h;
  return MPC3_OPTIMAL;
}

mpc3_status step(MpcBase* m, const double* x, const double* v, const double* xt, const double* vt,
                 double* u, int* iterations) {
  if (!x || !v || !xt || !u) return MPC3_NULL_ARGUMENT;
  const int q = m->q();
  for (int a = 0; a < q; ++a) u[a] = 0;
  return m->step(x, v, xt, vt, u, iterations);
}

}  // namespace

extern "C" {

void mpc3_options_default(mpc3_options* o) {
  if (!o) return;
  *o = mpc3_options{};
  o->horizon = 1;
  o->slack_weight = 1e4;
  o->quadrature = MPC3_QUADRATURE_EXACT;
  o->units = MPC3_UNITS_PHYSICAL;
  o->constraint_points = MPC3_POINTS_FLOWN;
  o->warm_start = 1;
  o->max_iterations = 1000;
  o->control_period = 0;
  o->applied_control = MPC3_APPLIED_SAMPLE_MEAN;
  o->fallback = MPC3_FALLBACK_ZERO;
}

void mpc3_options_paper(mpc3_options* o) {
  if (!o) return;
  mpc3_options_default(o);
  o->quadrature = MPC3_QUADRATURE_FEJER;
  o->units = MPC3_UNITS_TAU;
  o->constraint_points = MPC3_POINTS_NODES;
  o->applied_control = MPC3_APPLIED_START;
}

const char* mpc3_status_name(int s) {
  switch (s) {
    case MPC3_NULL_ARGUMENT: return "null argument";
    case MPC3_UNSUPPORTED_SIZE: return "unsupported size";
    default:
      if (s >= 0 && s <= MPC3_INVALID_DATA) return mpc3::status_name(static_cast<mpc3::Status>(s));
      return "unknown status";
  }
}

int mpc3_struct_sizes(int* sizes_out, int capacity) {
  const int sizes[MPC3_NUM_STRUCTS] = {
      int(sizeof(mpc3_options)), int(sizeof(mpc3_polytope)), int(sizeof(mpc3_scale_factor_result)),
      int(sizeof(mpc3_keepout_options)), int(sizeof(mpc3_step_info))};
  for (int i = 0; i < capacity && i < MPC3_NUM_STRUCTS && sizes_out; ++i) sizes_out[i] = sizes[i];
  return MPC3_NUM_STRUCTS;
}

int mpc3_operators_supported(int n) { return n >= 1 && n <= mpc3::capi::kMaxOperatorOrder; }

mpc3_status mpc3_operators(int n, double* nodes, double* T, double* T_start, double* beta,
                           double* gamma, double* weights) {
  if (!mpc3_operators_supported(n)) return MPC3_UNSUPPORTED_SIZE;
  mpc3::capi::operators_upto<1>(n, nodes, T, T_start, beta, gamma, weights);
  return MPC3_OPTIMAL;
}

/* ---- controller ---- */

int mpc3_controller_supported(int n, int q) {
  return mpc3::capi::find(mpc3::capi::kControllerSizes, n, q) != nullptr;
}
int mpc3_controller_sizes(int* n_out, int* q_out, int capacity) {
  return mpc3::capi::list(mpc3::capi::kControllerSizes, n_out, q_out, capacity);
}
mpc3_status mpc3_controller_create(int n, int q, const mpc3_options* options,
                                   mpc3_controller** out) {
  return create<kControllerTag>(mpc3::capi::find(mpc3::capi::kControllerSizes, n, q), n, options,
                                out);
}
void mpc3_controller_destroy(mpc3_controller* c) {
  if (!c || !live(c)) return;
  c->tag = kDeadTag;
  delete c->impl;
  delete[] c->io;
  delete c;
}
mpc3_status mpc3_controller_configure(mpc3_controller* c, const mpc3_options* o) {
  MPC3_CHECK_HANDLE(c);
  if (!o) return MPC3_NULL_ARGUMENT;
  return c->impl->configure(*o);
}
mpc3_status mpc3_controller_set_limits(mpc3_controller* c, const double* u_min, const double* u_max,
                                       const double* v_min, const double* v_max) {
  MPC3_CHECK_HANDLE(c);
  if (!u_min || !u_max || !v_min || !v_max) return MPC3_NULL_ARGUMENT;
  return c->impl->set_limits(u_min, u_max, v_min, v_max);
}
void mpc3_controller_reset(mpc3_controller* c) {
  if (c && live(c)) c->impl->reset();
}
mpc3_status mpc3_controller_step(mpc3_controller* c, const double* x, const double* v,
                                 const double* xt, const double* vt, double* u, int* iterations) {
  MPC3_CHECK_HANDLE(c);
  return step(c->impl, x, v, xt, vt, u, iterations);
}
double* mpc3_controller_io(mpc3_controller* c) {
  if (!c || !live(c)) return nullptr;
  if (!c->io) {
    const int q = c->impl->q(), size = 5 * q + q * (c->n + 1) + 2;
    c->io = new (std::nothrow) double[std::size_t(size)]();
  }
  return c->io;
}
mpc3_status mpc3_controller_step_io(mpc3_controller* c) {
  MPC3_CHECK_HANDLE(c);
  if (!c->io) return MPC3_NULL_ARGUMENT;
  const int q = c->impl->q(), coefficients = q * (c->n + 1);
  const double* const x = c->io;  // the block's layout, mpc3.h
  const double* const v = x + q;
  const double* const xt = v + q;
  const double* const vt = xt + q;
  double* const u = c->io + 4 * std::ptrdiff_t(q);
  double* const alpha = u + q;
  double* const slack = alpha + coefficients;  // then the iterations
  int iterations = 0;
  mpc3_status s = step(c->impl, x, v, xt, vt, u, &iterations);
  slack[1] = iterations;
  if (s == MPC3_OPTIMAL) s = c->impl->plan(alpha, slack);
  if (s != MPC3_OPTIMAL)
    for (int i = 0; i <= coefficients; ++i) alpha[i] = std::numeric_limits<double>::quiet_NaN();
  return s;
}
mpc3_status mpc3_controller_plan(const mpc3_controller* c, double* alpha, double* slack) {
  MPC3_CHECK_HANDLE(c);
  if (!alpha) return MPC3_NULL_ARGUMENT;
  return c->impl->plan(alpha, slack);
}
mpc3_status mpc3_controller_evaluate(const mpc3_controller* c, double t, double* x, double* v,
                                     double* u) {
  MPC3_CHECK_HANDLE(c);
  return c->impl->evaluate(t, x, v, u);
}
mpc3_status mpc3_controller_plan_cost(const mpc3_controller* c, double* cost) {
  MPC3_CHECK_HANDLE(c);
  if (!cost) return MPC3_NULL_ARGUMENT;
  return c->impl->plan_cost(cost);
}
int mpc3_controller_num_variables(const mpc3_controller* c) {
  return c && live(c) ? c->impl->variables() : 0;
}
int mpc3_controller_num_rows(const mpc3_controller* c) { return c && live(c) ? c->impl->rows() : 0; }
mpc3_status mpc3_controller_qp(const mpc3_controller* c, const double* x, const double* v,
                               const double* xt, const double* vt, double* H, double* f, double* A,
                               double* lo, double* hi, double* constant) {
  MPC3_CHECK_HANDLE(c);
  if (!x || !v || !xt) return MPC3_NULL_ARGUMENT;
  const int q = c->impl->q();
  if (!mpc3::capi::finite(x, q) || !mpc3::capi::finite(v, q) || !mpc3::capi::finite(xt, q) ||
      (vt && !mpc3::capi::finite(vt, q)))
    return MPC3_INVALID_DATA;
  c->impl->qp(x, v, xt, vt, H, f, A, lo, hi, constant);
  return MPC3_OPTIMAL;
}

/* ---- keep-out ---- */

void mpc3_keepout_options_default(mpc3_keepout_options* o) {
  if (!o) return;
  const mpc3::KeepOutOptions<double> k;
  *o = mpc3_keepout_options{k.enabled ? 1 : 0, k.threshold, k.activation_radius, k.softness,
                            k.passes, k.from_previous_plan ? 1 : 0, k.lp_iterations};
}
int mpc3_controller_keepout_capacity(const mpc3_controller* c) {
  return c && live(c) ? c->impl->keepout_capacity() : 0;
}
mpc3_status mpc3_controller_set_keepout(mpc3_controller* c, const mpc3_keepout_options* o,
                                        const mpc3_polytope* chaser,
                                        const mpc3_polytope* obstacles, int num_obstacles) {
  MPC3_CHECK_HANDLE(c);
  if (!o || !chaser || (num_obstacles > 0 && !obstacles)) return MPC3_NULL_ARGUMENT;
  if (num_obstacles < 0 || num_obstacles > MPC3_MAX_OBSTACLES) return MPC3_INVALID_DATA;
  mpc3::capi::Poly ch, obs[MPC3_MAX_OBSTACLES];
  if (!mpc3::capi::polytope_from_struct(*chaser, ch)) return MPC3_INVALID_DATA;
  for (int i = 0; i < num_obstacles; ++i)
    if (!mpc3::capi::polytope_from_struct(obstacles[i], obs[i])) return MPC3_INVALID_DATA;
  return c->impl->set_keepout(*o, ch, obs, num_obstacles);
}
mpc3_status mpc3_controller_step_keepout(mpc3_controller* c, const double* x, const double* v,
                                         const double* xt, const double* vt,
                                         const double* attitude, const double* poses,
                                         const double* paths, double* u, mpc3_step_info* info) {
  MPC3_CHECK_HANDLE(c);
  if (!x || !v || !xt || !u) return MPC3_NULL_ARGUMENT;
  if (!poses && c->impl->keepout_obstacles() > 0) return MPC3_NULL_ARGUMENT;
  const int q = c->impl->q();
  for (int a = 0; a < q; ++a) u[a] = 0;
  return c->impl->step_keepout(x, v, xt, vt, attitude, poses, paths, u, info);
}
mpc3_status mpc3_controller_keepout_row(const mpc3_controller* c, int i, int* obstacle, int* node,
                                        double* s, double* gradient) {
  MPC3_CHECK_HANDLE(c);
  return c->impl->keepout_row(i, obstacle, node, s, gradient);
}
mpc3_status mpc3_controller_step_info(const mpc3_controller* c, mpc3_step_info* info) {
  MPC3_CHECK_HANDLE(c);
  if (!info) return MPC3_NULL_ARGUMENT;
  c->impl->step_info(info);
  return MPC3_OPTIMAL;
}

/* ---- discrete baseline ---- */

int mpc3_discrete_supported(int p, int q) {
  return mpc3::capi::find(mpc3::capi::kDiscreteSizes, p, q) != nullptr;
}
int mpc3_discrete_sizes(int* p_out, int* q_out, int capacity) {
  return mpc3::capi::list(mpc3::capi::kDiscreteSizes, p_out, q_out, capacity);
}
mpc3_status mpc3_discrete_create(int p, int q, const mpc3_options* options, mpc3_discrete** out) {
  return create<kDiscreteTag>(mpc3::capi::find(mpc3::capi::kDiscreteSizes, p, q), p, options, out);
}
void mpc3_discrete_destroy(mpc3_discrete* m) {
  if (!m || !live(m)) return;
  m->tag = kDeadTag;
  delete m->impl;
  delete m;
}
mpc3_status mpc3_discrete_configure(mpc3_discrete* m, const mpc3_options* o) {
  MPC3_CHECK_HANDLE(m);
  if (!o) return MPC3_NULL_ARGUMENT;
  return m->impl->configure(*o);
}
void mpc3_discrete_reset(mpc3_discrete* m) {
  if (m && live(m)) m->impl->reset();
}
mpc3_status mpc3_discrete_step(mpc3_discrete* m, const double* x, const double* v, const double* xt,
                               const double* vt, double* u, int* iterations) {
  MPC3_CHECK_HANDLE(m);
  return step(m->impl, x, v, xt, vt, u, iterations);
}
mpc3_status mpc3_discrete_plan(const mpc3_discrete* m, double* controls, double* slack) {
  MPC3_CHECK_HANDLE(m);
  if (!controls) return MPC3_NULL_ARGUMENT;
  return m->impl->plan(controls, slack);
}

/* ---- dense QP ---- */

int mpc3_qp_max_variables(void) { return mpc3::capi::kQpMaxVars; }
int mpc3_qp_max_rows(void) { return mpc3::capi::kQpMaxRows; }

mpc3_status mpc3_qp_create(int vars, int rows, mpc3_qp** out) {
  if (!out) return MPC3_NULL_ARGUMENT;
  if (vars < 1 || vars > mpc3::capi::kQpMaxVars || rows < 0 || rows > mpc3::capi::kQpMaxRows)
    return MPC3_UNSUPPORTED_SIZE;
  mpc3_qp* qp = new (std::nothrow) mpc3_qp();
  if (!qp) return MPC3_NUMERICAL_FAILURE;
  qp->tag = kQpTag;
  qp->vars = vars;
  qp->rows = rows;
  qp->ready = false;
  *out = qp;
  return MPC3_OPTIMAL;
}
void mpc3_qp_destroy(mpc3_qp* qp) {
  if (!qp || !live(qp)) return;
  qp->tag = kDeadTag;
  delete qp;
}
mpc3_status mpc3_qp_setup(mpc3_qp* qp, const double* H, const double* A) {
  MPC3_CHECK_HANDLE(qp);
  if (!H || (qp->rows > 0 && !A)) return MPC3_NULL_ARGUMENT;
  const mpc3_status s = mpc3::capi::to_c(qp->solver.setup(qp->vars, qp->rows, H, A));
  if (s == MPC3_OPTIMAL) qp->ready = true;
  return s;
}
mpc3_status mpc3_qp_set_max_iterations(mpc3_qp* qp, int n) {
  MPC3_CHECK_HANDLE(qp);
  if (n <= 0) return MPC3_INVALID_DATA;
  qp->solver.set_max_iterations(n);
  return MPC3_OPTIMAL;
}
int mpc3_qp_max_iterations(const mpc3_qp* qp) {
  return qp && live(qp) ? qp->solver.max_iterations() : 0;
}
void mpc3_qp_reset(mpc3_qp* qp) {
  if (qp && live(qp)) qp->solver.reset();
}
mpc3_status mpc3_qp_solve(mpc3_qp* qp, const double* f, const double* lo, const double* hi,
                          double* x, double* lambda, int* iterations) {
  MPC3_CHECK_HANDLE(qp);
  if (!f || !x || (qp->rows > 0 && (!lo || !hi))) return MPC3_NULL_ARGUMENT;
  if (!qp->ready) return MPC3_INVALID_DATA;
  const mpc3_status s = mpc3::capi::to_c(qp->solver.solve(f, lo, hi, x, lambda));
  if (iterations) *iterations = qp->solver.iterations();
  return s;
}

}  // extern "C"
