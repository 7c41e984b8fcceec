#include "qsc/synth/theory/theory.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <stdexcept>

namespace qsc::synth {
namespace {

using Matrix = RationalMatrix;

Matrix Identity(std::size_t n) {
  Matrix m(n, RationalVector(n, Rational(0)));
  for (std::size_t i = 0; i < n; ++i) m[i][i] = 1;
  return m;
}

Matrix Multiply(const Matrix& x, const Matrix& y) {
  Matrix z(x.size(), RationalVector(y.front().size(), Rational(0)));
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t k = 0; k < y.size(); ++k)
      if (x[i][k] != 0)
        for (std::size_t j = 0; j < y.front().size(); ++j) z[i][j] += x[i][k] * y[k][j];
  return z;
}

RationalVector Apply(const Matrix& m, const RationalVector& v) {
  RationalVector r(m.size(), Rational(0));
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = 0; j < v.size(); ++j) r[i] += m[i][j] * v[j];
  return r;
}

// Gauss–Jordan inverse; nullopt when singular.
std::optional<Matrix> Inverse(Matrix m) {
  const std::size_t n = m.size();
  Matrix inv = Identity(n);
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t pivot = col;
    while (pivot < n && m[pivot][col] == 0) ++pivot;
    if (pivot == n) return std::nullopt;
    std::swap(m[col], m[pivot]);
    std::swap(inv[col], inv[pivot]);
    const Rational p = m[col][col];
    for (std::size_t j = 0; j < n; ++j) {
      m[col][j] /= p;
      inv[col][j] /= p;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (i == col || m[i][col] == 0) continue;
      const Rational f = m[i][col];
      for (std::size_t j = 0; j < n; ++j) {
        m[i][j] -= f * m[col][j];
        inv[i][j] -= f * inv[col][j];
      }
    }
  }
  return inv;
}

// Faddeev–LeVerrier, exact: det(zI − A) = zⁿ + c[n−1] zⁿ⁻¹ + … + c[0].
RationalVector CharacteristicPolynomial(const Matrix& A) {
  const std::size_t n = A.size();
  RationalVector c(n + 1, Rational(0));
  c[n] = 1;
  Matrix M(n, RationalVector(n, Rational(0)));
  for (std::size_t k = 1; k <= n; ++k) {
    M = Multiply(A, M);
    for (std::size_t i = 0; i < n; ++i) M[i][i] += c[n - k + 1];
    const Matrix AM = Multiply(A, M);
    Rational trace = 0;
    for (std::size_t i = 0; i < n; ++i) trace += AM[i][i];
    c[n - k] = -trace / static_cast<long>(k);
  }
  c.pop_back();
  return c;
}

Eigen::MatrixXd ToEigen(const Matrix& m) {
  Eigen::MatrixXd e(m.size(), m.front().size());
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = 0; j < m.front().size(); ++j) e(i, j) = ToDouble(m[i][j]);
  return e;
}

Rational L1(const RationalVector& v) {
  Rational s = 0;
  for (const Rational& x : v) s += abs(x);
  return s;
}

}  // namespace

std::optional<UniformAlphabet> DetectUniformAlphabet(const Spec& spec) {
  if (spec.m() != 1 || spec.inputs.size() < 2) return std::nullopt;
  RationalVector values;
  for (const RationalVector& u : spec.inputs) values.push_back(u[0]);
  std::sort(values.begin(), values.end());
  const Rational mu = values[1] - values[0];
  for (std::size_t i = 1; i < values.size(); ++i)
    if (values[i] - values[i - 1] != mu) return std::nullopt;
  const Rational first = values.front() / mu;
  if (first.get_den() != 1 || values.front() > 0 || values.back() < 0) return std::nullopt;
  return UniformAlphabet{mu, first.get_num(), first.get_num() + static_cast<long>(values.size() - 1)};
}

Theory Analyze(const Spec& spec) {
  Theory t;
  const std::size_t n = spec.n();
  t.eigenvalues.resize(n);
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(ToEigen(spec.A)).eigenvalues();
  for (std::size_t i = 0; i < n; ++i) t.eigenvalues[i] = ev(static_cast<Eigen::Index>(i));
  t.a = CharacteristicPolynomial(spec.A);
  t.S = L1(t.a);
  t.abs_det = abs(t.a[0]);
  t.single_input = spec.m() == 1;
  if (!t.single_input) {
    t.notes.push_back("the closed-form theory covers single-input systems only (m = " + std::to_string(spec.m()) + ")");
    return t;
  }
  RationalVector b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = spec.B[i][0];
  // Controllability matrix C = [b, Ab, …, Aⁿ⁻¹b] (columns).
  Matrix C(n, RationalVector(n));
  RationalVector column = b;
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t i = 0; i < n; ++i) C[i][j] = column[i];
    column = Apply(spec.A, column);
  }
  const std::optional<Matrix> C_inv = Inverse(C);
  t.controllable = C_inv.has_value();
  t.alphabet = DetectUniformAlphabet(spec);
  if (!t.controllable) {
    t.notes.push_back("(A, b) is not controllable: no canonical form, no dead-beat gain");
    return t;
  }
  // Canonical basis: t_n = b, t_{j−1} = A t_j + a_{j−1} b; then A T = T A_c and T e_n = b.
  t.T.assign(n, RationalVector(n));
  RationalVector tj = b;
  for (std::size_t j = n; j-- > 0;) {
    for (std::size_t i = 0; i < n; ++i) t.T[i][j] = tj[i];
    if (j == 0) break;
    RationalVector next = Apply(spec.A, tj);
    for (std::size_t i = 0; i < n; ++i) next[i] += t.a[j] * b[i];
    tj = std::move(next);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ToEigen(t.T));
  const auto& sv = svd.singularValues();
  t.condition_T = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : HUGE_VAL;
  t.ill_conditioned = t.condition_T > 1e8;
  if (t.ill_conditioned) t.notes.push_back("the transformation to canonical form is ill-conditioned");
  t.canonical_coordinates = true;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const Rational companion = i + 1 < n ? Rational(j == i + 1 ? 1 : 0) : Rational(-t.a[j]);
      t.canonical_coordinates = t.canonical_coordinates && spec.A[i][j] == companion;
    }
    t.canonical_coordinates = t.canonical_coordinates && b[i] == (i + 1 == n ? 1 : 0);
  }

  // Ackermann: kᵀ = e_nᵀ C⁻¹ Aⁿ.
  Matrix power = Identity(n);
  for (std::size_t i = 0; i < n; ++i) power = Multiply(power, spec.A);
  const Matrix last_row_times_power = Multiply(Matrix{(*C_inv)[n - 1]}, power);
  t.k = last_row_times_power[0];

  if (!t.alphabet) {
    t.notes.push_back("the alphabet is not of the form μ·{lo..hi} with lo <= 0 <= hi: no input-dependent bounds");
    return t;
  }
  const Rational mu = t.alphabet->mu;
  Rational half_k_delta = 0;
  for (std::size_t i = 0; i < n; ++i) half_k_delta += abs(t.k[i]) * spec.step[i] / 2;
  t.epsilon = mu / 2 + half_k_delta;
  // A_cl = A − b kᵀ; the bound of Σ_{i<n} A_clⁱ b s_i per coordinate.
  Matrix A_cl = spec.A;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) A_cl[i][j] -= b[i] * t.k[j];
  t.box_bound.assign(n, Rational(0));
  RationalVector g = b;
  for (std::size_t p = 0; p < n; ++p) {
    for (std::size_t i = 0; i < n; ++i) t.box_bound[i] += *t.epsilon * abs(g[i]);
    g = Apply(A_cl, g);
  }

  const bool equal_steps = std::all_of(spec.step.begin(), spec.step.end(),
                                       [&](const Rational& d) { return d == spec.step[0]; });
  if (!t.canonical_coordinates) {
    t.notes.push_back("the spec is not in controllable canonical coordinates: the hypercube bounds "
                      "apply to z = T⁻¹x, whose quantizer is not the spec's");
  } else if (!equal_steps) {
    t.notes.push_back("the hypercube bounds assume equal output steps on every axis");
  } else {
    const Rational delta = spec.step[0];
    t.exact_state_min_half_width = t.S <= 1 ? Rational(0) : mu / 2;
    t.h_star = (mu + delta * t.S) / 2;
    const Rational j_max = t.S > 0 ? (Rational(t.alphabet->N()) + Rational(1, 2)) * mu / t.S - delta / 2 : Rational(0);
    if (t.S > 0 && *t.h_star <= j_max) {  // else the alphabet is too small for any j
      t.j_min = t.h_star;
      t.j_max = j_max;
    }
  }
  return t;
}

std::optional<std::string> RoundingUnavailable(const Theory& theory) {
  if (!theory.single_input) return "the rounding controller needs a single-input system";
  if (!theory.controllable) return "the rounding controller needs a controllable pair (A, b)";
  if (!theory.alphabet) return "the rounding controller needs an alphabet μ·{lo..hi} with lo <= 0 <= hi";
  return std::nullopt;
}

std::vector<std::uint32_t> RoundingInputs(const Spec& spec, const Theory& theory, const Grid& k_grid) {
  if (auto reason = RoundingUnavailable(theory)) throw std::invalid_argument(*reason);
  const UniformAlphabet& alphabet = *theory.alphabet;
  std::vector<std::uint32_t> index_of_multiple(static_cast<std::size_t>(Integer(alphabet.hi - alphabet.lo).get_ui()) + 1);
  for (std::uint32_t u = 0; u < spec.inputs.size(); ++u)
    index_of_multiple[Integer(Rational(spec.inputs[u][0] / alphabet.mu).get_num() - alphabet.lo).get_ui()] = u;
  std::vector<std::uint32_t> inputs(k_grid.size());
  for (std::uint32_t c = 0; c < k_grid.size(); ++c) {
    const CellIndex cell = k_grid.Index(c);
    Rational feedback = 0;  // −kᵀŷ
    for (std::size_t i = 0; i < spec.n(); ++i)
      feedback -= theory.k[i] * (spec.offset[i] + Rational(Integer(static_cast<long>(cell[i]))) * spec.step[i]);
    Integer q = Floor(feedback / alphabet.mu + Rational(1, 2));
    q = std::clamp(q, alphabet.lo, alphabet.hi);
    inputs[c] = index_of_multiple[Integer(q - alphabet.lo).get_ui()];
  }
  return inputs;
}

}  // namespace qsc::synth
