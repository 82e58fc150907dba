// Fuzz target: bytes -> a small dense QP solved by pnmpc::qp::ActiveSetQp (solve, hot re-solve
// with perturbed vectors, warm solve). Oracles (docs/robustness.md "Sanitisers and fuzzing"):
//  * no crash, no undefined behaviour, no leak (the sanitizers);
//  * InvalidInput exactly when the data has NaN/Inf in H, h or A, a NaN bound, lb > ub,
//    lbA > ubA, a lower bound of +inf or an upper bound of -inf;
//  * Optimal only with small KKT residuals in info(), a finite point, and a point that is
//    feasible and stationary when re-checked here against the original (unscaled) data;
//  * never Optimal on a QP made infeasible by construction (two rows built from the same row
//    vector with contradictory bounds, or a row against a variable bound);
//  * with flag 8, A is passed row-major (the condensing's path) and QpSettings::
//    reference_unit_rows is on; with flag 16 too, the rows are scaled to unit norm first: the
//    solver must read them in place exactly when every row's squared norm is within kUnitRowTol of
//    1 or zero (QpInfo::rows_referenced), and the oracles above hold either way.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>

#include <Eigen/Core>

#include "pnmpc/core/qp/active_set.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pnmpc::qp::QpStatus;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Reads the input front to back; past its end every read gives zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  int below(int k) { return u8() % k; }  // in [0, k)

  // A moderate number: a multiple of 1/256 in [-128, 128).
  double moderate() {
    const std::int16_t v = static_cast<std::int16_t>((u8() << 8) | u8());
    return v / 256.0;
  }
  // A matrix or vector entry. With `special`, about 1 in 32 entries is NaN, +-Inf, huge, tiny or
  // an arbitrary bit pattern.
  double value(bool special) {
    const int k = u8();
    if (k < 200 || !special) return moderate();
    switch (k % 8) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return kInf;
      case 2:
        return -kInf;
      case 3:
        return k & 16 ? 1e300 : -1e300;
      case 4:
        return k & 16 ? 1e150 : -1e154;
      case 5:
        return k & 16 ? 1e-310 : 1e-160;
      case 6:
        return 0.0;
      default: {
        std::uint64_t bits = 0;
        for (int i = 0; i < 8; ++i) bits = (bits << 8) | u8();
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
      }
    }
  }
  // A bound pair [lo, hi]: both finite, one or both infinite, an equality; with `special`
  // sometimes lo > hi or a special value.
  void bounds(bool special, double* lo, double* hi) {
    const int kind = u8();
    const double a = value(special), w = std::abs(moderate());
    switch (kind % 8) {
      case 0:
        *lo = -kInf;
        *hi = kInf;
        break;
      case 1:
        *lo = a;
        *hi = kInf;
        break;
      case 2:
        *lo = -kInf;
        *hi = a;
        break;
      case 3:
        *lo = *hi = a;
        break;
      default:
        *lo = a;
        *hi = a + w;
    }
    if (special && kind >= 240) std::swap(*lo, *hi);  // lb > ub (or an inverted infinite pair)
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

struct Qp {
  MatrixXd H, A;
  VectorXd h, lb, ub, lbA, ubA;
  bool infeasible_by_design = false;
  int designed_rows = 0;  // rows 0..designed_rows-1 carry the contradiction: never perturbed
  bool designed_bound = false;
  int designed_var = 0;
  bool row_major = false;  // A passed row-major, reference_unit_rows on
};

const Eigen::IOFormat kFull(17, 0, " ", "\n", "", "", "", "");

// Prints the QP (in the .qp layout, full precision) and the finding, then aborts.
[[noreturn]] void finding(const char* what, const Qp& q, QpStatus st, const VectorXd* z = nullptr) {
  std::fprintf(stderr, "fuzz_qp finding: %s (status %s, n %d, m %d)\n", what,
               pnmpc::qp::toString(st), int(q.H.rows()), int(q.A.rows()));
  std::ostringstream os;
  os << "H\n"
     << q.H.format(kFull) << "\nh\n"
     << q.h.transpose().format(kFull) << "\nA\n"
     << q.A.format(kFull) << "\nlbA\n"
     << q.lbA.transpose().format(kFull) << "\nubA\n"
     << q.ubA.transpose().format(kFull) << "\nlb\n"
     << q.lb.transpose().format(kFull) << "\nub\n"
     << q.ub.transpose().format(kFull) << "\n";
  if (z) os << "z\n" << z->transpose().format(kFull) << "\n";
  std::fprintf(stderr, "%s", os.str().c_str());
  std::abort();
}

bool vectorsInvalid(const Qp& q) {
  auto bad = [](const VectorXd& lo, const VectorXd& hi) {
    for (int i = 0; i < lo.size(); ++i) {
      if (!(lo(i) <= hi(i)) || lo(i) == kInf || hi(i) == -kInf) return true;
    }
    return false;
  };
  return !q.h.allFinite() || bad(q.lb, q.ub) || bad(q.lbA, q.ubA);
}
bool dataInvalid(const Qp& q) { return !q.H.allFinite() || !q.A.allFinite() || vectorsInvalid(q); }

// Independent check of an Optimal answer against the original data.
template <typename Solver>
void checkOptimal(const Solver& s, const Qp& q, QpStatus st) {
  const auto& info = s.info();
  const double ptol = 1e3 * s.settings().feasibility_tol, dtol = s.settings().optimality_tol;
  if (!(info.primal_feasibility <= ptol) || !(info.stationarity <= dtol) ||
      !(info.dual_feasibility <= dtol) || !(info.complementarity <= dtol)) {
    finding("Optimal with large reported KKT residuals", q, st);
  }
  const VectorXd z = s.primal();
  const VectorXd yb = s.dualBounds(), yc = s.dualRows();
  if (!z.allFinite() || !yb.allFinite() || !yc.allFinite()) {
    finding("Optimal with a non-finite primal or dual", q, st);
  }
  const int n = int(z.size()), m = int(q.A.rows());
  const double eps = std::numeric_limits<double>::epsilon();
  // Bounds: relative to max(1, |bound|), as the solver's tolerance; 10x margin.
  for (int j = 0; j < n; ++j) {
    const double lo_tol = 10 * ptol * std::max(1.0, std::abs(q.lb(j)));
    const double hi_tol = 10 * ptol * std::max(1.0, std::abs(q.ub(j)));
    if (z(j) < q.lb(j) - lo_tol || z(j) > q.ub(j) + hi_tol) finding("bound violated", q, st, &z);
  }
  // Rows: scaled to unit norm like the solver, plus the round-off of a'z. Rows of norm at most
  // kZeroRowNorm are zero rows to the solver.
  const double zero_tol = pnmpc::qp::kZeroRowNorm;
  for (int i = 0; i < m; ++i) {
    const double nrm = q.A.row(i).stableNorm();
    const double az = q.A.row(i).dot(z);
    const double absdot = (q.A.row(i).cwiseAbs().array() * z.cwiseAbs().transpose().array()).sum();
    const double round = 4 * (n + 1) * eps * absdot;
    if (nrm <= zero_tol) {  // the solver's zero row: 0 must lie in [lbA, ubA]
      const double lo = q.lbA(i), hi = q.ubA(i);
      if (lo > -kInf && lo - absdot > 10 * ptol * std::max(1.0, std::abs(lo)))
        finding("zero row lower bound violated", q, st, &z);
      if (hi < kInf && -absdot - hi > 10 * ptol * std::max(1.0, std::abs(hi)))
        finding("zero row upper bound violated", q, st, &z);
      continue;
    }
    if (q.lbA(i) > -kInf) {
      const double tol = 10 * ptol * std::max(nrm, std::abs(q.lbA(i))) + round;
      if (q.lbA(i) - az > tol) finding("row lower bound violated", q, st, &z);
    }
    if (q.ubA(i) < kInf) {
      const double tol = 10 * ptol * std::max(nrm, std::abs(q.ubA(i))) + round;
      if (az - q.ubA(i) > tol) finding("row upper bound violated", q, st, &z);
    }
  }
  // Stationarity H z + h = yb + A' yc, relative to the largest term; 10x margin.
  const VectorXd Hz = q.H * z, Ay = q.A.transpose() * yc;
  const double ref = std::max({1.0, Hz.lpNorm<Eigen::Infinity>(), q.h.lpNorm<Eigen::Infinity>(),
                               yb.lpNorm<Eigen::Infinity>(), Ay.lpNorm<Eigen::Infinity>()});
  const double stat = (Hz + q.h - yb - Ay).lpNorm<Eigen::Infinity>() / ref;
  if (!(stat <= 10 * dtol + 1e3 * (n + m) * eps)) finding("not stationary", q, st, &z);
}

template <typename Solver>
void checkStatus(const Solver& s, const Qp& q, QpStatus st, bool have_factor_data) {
  const bool invalid = have_factor_data ? dataInvalid(q) : vectorsInvalid(q);
  if (invalid && st != QpStatus::InvalidInput) finding("invalid data not rejected", q, st);
  if (!invalid && st == QpStatus::InvalidInput) finding("valid data rejected", q, st);
  if (st == QpStatus::Optimal) {
    if (q.infeasible_by_design) finding("Optimal on a QP infeasible by construction", q, st);
    checkOptimal(s, q, st);
  }
  if (s.info().status != st) finding("info().status differs from the returned status", q, st);
}

Qp build(Bytes& b) {
  const int flags = b.u8();
  const bool special = flags & 1;     // NaN/Inf/huge values and inverted bounds
  const bool psd = flags & 2;         // H = M'M with rank(M) < n, no eps I
  const bool infeasible = flags & 4;  // a contradiction by construction
  const bool unit_rows = flags & 16;  // rows scaled to unit norm (with their bounds)
  const int n = 1 + b.below(12);
  int m = b.below(17);
  if (infeasible && m < 2) m = 2;
  Qp q;
  // H = M'M + eps I, M r x n.
  const int r = psd ? b.below(n) : n + b.below(3);
  MatrixXd M(r, n);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = b.value(special) / 16;
  q.H = M.transpose() * M;
  q.H = (0.5 * (q.H + q.H.transpose())).eval();  // exactly symmetric
  if (!psd) q.H.diagonal().array() += 1e-3 * (1 + b.below(100));
  q.h.resize(n);
  for (int j = 0; j < n; ++j) q.h(j) = b.value(special);
  q.lb.resize(n);
  q.ub.resize(n);
  for (int j = 0; j < n; ++j) b.bounds(special, &q.lb(j), &q.ub(j));
  q.A.resize(m, n);
  q.lbA.resize(m);
  q.ubA.resize(m);
  for (int i = 0; i < m; ++i) {
    const int sparsity = b.u8();
    for (int j = 0; j < n; ++j) q.A(i, j) = (sparsity >> (j % 8)) & 1 ? b.value(special) : 0.0;
    b.bounds(special, &q.lbA(i), &q.ubA(i));
  }
  if (infeasible) {
    // Row 0 is a (finite, nonzero) vector a; the contradiction: a'z >= t + gap together with
    // (c a)'z <= c t, or (-c a)'z >= -c t, or row 0 = c e_j with c z_j >= c (ub_j + gap).
    const int kind = b.below(3);
    const double c = std::pow(10.0, b.below(5) - 2);  // 0.01 .. 100
    const double t = b.moderate();
    Eigen::RowVectorXd a(n);
    for (int j = 0; j < n; ++j) a(j) = b.moderate();
    if (a.norm() < 1e-2) a(b.below(n)) = 1.0;
    const double gap = 1e-2 * std::max({1.0, a.norm(), std::abs(t)});
    q.infeasible_by_design = true;
    if (kind < 2) {
      q.designed_rows = 2;
      q.A.row(0) = a;
      q.lbA(0) = t + gap;
      q.ubA(0) = kInf;
      if (kind == 0) {
        q.A.row(1) = c * a;
        q.lbA(1) = -kInf;
        q.ubA(1) = c * t;
      } else {
        q.A.row(1) = -c * a;
        q.lbA(1) = -c * t;
        q.ubA(1) = kInf;
      }
    } else {
      const int j = b.below(n);
      q.designed_rows = 1;
      q.designed_bound = true;
      q.designed_var = j;
      q.lb(j) = std::min(t, -1.0);
      q.ub(j) = t;
      q.A.row(0).setZero();
      q.A(0, j) = c;
      q.lbA(0) = c * (t + gap);
      q.ubA(0) = kInf;
    }
  }
  q.row_major = flags & 8;
  if (unit_rows) {  // a positive scaling of a row and its bounds keeps the problem (and its design)
    for (int i = 0; i < m; ++i) {
      const double s = q.A.row(i).stableNorm();
      if (!(s > 0.0) || !std::isfinite(s)) continue;
      q.A.row(i) /= s;
      q.lbA(i) /= s;
      q.ubA(i) /= s;
    }
  }
  return q;
}

// Whether the solver may read A in place: every row's squared norm within kUnitRowTol of 1 or
// zero.
bool unitRows(const Qp& q) {
  for (int i = 0; i < q.A.rows(); ++i) {
    const double s2 = q.A.row(i).squaredNorm();
    if (!(s2 == 0.0 || std::abs(s2 - 1.0) <= pnmpc::qp::kUnitRowTol)) return false;
  }
  return true;
}

// Small changes of h and of the bounds for a hot re-solve (never of the designed rows).
void perturb(Bytes& b, Qp& q) {
  const bool special = b.u8() >= 250;
  for (int j = 0; j < q.h.size(); ++j) q.h(j) += b.value(special) / 64;
  for (int j = 0; j < q.lb.size(); ++j) {
    if (q.designed_bound && j == q.designed_var) continue;
    const int k = b.u8();
    if (k < 128) continue;
    const double d = b.moderate() / 64;
    if (k & 1) q.lb(j) += d;
    if (k & 2) q.ub(j) += d;
    if (special && k >= 252) q.lb(j) = b.value(true);
  }
  for (int i = q.designed_rows; i < q.lbA.size(); ++i) {
    const int k = b.u8();
    if (k < 128) continue;
    const double d = b.moderate() / 64;
    if (k & 1) q.lbA(i) += d;
    if (k & 2) q.ubA(i) += d;
    if (special && k >= 252) q.ubA(i) = b.value(true);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, size);
  Qp q = build(b);
  const int n = int(q.H.rows()), m = int(q.A.rows());
  pnmpc::qp::QpSettings settings;
  settings.max_iterations = 200;
  settings.max_proximal_iterations = 50;
  settings.reference_unit_rows = q.row_major;
  pnmpc::qp::ActiveSetQp<> solver(n, m, settings);
  // The row-major copy stays alive and unchanged for the hot and the warm solve (the contract of
  // reference_unit_rows); perturb() changes no matrix.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar = q.A;
  auto solveNew = [&]() {
    const QpStatus s = q.row_major ? solver.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA)
                                   : solver.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
    const bool expect = q.row_major && m > 0 && !dataInvalid(q) && unitRows(q);
    if (s != QpStatus::InvalidInput && s != QpStatus::NumericalFailure &&
        solver.info().rows_referenced != expect)
      finding(expect ? "unit rows copied" : "rows read in place that are not unit", q, s);
    return s;
  };
  const QpStatus st = solveNew();
  checkStatus(solver, q, st, true);
  const bool factor_kept = st != QpStatus::InvalidInput && st != QpStatus::NumericalFailure;

  // Hot re-solve: same H and A, perturbed vectors.
  perturb(b, q);
  const QpStatus hot = solver.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA);
  if (st == QpStatus::InvalidInput) {
    if (hot != QpStatus::InvalidInput) finding("hot start without a factorisation", q, hot);
  } else if (factor_kept || hot != QpStatus::InvalidInput) {
    checkStatus(solver, q, hot, false);
  }

  // Warm solve: new factorisation, the working set of the hot solve. A copy of the solver takes
  // the same problem in two parts (factor(), then solveHot() with the same vectors): the same
  // status, and at Optimal the same point bit for bit.
  pnmpc::qp::ActiveSetQp<> split = solver;
  const QpStatus warm = solveNew();
  checkStatus(solver, q, warm, true);
  const QpStatus factored = q.row_major ? split.factor(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA)
                                        : split.factor(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
  if (factored != QpStatus::Optimal) {
    if (factored != warm) finding("factor() fails where solve() does not", q, factored);
    if (split.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA) != QpStatus::InvalidInput)
      finding("hot start after a failed factor()", q, factored);
  } else {
    const QpStatus second = split.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA);
    if (second != warm) finding("factor() + solveHot() ends otherwise than solve()", q, second);
    if (warm == QpStatus::Optimal && !(split.primal() == solver.primal()))
      finding("factor() + solveHot() reaches another point than solve()", q, second,
              &split.primal());
  }
  // PNMPC_FUZZ_STATS=1: one line per input (replay a corpus to see which statuses it reaches).
  static const bool stats = std::getenv("PNMPC_FUZZ_STATS") != nullptr;
  if (stats) {
    std::fprintf(stderr, "fuzz_qp stats: n %d m %d designed %d solve %s hot %s warm %s\n", n, m,
                 int(q.infeasible_by_design), pnmpc::qp::toString(st), pnmpc::qp::toString(hot),
                 pnmpc::qp::toString(warm));
  }
  return 0;
}
