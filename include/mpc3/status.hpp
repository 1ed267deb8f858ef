// Status codes shared by every solver in mpc3. The numeric values are the C API's (src/mpc3.h).
#pragma once

namespace mpc3 {

enum class Status : int {
  kOptimal = 0,           // solved, and the residual check passed
  kInfeasible = 1,        // the hard constraints cannot all hold (a dual ray proves it, active_set.hpp)
  kIterationLimit = 2,    // max_iterations active-set changes without reaching an optimum
  kStalled = 3,           // cycle guard: no dual progress over many consecutive degenerate steps
  kNumericalFailure = 4,  // residual check failed even after refactorising from scratch
  kInvalidData = 5,       // an argument is out of range or not finite; nothing was changed
};

inline const char* status_name(Status s) {
  switch (s) {
    case Status::kOptimal: return "optimal";
    case Status::kInfeasible: return "infeasible";
    case Status::kIterationLimit: return "iteration limit";
    case Status::kStalled: return "stalled";
    case Status::kNumericalFailure: return "numerical failure";
    case Status::kInvalidData: return "invalid data";
  }
  return "unknown";
}

}  // namespace mpc3
