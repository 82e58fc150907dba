// Explicit RK4 over one shooting interval with forward sensitivities in the tangent space.
//
// The integrator is generic: it takes any model that provides, for a state stored in an
// embedding of size kNx whose tangent space has size kNdx, and an input of size kNu:
//
//   static constexpr int kNx, kNdx, kNu;
//   using State = Eigen::Matrix<double, kNx, 1>;  using Input = Eigen::Matrix<double, kNu, 1>;
//   using Sensitivity = Eigen::Matrix<double, kNx, kNdx + kNu, Options>;  // any storage order
//   void dynamics(const State& x, const Input& u, State& xdot) const noexcept;
//   // xdot = f(x, u) and K = (df/dx) S_x + (df/du) S_u for a sensitivity S = [S_x S_u] of
//   // size kNx x (kNdx+kNu), together so that shared terms are computed once:
//   void sensitivityRate(const State& x, const Input& u, const Sensitivity& S, State& xdot,
//                        Sensitivity& K) const noexcept;
//   // E = d(x ⊞ dx)/d dx at dx = 0 (kNx x kNdx):
//   void tangentToEmbedding(const State& x, Eigen::Matrix<double, kNx, kNdx>& E) const noexcept;
//   // AB = P S with P = d(normalize(y) ⊟ normalize(x))/dy at y = x (x possibly off the
//   // manifold); the model applies P with its structure, into [A B] of either storage order
//   // (the condensing stores it row-major, i.e. [A B]' column-major):
//   template <int Options>
//   void projectToTangent(const State& x, const Sensitivity& S,
//                         Eigen::Matrix<double, kNdx, kNdx + kNu, Options>& AB) const noexcept;
//   // (a model used only through integrate(x, u, x_next, A, B) may take the column-major one)
//   void normalize(State& x) const noexcept;  // project back onto the manifold
//   // optional: a reduced Sensitivity (only the blocks not known in closed form) and its
//   // start value; without it S starts as [E 0] with E from tangentToEmbedding.
//   void initialSensitivity(const State& x, Sensitivity& S) const noexcept;
//   // optional: the last m tangent coordinates integrate the last m inputs (x_i' = u_j, with j =
//   // i - kNdx + kNu, nothing else in their rates): their rows of [A B] are zero but for A(i, i)
//   // and B(i, j). The condensing's backward products then skip those rows (condensing.hpp).
//   static constexpr int kIntegratedInputs = m;  // 0 <= m <= min(kNdx, kNu)
//
// The ODE is integrated in the embedding (classic RK4, fourth order), the result is projected
// back onto the manifold once per interval, and the sensitivities are carried through the same
// stages, so A = d x+ / d dx and B = d x+ / d u are the exact derivatives of the discrete map.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pnmpc {

template <class Model>
class Rk4 {
 public:
  static constexpr int kNx = Model::kNx;
  static constexpr int kNdx = Model::kNdx;
  static constexpr int kNu = Model::kNu;
  static constexpr int kNs = kNdx + kNu;
  using State = Eigen::Matrix<double, kNx, 1>;
  using Input = Eigen::Matrix<double, kNu, 1>;
  using MatrixA = Eigen::Matrix<double, kNdx, kNdx>;
  using MatrixB = Eigen::Matrix<double, kNdx, kNu>;
  using MatrixAB = Eigen::Matrix<double, kNdx, kNs>;
  using Sensitivity = typename Model::Sensitivity;  // kNx x kNs, storage order of the model

  /// Invariant: dt_ > 0, substeps_ >= 1; the model outlives the integrator.
  Rk4(const Model& model, double dt, int substeps = 1) : model_(&model) { setStep(dt, substeps); }

  void setStep(double dt, int substeps) {
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw std::invalid_argument("Rk4: dt must be positive and finite, got " + std::to_string(dt));
    if (substeps < 1)
      throw std::invalid_argument("Rk4: substeps must be >= 1, got " + std::to_string(substeps));
    dt_ = dt;
    substeps_ = substeps;
  }
  double dt() const noexcept { return dt_; }
  int substeps() const noexcept { return substeps_; }
  const Model& model() const noexcept { return *model_; }

  /// x_next = Phi(x, u) over one interval dt (u held constant).
  void integrate(const State& x, const Input& u, State& x_next) const noexcept {
    const double h = dt_ / substeps_;
    State y = x, k1, k2, k3, k4, ys;
    for (int s = 0; s < substeps_; ++s) {
      model_->dynamics(y, u, k1);
      ys = y + (0.5 * h) * k1;
      model_->dynamics(ys, u, k2);
      ys = y + (0.5 * h) * k2;
      model_->dynamics(ys, u, k3);
      ys = y + h * k3;
      model_->dynamics(ys, u, k4);
      y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    x_next = y;
    model_->normalize(x_next);
  }

  /// x_next = Phi(x, u) with A = d(x_next)/d(dx) and B = d(x_next)/du in the tangent spaces.
  void integrate(const State& x, const Input& u, State& x_next, MatrixA& A,
                 MatrixB& B) const noexcept {
    MatrixAB AB;
    integrate(x, u, x_next, AB);
    A = AB.template leftCols<kNdx>();
    B = AB.template rightCols<kNu>();
  }

  /// The same with [A B] in one matrix of either storage order (the condensing's is row-major).
  template <int Options>
  void integrate(const State& x, const Input& u, State& x_next,
                 Eigen::Matrix<double, kNdx, kNs, Options>& AB) const noexcept {
    const double h = dt_ / substeps_;
    Sensitivity S;
    initialSensitivity(*model_, x, S, 0);
    State y = x, k, ys, acc;
    Sensitivity K, Ss, Kacc;
    for (int s = 0; s < substeps_; ++s) {
      model_->sensitivityRate(y, u, S, k, K);
      acc = k;
      ys = y + (0.5 * h) * k;
      stage(S, K, 0.5 * h, Ss, Kacc, 0.0);
      model_->sensitivityRate(ys, u, Ss, k, K);
      acc += 2.0 * k;
      ys = y + (0.5 * h) * k;
      stage(S, K, 0.5 * h, Ss, Kacc, 2.0);
      model_->sensitivityRate(ys, u, Ss, k, K);
      acc += 2.0 * k;
      ys = y + h * k;
      stage(S, K, h, Ss, Kacc, 2.0);
      model_->sensitivityRate(ys, u, Ss, k, K);
      y += (h / 6.0) * (acc + k);
      finish(S, K, h / 6.0, Kacc);
    }
    model_->projectToTangent(y, S, AB);
    x_next = y;
    model_->normalize(x_next);
  }

 private:
  // Fused stage update: Ss = S + c K and Kacc (= K when w == 0, else += w K) in one pass.
  static void stage(const Sensitivity& S, const Sensitivity& K, double c, Sensitivity& Ss,
                    Sensitivity& Kacc, double w) noexcept {
    const double* s = S.data();
    const double* k = K.data();
    double* ss = Ss.data();
    double* ka = Kacc.data();
    if (w == 0.0) {
      for (Eigen::Index i = 0; i < S.size(); ++i) {
        ss[i] = s[i] + c * k[i];
        ka[i] = k[i];
      }
    } else {
      for (Eigen::Index i = 0; i < S.size(); ++i) {
        ss[i] = s[i] + c * k[i];
        ka[i] += w * k[i];
      }
    }
  }
  // S += c (Kacc + K).
  static void finish(Sensitivity& S, const Sensitivity& K, double c,
                     const Sensitivity& Kacc) noexcept {
    double* s = S.data();
    const double* k = K.data();
    const double* ka = Kacc.data();
    for (Eigen::Index i = 0; i < S.size(); ++i) s[i] += c * (ka[i] + k[i]);
  }

  // The model's own initial sensitivity when it provides one, else S = [E 0].
  template <class M>
  static auto initialSensitivity(const M& m, const State& x, Sensitivity& S, int) noexcept
      -> decltype(m.initialSensitivity(x, S), void()) {
    m.initialSensitivity(x, S);
  }
  template <class M>
  static void initialSensitivity(const M& m, const State& x, Sensitivity& S, long) noexcept {
    Eigen::Matrix<double, kNx, kNdx> E;
    m.tangentToEmbedding(x, E);
    S.template leftCols<kNdx>() = E;
    S.template rightCols<kNu>().setZero();
  }

  const Model* model_;
  double dt_ = 0.0;
  int substeps_ = 1;
};

}  // namespace pnmpc
