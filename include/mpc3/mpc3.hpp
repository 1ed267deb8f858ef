// mpc3: Model Predictive Control via Chebyshev Collocation. Header-only, fixed sizes, no heap,
// no exceptions, no RTTI. Include this one header.
#pragma once

#include "active_set.hpp"
#include "chebyshev.hpp"
#include "controller.hpp"
#include "dense_qp.hpp"
#include "discrete_mpc.hpp"
#include "options.hpp"
#include "plan.hpp"
#include "polytope.hpp"
#include "scale_factor.hpp"
#include "status.hpp"
