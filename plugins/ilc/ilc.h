// The `ilc` plugin's method (DESIGN.md §3.4, M ch. 4-5): validate an IlcRequest (errors name the
// field and the value) and compute one learning update:
//  - mode "basis": theta_{j+1} = Q theta_j + L e_j (5.34-5.36) for u_ff = Psi theta (5.33) with the
//    sampled-data basis functions of the reference (backward 4.12 or multirate ZOH 4.31
//    differentiator; diagonal 5.43 or full 5.44 structure), the predicted error (5.31) and (5.38);
//    with actuator limits, the constrained QP by Ipopt;
//  - mode "lifted": f_{j+1} = Q (f_j + L e_j) (1.12) with banded lifted matrices and CHOLMOD.
// Without an error the request is an evaluation: u_ff = Psi theta_j and the basis functions.
#pragma once

#include "servotune/sdk/status.h"
#include "servotune/v1/ilc.pb.h"

namespace servotune::ilc {

Status Design(const v1::IlcRequest& request, v1::IlcResult* result);

}  // namespace servotune::ilc
