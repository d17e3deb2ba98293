// LAPACKE (Debian liblapacke-dev) with C++ complex types, for the riccati module's sources.
#pragma once

#include <complex>

#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>
