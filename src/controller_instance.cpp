// Compiled once per (MPC3_N, MPC3_Q) of the size grid (see CMakeLists.txt).
#include <new>

#include "capi_impl.hpp"

namespace mpc3 {
namespace capi {
template <>
MpcBase* create_controller<MPC3_N, MPC3_Q>() {
  return new (std::nothrow) ControllerImpl<MPC3_N, MPC3_Q>();
}
}  // namespace capi
}  // namespace mpc3
