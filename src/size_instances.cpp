// The compiled sizes of one translation unit: CMakeLists.txt (mpc3_size_unit) writes its list,
// lines MPC3_CONTROLLER_SIZE(n, q) and MPC3_DISCRETE_SIZE(p, q), into "unit_sizes.inc" in this
// unit's own include directory. One unit holds every axis count of one order (or sample count):
// the sizes of one order share most of their instantiations, so a unit of four sizes compiles in
// about half the time of four units of one size (README, "Build times").
#include <new>

#include "capi_impl.hpp"

namespace mpc3 {
namespace capi {
#define MPC3_CONTROLLER_SIZE(N, Q)                \
  template <>                                     \
  MpcBase* create_controller<N, Q>() {            \
    return new (std::nothrow) ControllerImpl<N, Q>(); \
  }
#define MPC3_DISCRETE_SIZE(P, Q)                \
  template <>                                   \
  MpcBase* create_discrete<P, Q>() {            \
    return new (std::nothrow) DiscreteImpl<P, Q>(); \
  }
#include "unit_sizes.inc"
#undef MPC3_CONTROLLER_SIZE
#undef MPC3_DISCRETE_SIZE
}  // namespace capi
}  // namespace mpc3
