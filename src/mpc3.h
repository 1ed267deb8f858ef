/*
 * mpc3.h - the C API of mpc3 (Model Predictive Control via Chebyshev Collocation).
 *
 * Opaque handles, status codes, plain C types only. Every size (n = Chebyshev order, q = number of
 * axes, P = samples of the discrete baseline) is checked against the sizes compiled into the library;
 * `mpc3_*_supported` tells which are. Arrays are row-major; per-axis arrays have q entries; a plan
 * matrix is axis-major: entry (axis a, coefficient j) is at a*(n+1) + j.
 *
 * Every function that can fail returns an mpc3_status. A call that returns MPC3_INVALID_DATA,
 * MPC3_NULL_ARGUMENT or MPC3_UNSUPPORTED_SIZE has changed nothing. A solver failure (infeasible,
 * iteration limit, stalled, numerical) forgets the warm start, so the next call starts cold.
 * MPC3_OPTIMAL is reported only for a solution checked against every constraint in the problem's
 * own units (1e-9 of the larger finite bound of each row, plus the rounding of the row's value):
 * a result that cannot be checked is MPC3_NUMERICAL_FAILURE, never a wrong optimum.
 *
 * Handles carry a tag of their kind: a handle of another kind (a cast) is refused with
 * MPC3_INVALID_DATA (0 from the int getters, nothing from the void functions). Destroy clears
 * the tag, so a destroyed handle is usually refused the same way -- but using one is undefined
 * behaviour in C (its memory may have been reused); the Python wrapper refuses it for certain.
 * docs/robustness.md lists every bad input and what it gives.
 *
 * Memory: the create functions allocate the handle once (malloc); configure, step and solve never
 * allocate.
 *
 * The declarations between the CDEF markers are plain C so that cffi can parse them as they are.
 */
#ifndef MPC3_H
#define MPC3_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define MPC3_API __declspec(dllexport)
#else
#define MPC3_API __attribute__((visibility("default")))
#endif

/* MPC3_CDEF_BEGIN */
typedef enum mpc3_status {
  MPC3_OPTIMAL = 0,           /* solved; the result satisfies the residual check */
  MPC3_INFEASIBLE = 1,        /* the hard constraints cannot all hold (dual ray found) */
  MPC3_ITERATION_LIMIT = 2,   /* max_iterations active-set changes without an optimum */
  MPC3_STALLED = 3,           /* cycle guard: no dual progress over many degenerate steps */
  MPC3_NUMERICAL_FAILURE = 4, /* residual check failed even after refactorising */
  MPC3_INVALID_DATA = 5,      /* an argument is out of range or not finite: nothing changed */
  MPC3_NULL_ARGUMENT = 6,     /* a required pointer is NULL: nothing changed */
  MPC3_UNSUPPORTED_SIZE = 7   /* this (n, q) or (P, q) is not compiled into the library */
} mpc3_status;

enum {
  MPC3_QUADRATURE_EXACT = 0, /* the quadratic cost integrated exactly (default) */
  MPC3_QUADRATURE_FEJER = 1, /* the paper's node quadrature (Fejer's first rule) */
  MPC3_UNITS_PHYSICAL = 0,   /* weights and softness in physical units (default) */
  MPC3_UNITS_TAU = 1,        /* the paper's tau-domain weights and softness */
  MPC3_POINTS_NODES_AND_START = 0, /* limits also on the applied control and the velocity at
                                      t0 + control_period */
  MPC3_POINTS_NODES = 1,           /* the paper's node-only constraint points */
  MPC3_POINTS_FLOWN = 2,           /* as NODES_AND_START, but with the sample mean no velocity
                                      limit at the nodes within (t0, t0 + control_period), where
                                      a hold flies a linear velocity, not the plan's (default) */
  MPC3_APPLIED_START = 0,          /* the control returned is u(t0), the paper's */
  MPC3_APPLIED_SAMPLE_MEAN = 1,    /* the plan's mean over [t0, t0 + control_period] (default;
                                      u(t0) when control_period = 0) */
  MPC3_FALLBACK_ZERO = 0,          /* on a solver failure the control is zero (default) */
  MPC3_FALLBACK_PREVIOUS_PLAN = 1, /* on a solver failure the last successful plan continued: k
                                      failed steps after it, its control (as applied_control)
                                      over [k Ts, (k+1) Ts], clamped to [u_min, u_max]; zero
                                      once (k+1) Ts > horizon. Needs control_period Ts > 0;
                                      controller only */
  MPC3_CONTROL_PLAN = 0,           /* mpc3_step_info.control_source: this step's plan */
  MPC3_CONTROL_PREVIOUS_PLAN = 1,  /* the fallback from the previous plan */
  MPC3_CONTROL_ZERO = 2            /* zero (a failure with MPC3_FALLBACK_ZERO, a plan used up,
                                      or invalid data) */
};

/* Options shared by the Chebyshev controller and the discrete baseline. A NULL array takes its
 * default for every axis. Limits may be +-INFINITY (no limit); softness 0 makes a limit hard. */
typedef struct mpc3_options {
  double horizon;                 /* prediction horizon dt [s], > 0 (discrete: P samples of dt/P) */
  const double *control_weight;   /* Wu >= 0, default 1 */
  const double *position_weight;  /* Wx >= 0, default 1 */
  const double *velocity_weight;  /* Wv >= 0, default 0 */
  const double *u_min, *u_max;    /* control limits, default -inf / +inf */
  const double *v_min, *v_max;    /* velocity limits, default -inf / +inf */
  const double *u_softness;       /* >= 0, default 0 (hard) */
  const double *v_softness;       /* >= 0, default 0 (hard) */
  double slack_weight;            /* rho > 0, weight of the shared slack, default 1e4 */
  int quadrature;                 /* MPC3_QUADRATURE_*, controller only */
  int units;                      /* MPC3_UNITS_*, controller only */
  int constraint_points;          /* MPC3_POINTS_*, controller only */
  int warm_start;                 /* nonzero (default): start from the previous working set
                                     (controller: a step whose target jumped starts from the
                                     last jump's, mirrored per axis) */
  int max_iterations;             /* > 0, active-set changes per solve, default 1000 */
  double control_period;          /* Ts [s] the control is held for, 0 <= Ts <= horizon; default 0
                                     (unknown: u(t0) is applied), controller only */
  int applied_control;            /* MPC3_APPLIED_*, controller only */
  int fallback;                   /* MPC3_FALLBACK_*, controller only (added after 0.1.0: the
                                     struct grew by one int at its end) */
  double slack_linear_weight;     /* mu >= 0: the exact penalty mu s beside slack_weight's, with
                                     a row s >= 0 (num_rows + 1); a soft limit then holds where
                                     it can be met at a marginal cost below mu. Default 0 (added
                                     after 0.1.0, at the end) */
} mpc3_options;

/* Fills the defaults above; horizon = 1. Option arrays are copied by create/configure: they need
 * not outlive the call. */
MPC3_API void mpc3_options_default(mpc3_options *options);
/* The paper's literal formulation: Fejer quadrature, tau units, node-only points, u(t0). */
MPC3_API void mpc3_options_paper(mpc3_options *options);

/* A short English name of a status, never NULL. */
MPC3_API const char *mpc3_status_name(int status);

/* sizeof of the public structs as this library was compiled, in this order: mpc3_options,
 * mpc3_polytope, mpc3_scale_factor_result, mpc3_keepout_options, mpc3_step_info. Writes the
 * first min(capacity, MPC3_NUM_STRUCTS) (sizes_out may be NULL when capacity is 0) and returns
 * MPC3_NUM_STRUCTS. A caller built against another mpc3.h (the structs have grown) finds the
 * difference here instead of in corrupted memory; the Python package checks it at load. */
#define MPC3_NUM_STRUCTS 5
MPC3_API int mpc3_struct_sizes(int *sizes_out, int capacity);

/* ---- Chebyshev / ICC operators (n = 1..16) --------------------------------------------------
 * nodes: n+1 (descending); T, beta, gamma: (n+1)x(n+1), row k = the operator at node k; T_start:
 * n+1, T at tau = -1 (beta and gamma vanish there: they are integrals from -1); weights: n+1
 * (Fejer's first rule). Any output may be NULL. */
MPC3_API int mpc3_operators_supported(int n);
MPC3_API mpc3_status mpc3_operators(int n, double *nodes, double *T, double *T_start,
                                    double *beta, double *gamma, double *weights);

/* ---- the MPC^3 controller --------------------------------------------------------------- */
typedef struct mpc3_controller mpc3_controller;

MPC3_API int mpc3_controller_supported(int n, int q);
/* Writes the compiled (n, q) pairs, up to capacity of them; returns how many there are. */
MPC3_API int mpc3_controller_sizes(int *n_out, int *q_out, int capacity);
/* options must not be NULL (fill it with mpc3_options_default first). */
MPC3_API mpc3_status mpc3_controller_create(int n, int q, const mpc3_options *options,
                                            mpc3_controller **out);
MPC3_API void mpc3_controller_destroy(mpc3_controller *controller);
/* Rebuilds the constants for new options (never on the hot path). On failure nothing changes. */
MPC3_API mpc3_status mpc3_controller_configure(mpc3_controller *controller,
                                               const mpc3_options *options);
/* New control and velocity limits (q each, none NULL; +-inf for none), everything else as
 * configured: only the rows' bounds change (no factorisation, the warm start kept), cheap enough
 * for a limit that follows the mode or the distance every step. Hard stays hard and soft stays
 * soft. MPC3_INVALID_DATA (nothing changed) for NaN, min > max, min = +inf or max = -inf. */
MPC3_API mpc3_status mpc3_controller_set_limits(mpc3_controller *controller, const double *u_min,
                                                const double *u_max, const double *v_min,
                                                const double *v_max);
/* Forgets the warm start. */
MPC3_API void mpc3_controller_reset(mpc3_controller *controller);
/* One control step: state and target per axis (q each; target_velocity may be NULL for zero).
 * control_out (q) receives the control to hold until the next step in physical units: u(t0), or
 * the plan's mean over the control period (mpc3_options.applied_control); on a solver failure
 * the fallback (mpc3_options.fallback; mpc3_controller_step_info tells which); zero for invalid
 * data. iterations_out may be NULL. */
MPC3_API mpc3_status mpc3_controller_step(mpc3_controller *controller, const double *position,
                                          const double *velocity, const double *target_position,
                                          const double *target_velocity, double *control_out,
                                          int *iterations_out);
/* The last successful plan: alpha (q*(n+1), axis-major, tau-domain x'' coefficients) and slack.
 * Before the first successful step, this, evaluate and plan_cost return MPC3_INVALID_DATA. */
MPC3_API mpc3_status mpc3_controller_plan(const mpc3_controller *controller, double *alpha_out,
                                          double *slack_out);
/* The same step with its arguments in a block of doubles the controller owns, so that a call
 * passes one pointer (for language bindings: through cffi or ctypes each argument of a call costs
 * about as much as a warm step). mpc3_controller_io returns the block, allocating it on the first
 * call (NULL if out of memory or for a bad handle); it lives as long as the controller and holds
 * 5q + q(n+1) + 2 doubles, in this order:
 *   in:  position, velocity, target_position, target_velocity (q each; zero at first)
 *   out: control (q), alpha (q*(n+1)), slack, iterations (a whole number)
 * mpc3_controller_step_io steps from the inputs and writes the outputs as mpc3_controller_step
 * and mpc3_controller_plan do (alpha and slack NaN when the step fails); MPC3_NULL_ARGUMENT if
 * there is no block yet. */
MPC3_API double *mpc3_controller_io(mpc3_controller *controller);
MPC3_API mpc3_status mpc3_controller_step_io(mpc3_controller *controller);
/* The last plan at time t in [0, horizon] after the step: q entries each, any may be NULL. */
MPC3_API mpc3_status mpc3_controller_evaluate(const mpc3_controller *controller, double t,
                                              double *position_out, double *velocity_out,
                                              double *control_out);
/* The cost integral of the last plan (without the slack penalty), in the configured units. */
MPC3_API mpc3_status mpc3_controller_plan_cost(const mpc3_controller *controller, double *cost_out);
/* Sizes of the assembled QP: variables q(n+1)+1, two-sided rows (q(2n+4), plus the slack row
 * s >= 0 with slack_linear_weight > 0, last). */
MPC3_API int mpc3_controller_num_variables(const mpc3_controller *controller);
MPC3_API int mpc3_controller_num_rows(const mpc3_controller *controller);
/* The QP the next step would solve for this state and target, in variable order
 * [alpha axis 1, ..., alpha axis q, slack]: 0.5 x'Hx + f'x + constant, lo <= A x <= hi.
 * H: nv*nv, f: nv, A: rows*nv, lo/hi: rows, constant: 1; any output may be NULL. */
MPC3_API mpc3_status mpc3_controller_qp(const mpc3_controller *controller, const double *position,
                                        const double *velocity, const double *target_position,
                                        const double *target_velocity, double *H, double *f,
                                        double *A, double *lo, double *hi, double *constant);

/* ---- the discrete-time baseline (condensed ZOH double integrator, P samples) ------------ */
typedef struct mpc3_discrete mpc3_discrete;

MPC3_API int mpc3_discrete_supported(int p, int q);
MPC3_API int mpc3_discrete_sizes(int *p_out, int *q_out, int capacity);
MPC3_API mpc3_status mpc3_discrete_create(int p, int q, const mpc3_options *options,
                                          mpc3_discrete **out);
MPC3_API void mpc3_discrete_destroy(mpc3_discrete *mpc);
MPC3_API mpc3_status mpc3_discrete_configure(mpc3_discrete *mpc, const mpc3_options *options);
MPC3_API void mpc3_discrete_reset(mpc3_discrete *mpc);
MPC3_API mpc3_status mpc3_discrete_step(mpc3_discrete *mpc, const double *position,
                                        const double *velocity, const double *target_position,
                                        const double *target_velocity, double *control_out,
                                        int *iterations_out);
/* The last successful plan: controls (q*P, axis-major) and slack; MPC3_INVALID_DATA before the
 * first successful step. */
MPC3_API mpc3_status mpc3_discrete_plan(const mpc3_discrete *mpc, double *controls_out,
                                        double *slack_out);

/* ---- the dense active-set QP solver, runtime sizes up to a static capacity --------------
 * min 0.5 x'Hx + f'x  s.t.  lo <= A x <= hi   (lo = hi: equality row; +-INFINITY: no bound).
 * H symmetric positive definite. Multipliers: lambda_i > 0 at an upper bound, < 0 at a lower
 * bound, and H x + f + A' lambda = 0 at the optimum. */
typedef struct mpc3_qp mpc3_qp;

MPC3_API int mpc3_qp_max_variables(void);
MPC3_API int mpc3_qp_max_rows(void);
MPC3_API mpc3_status mpc3_qp_create(int num_variables, int num_rows, mpc3_qp **out);
MPC3_API void mpc3_qp_destroy(mpc3_qp *qp);
/* Factorises H and stores A (row-major). Forgets the warm start. MPC3_INVALID_DATA if H is not
 * symmetric (to 1e3 eps max|H|) positive definite or an entry is not finite; the previous
 * problem is then kept. The lower triangle of H is the one used. */
MPC3_API mpc3_status mpc3_qp_setup(mpc3_qp *qp, const double *H, const double *A);
/* Default 1000; > 0. */
MPC3_API mpc3_status mpc3_qp_set_max_iterations(mpc3_qp *qp, int max_iterations);
MPC3_API int mpc3_qp_max_iterations(const mpc3_qp *qp);
MPC3_API void mpc3_qp_reset(mpc3_qp *qp);
/* Solves for f, lo, hi; x_out: num_variables; lambda_out (num_rows) and iterations_out may be NULL.
 * x_out and lambda_out are written only on MPC3_OPTIMAL. Warm-started from the previous working
 * set unless reset. MPC3_INVALID_DATA before a successful
 * setup, for a non-finite f, or for bounds with NaN, lo > hi, lo = +inf or hi = -inf. */
MPC3_API mpc3_status mpc3_qp_solve(mpc3_qp *qp, const double *f, const double *lo, const double *hi,
                                   double *x_out, double *lambda_out, int *iterations_out);
/* ---- keep-out: the minimum common scaling factor of two convex polytopes ----------------
 * A body is the convex polytope {y : A y <= b} in its own frame (A: faces x 3 row-major, b:
 * faces), with b > 0 (the body origin, the scaling centre, strictly inside), bounded, and
 * MPC3_MIN_FACES..MPC3_MAX_FACES faces. Its pose puts body point y at r + R y in the world.
 * Rows are normalised to unit normals (b then is the distance of a face from the origin); the
 * multipliers z refer to the normalised rows, in the given order.
 *
 * The scale factor is the LP in x = [p; s]
 *     min s  s.t.  A_i R_i'(p - r_i) <= s b_i,  i = chaser c, target t:
 * s > 1 separated, s < 1 overlapping, s = 1 touching. With the dual z >= 0 (sum z_j b_j = 1):
 *     ds/dr_c = -R_c A_c' z_c = -ds/dr_t                      (world frame)
 *     ds/dphi_c = (A_c' z_c) x R_c'(p* - r_c), R_c <- R_c Exp(phi)   (body frame; same for t).
 * Degenerate cases (see include/mpc3/scale_factor.hpp): coincident origins give s = 0 and zero
 * gradients (MPC3_SCALE_COINCIDENT); a non-unique dual (the centre line through an edge or vertex
 * of the Minkowski difference) gives the average of the optimal basic duals, i.e. the average of
 * the adjacent facets' gradients (MPC3_SCALE_DUAL_SET); a non-unique contact point (parallel
 * faces) gives the centre of the contact set as p*, so ds/dphi is the symmetric derivative for
 * a centrally symmetric contact set (MPC3_SCALE_CONTACT_SET). */
enum {
  MPC3_MIN_FACES = 4,            /* a bounded polytope in R^3 has at least 4 faces */
  MPC3_MAX_FACES = 32,           /* faces per body compiled into the library */
  MPC3_SCALE_COINCIDENT = 1,     /* flag: r_c = r_t, s = 0, zero gradients and z */
  MPC3_SCALE_DUAL_SET = 2,       /* flag: z averaged over the optimal basic duals */
  MPC3_SCALE_CONTACT_SET = 4,    /* flag: p* is the centre of a non-unique contact set */
  MPC3_SCALE_MAX_ITERATIONS = 100 /* active-set changes allowed per LP */
};

/* A validated polytope: num_faces unit normals (normals[3j..3j+2]) and offsets; rows beyond
 * num_faces are zero. */
typedef struct mpc3_polytope {
  int num_faces;
  double normals[MPC3_MAX_FACES * 3];
  double offsets[MPC3_MAX_FACES];
} mpc3_polytope;

/* Checks and normalises faces half-spaces A y <= b into out. MPC3_INVALID_DATA (out unchanged)
 * for a face count out of range, a non-finite entry, a zero normal, b_j <= 0, or an unbounded
 * polytope (the normals do not positively span R^3, to a tolerance of 1e-9). */
MPC3_API mpc3_status mpc3_polytope_from_halfspaces(const double *A, const double *b, int faces,
                                                    mpc3_polytope *out);
/* The box |y_i| <= h_i (h_i > 0, finite), faces in the order +x, -x, +y, -y, +z, -z. */
MPC3_API mpc3_status mpc3_polytope_box(const double *half_extents, mpc3_polytope *out);

typedef struct mpc3_scale_factor_result {
  int status;                  /* an mpc3_status: MPC3_OPTIMAL, ITERATION_LIMIT, NUMERICAL_FAILURE */
  double s;                    /* s*, NaN unless optimal */
  double p[3];                 /* witness p*, world frame (NaN unless optimal) */
  double dr_c[3], dr_t[3];     /* ds/dr_c = -ds/dr_t, world frame */
  double dphi_c[3], dphi_t[3]; /* ds/dphi for R <- R Exp(phi), each body's frame */
  double z_c[MPC3_MAX_FACES];  /* chaser multipliers (first faces_c used, the rest 0) */
  double z_t[MPC3_MAX_FACES];  /* target multipliers */
  int iterations;              /* active-set changes, all LPs together */
  unsigned flags;              /* MPC3_SCALE_* flags */
} mpc3_scale_factor_result;

/* s* and its gradients. pose_i: 7 doubles, position (3) then a unit Hamilton quaternion
 * w, x, y, z (body to world; | |q| - 1 | <= 1e-6, then normalised). Returns MPC3_INVALID_DATA
 * (out unchanged) for an invalid polytope (as mpc3_polytope_from_halfspaces), a non-finite pose
 * or a non-unit quaternion; MPC3_NULL_ARGUMENT for a NULL pointer; otherwise the solver's status,
 * also in out->status (MPC3_ITERATION_LIMIT or MPC3_NUMERICAL_FAILURE leave s and p NaN and the
 * gradients zero). */
MPC3_API mpc3_status mpc3_scale_factor(const double *A_c, const double *b_c, int faces_c,
                                       const double *pose_c, const double *A_t,
                                       const double *b_t, int faces_t, const double *pose_t,
                                       mpc3_scale_factor_result *out);
/* The same with position (3) and a rotation matrix (9, row-major, body to world; orthonormal
 * to 1e-6 with determinant > 0) per body. */
MPC3_API mpc3_status mpc3_scale_factor_rotation(const double *A_c, const double *b_c, int faces_c,
                                                const double *position_c,
                                                const double *rotation_c, const double *A_t,
                                                const double *b_t, int faces_t,
                                                const double *position_t,
                                                const double *rotation_t,
                                                mpc3_scale_factor_result *out);
/* The same for validated polytopes (from mpc3_polytope_*), poses as in mpc3_scale_factor. */
MPC3_API mpc3_status mpc3_scale_factor_polytopes(const mpc3_polytope *chaser,
                                                 const double *pose_c,
                                                 const mpc3_polytope *target,
                                                 const double *pose_t,
                                                 mpc3_scale_factor_result *out);

/* ---- keep-out constraints in the controller (include/mpc3/keepout.hpp) --------------------
 * For q >= 3 (axes 0..2 are the position). Each step with keep-out: solve without keep-out rows,
 * evaluate s at the plan's n+1 nodes against each obstacle within activation_radius of the
 * current position, add  g . (r(tau_k) - r_o) >= threshold - softness * slack  (g = ds/dr_c)
 * where s < threshold, re-solve; `passes` rounds. The rows are exact at their linearisation
 * point and conservative elsewhere (s is convex and 1-homogeneous in the relative position for
 * fixed attitudes). Capacity: mpc3_controller_keepout_capacity rows; when more nodes want one,
 * those with the smallest s get it and the rest are counted in keepout_dropped. A goal straight
 * behind an obstacle's face stops the chaser in front of it (safe, short of the goal). */
enum {
  MPC3_MAX_OBSTACLES = 4 /* obstacles per controller compiled into the library */
};

typedef struct mpc3_keepout_options {
  int enabled;              /* 0 (default): steps ignore the obstacles */
  double threshold;         /* s_thr > 0, default 1.5 */
  double activation_radius; /* >= 0 [m], distance of the chaser from an obstacle, default +inf */
  double softness;          /* >= 0, default 0.1; 0: hard (the QP can become infeasible) */
  int passes;               /* >= 1 evaluate-and-re-solve rounds per step, default 2 */
  int from_previous_plan;   /* nonzero (default): linearise at the previous plan's node when s
                               is larger there (slides around corners) */
  int lp_iterations;        /* >= 1, iteration cap of each scale-factor LP, default 100 */
} mpc3_keepout_options;

typedef struct mpc3_step_info {
  int iterations;      /* active-set changes, all solves of the step */
  int keepout_rows;    /* keep-out rows in the final solve */
  int keepout_dropped; /* nodes that wanted a row but found the capacity full */
  int control_source;  /* MPC3_CONTROL_*: where control_out came from (added after 0.1.0) */
  int plan_age;        /* failed steps since the last successful plan, 0 after a success */
} mpc3_step_info;

MPC3_API void mpc3_keepout_options_default(mpc3_keepout_options *options);
/* Keep-out rows the controller can hold (2(n+1) for q >= 3, 0 otherwise). */
MPC3_API int mpc3_controller_keepout_capacity(const mpc3_controller *controller);
/* Sets the options and copies (and checks) the chaser's polytope and num_obstacles obstacle
 * polytopes (0..MPC3_MAX_OBSTACLES; obstacles may be NULL when 0). MPC3_INVALID_DATA (nothing
 * changed) for invalid options or polytopes; MPC3_UNSUPPORTED_SIZE for enabled options and
 * q < 3; MPC3_NULL_ARGUMENT for a NULL controller, options or chaser. */
MPC3_API mpc3_status mpc3_controller_set_keepout(mpc3_controller *controller,
                                                 const mpc3_keepout_options *options,
                                                 const mpc3_polytope *chaser,
                                                 const mpc3_polytope *obstacles,
                                                 int num_obstacles);
/* mpc3_controller_step with keep-out: chaser_attitude is the chaser's unit quaternion w, x, y, z
 * held over the horizon (NULL: identity); obstacle_poses has 7 doubles per obstacle set
 * (position now, unit quaternion; may be NULL when there are none). obstacle_paths (NULL: every
 * obstacle stays at its pose) holds moving obstacles' predicted positions at the plan's n+1
 * nodes, 3 (n+1) doubles per obstacle (node k at t0 + horizon/2 (tau_k + 1), the nodes of
 * mpc3_operators; a static obstacle repeats its position); each node's row is then linearised
 * against the obstacle where it will be, and an obstacle is considered while the chaser is within
 * activation_radius of its pose or of a path point. With disabled options it is
 * mpc3_controller_step. info_out may be NULL. */
MPC3_API mpc3_status mpc3_controller_step_keepout(mpc3_controller *controller,
                                                  const double *position, const double *velocity,
                                                  const double *target_position,
                                                  const double *target_velocity,
                                                  const double *chaser_attitude,
                                                  const double *obstacle_poses,
                                                  const double *obstacle_paths,
                                                  double *control_out, mpc3_step_info *info_out);
/* The info of the controller's last step (either kind; zeros before the first step). */
MPC3_API mpc3_status mpc3_controller_step_info(const mpc3_controller *controller,
                                               mpc3_step_info *info_out);
/* Keep-out row i < keepout_rows of the last step: its obstacle, node (0..n, or n + 1: the
 * position a hold of the applied control reaches at t0 + control_period, which replaces the
 * nodes within the first period under MPC3_POINTS_FLOWN with the sample-mean control), s at
 * that point before the re-solve, and gradient g (3). Any output may be NULL. */
MPC3_API mpc3_status mpc3_controller_keepout_row(const mpc3_controller *controller, int i,
                                                 int *obstacle, int *node, double *s,
                                                 double *gradient);
/* MPC3_CDEF_END */

#ifdef __cplusplus
}
#endif

#endif /* MPC3_H */
