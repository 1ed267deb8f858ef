// clang-tidy's view of the header-only core (tools/lint.sh; never built into anything): every
// public header, and the class templates at the scalar and sizes of the firmware (float,
// firmware/teensy41), which the C API (double) does not instantiate. Explicit instantiation
// makes every member function visible to the checks and the static analyzer.
#include <mpc3/active_set.hpp>
#include <mpc3/block_qp.hpp>
#include <mpc3/chebyshev.hpp>
#include <mpc3/cholesky.hpp>
#include <mpc3/controller.hpp>
#include <mpc3/dense_qp.hpp>
#include <mpc3/discrete_mpc.hpp>
#include <mpc3/icc_transcription.hpp>
#include <mpc3/keepout.hpp>
#include <mpc3/mpc3.hpp>
#include <mpc3/options.hpp>
#include <mpc3/plan.hpp>
#include <mpc3/polytope.hpp>
#include <mpc3/scale_factor.hpp>
#include <mpc3/scaling.hpp>
#include <mpc3/status.hpp>

template struct mpc3::ChebyshevOperators<3, float>;
template struct mpc3::Options<3, float>;
template struct mpc3::Plan<3, 3, float>;
template class mpc3::Polytope<6, float>;
template struct mpc3::Pose<float>;
template class mpc3::DenseQp<8, 12, float>;
template class mpc3::DiscreteMpc<5, 3, float>;
template class mpc3::Controller<3, 3, float, 4>;

// The member template that takes a keep-out scene, and scale_factor, at the firmware's types.
mpc3::StepResult<float, 3> mpc3_lint_keepout_step(
    mpc3::Controller<3, 3, float, 4>& c, const mpc3::KeepOutScene<6, 6, float>& scene,
    const Eigen::Vector3f& x, const Eigen::Vector3f& v, const Eigen::Vector3f& xt) {
  return c.step(x, v, xt, Eigen::Vector3f::Zero(), scene);
}
