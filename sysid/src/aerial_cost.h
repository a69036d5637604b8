// The aerial residual (capsule/sysid/aerial_residual.h) as a Ceres cost function, for
// aerial_fit.cc: one scalar parameter block per unknown of the solve (the rotor drag's
// two only with rotor_drag), then the bias (3).
#pragma once

#include <ceres/cost_function.h>

#include "capsule/sysid/aerial_residual.h"

namespace capsule::sysid {

// analytic: the written-out Jacobian; otherwise Ceres' automatic differentiation.
// The sample and the model must outlive the cost function.
ceres::CostFunction* NewAerialCost(const AerialSample* s, const AerialResidualModel* model, bool rotor_drag,
                                   bool analytic);

}  // namespace capsule::sysid
