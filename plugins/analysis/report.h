// The summary of an analysis that a person reads: the per-loop table `servotune analyze` prints
// (crossover, phase and delay margin, upper and lower gain margin, modulus margin, circle,
// interaction, Gershgorin), every crossing of every loop and locus as MATLAB's allmargin lists
// them, "conditionally stable" in words, the RGA, the loci and the Nyquist test. Built from the
// result alone (and the criteria the request set), so it can go wherever a result's report goes.
#pragma once

#include <string>

#include "servotune/v1/analysis.pb.h"

namespace servotune::analysis {

std::string AnalysisReport(const v1::AnalysisRequest& request, const v1::AnalysisResult& result);

}  // namespace servotune::analysis
