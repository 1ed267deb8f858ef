// In-place dense Cholesky H = L L' and the triangular solves around it, as plain loops over
// row-major storage: no heap, no Eigen product kernels, usable at runtime sizes.
#pragma once

#include <cmath>

namespace mpc3 {

// Factorises the n x n symmetric matrix a (row-major, leading dimension ld) in place into its lower
// Cholesky factor (the strict upper part is zeroed). Returns false unless every pivot exceeds
// rel_tol times the largest diagonal entry, i.e. unless a is numerically positive definite.
template <typename S>
bool cholesky_in_place(S* a, int n, int ld, S rel_tol) {
  S max_diag = 0;
  for (int i = 0; i < n; ++i) max_diag = std::fmax(max_diag, std::fabs(a[i * ld + i]));
  if (!(max_diag > 0)) return false;
  for (int j = 0; j < n; ++j) {
    S d = a[j * ld + j];
    for (int k = 0; k < j; ++k) d -= a[j * ld + k] * a[j * ld + k];
    if (!(d > rel_tol * max_diag)) return false;
    d = std::sqrt(d);
    a[j * ld + j] = d;
    for (int i = j + 1; i < n; ++i) {
      S s = a[i * ld + j];
      for (int k = 0; k < j; ++k) s -= a[i * ld + k] * a[j * ld + k];
      a[i * ld + j] = s / d;
    }
    for (int i = 0; i < j; ++i) a[i * ld + j] = 0;
  }
  return true;
}

// x <- L^-1 x
template <typename S>
void lower_solve(const S* l, int n, int ld, S* x) {
  for (int i = 0; i < n; ++i) {
    S s = x[i];
    for (int k = 0; k < i; ++k) s -= l[i * ld + k] * x[k];
    x[i] = s / l[i * ld + i];
  }
}

// x <- L^-T x
template <typename S>
void lower_transpose_solve(const S* l, int n, int ld, S* x) {
  for (int i = n - 1; i >= 0; --i) {
    S s = x[i];
    for (int k = i + 1; k < n; ++k) s -= l[k * ld + i] * x[k];
    x[i] = s / l[i * ld + i];
  }
}

}  // namespace mpc3
