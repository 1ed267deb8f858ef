// Compiled once per (MPC3_P, MPC3_Q) of the baseline size grid (see CMakeLists.txt).
#include <new>

#include "capi_impl.hpp"

namespace mpc3 {
namespace capi {
template <>
MpcBase* create_discrete<MPC3_P, MPC3_Q>() {
  return new (std::nothrow) DiscreteImpl<MPC3_P, MPC3_Q>();
}
}  // namespace capi
}  // namespace mpc3
