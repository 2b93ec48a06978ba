// Compiled target functions and densities: the ones of the paper's figures.
//
// Each built-in has closed-form value, gradient and Hessian (has_analytic_derivatives()
// is true) and its description() is the formula in the syntax of FormulaField, so a
// built-in and FormulaField(builtin_formula(name)) define the same function.
//
//   name            formula                                   paper
//   x2y2            x^2+y^2                                   Fig. 1a, 5 (CVT)
//   x4y4            x^4+y^4                                   Fig. 1b
//   xy              x*y                                       Fig. 1c
//   aniso100        100*x^2+y^2                               Fig. 3, 5, 6, 13
//   quartic_shift   x^4+y^4+(x-3)^2+(y-3)^2                   Fig. 7
//   sincos          sin(pi*(x+0.5))*cos(pi*y)                 Fig. 2, 8
//   cubic2          x^3+y^3                                   Fig. 9
//   fig14           x^2+1e-5*y^2+y^4                          Fig. 14
//   radial3         sqrt(x^2+y^2+z^2)                         Fig. 10
//   cubic3          x^3+y^3+z^3                               Fig. 12
//   fig15           x^2+y^2+0.01*z^2                          Fig. 15
//   paper_density   1/((x^2+y^2)^2+0.001)                     Fig. 9b (rho)
//   paper_density3  1/((x^2+y^2+z^2)^2+0.001)                 Fig. 12b (rho)
//   aniso:a,b,c     a*x^2+b*y^2+c*z^2                         Fig. 11 (e.g. aniso:64,1,1)
//
// radial3 is not differentiable at the origin. There (exactly where x^2+y^2+z^2 rounds
// to 0) its gradient is returned as 0, which is a subgradient, and its Hessian as 0;
// elsewhere the Hessian (I - n n^T) / r grows like 1/r and is returned as computed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "opd/scalar_field.h"

namespace opd {

// The built-in with this name: one of builtin_field_names(), or "aniso:a,b,c" with three
// finite decimal numbers (e.g. "aniso:8,1,1"). Throws std::invalid_argument naming the
// unknown name or the bad number and listing the known names.
std::unique_ptr<ScalarField> make_builtin_field(const std::string& name);

// The fixed names, in the order of the table above (without the parameterized
// "aniso:a,b,c").
std::vector<std::string> builtin_field_names();

// The formula text of a built-in (its description()); accepts the same names as
// make_builtin_field and throws the same way.
std::string builtin_formula(const std::string& name);

// a*x^2 + b*y^2 + c*z^2, the field "aniso:a,b,c". Throws std::invalid_argument if a
// coefficient is not finite.
std::unique_ptr<ScalarField> make_anisotropic_quadratic(double a, double b, double c);

}  // namespace opd
