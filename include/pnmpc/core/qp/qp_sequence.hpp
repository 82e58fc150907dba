// Reader for QP sequences in the block format of ../shared/qpseq/README.md: a list of blocks
// "NAME ROWS COLS" followed by ROWS*COLS numbers in row-major order. Used by the QP tests and
// benchmarks (not for the control loop: allocates and does I/O).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "pnmpc/core/qp/qp_io.hpp"

namespace pnmpc::qp {

/// One QP of a sequence with the same H and A: vectors and the reference solution.
struct SequenceQp {
  Eigen::VectorXd g, lbA, ubA, Uref, Yref;
  double objref = 0.0;
  int nact = 0;
};

/// A condensed-MPC QP sequence: constant H, A, lb, ub and per-QP vectors.
struct QpSequence {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd lb, ub;
  std::vector<SequenceQp> qps;
};

namespace detail {

using Blocks = std::vector<std::pair<std::string, Eigen::MatrixXd>>;

inline bool readBlocks(const std::string& path, Blocks& out, std::string* error) {
  std::string text;
  if (!readWholeFile(path, text, error)) return false;
  const char* p = text.c_str();
  const char* end = p + text.size();
  auto skip = [&] {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
  };
  while (true) {
    skip();
    if (p >= end) break;
    const char* name_begin = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
    std::string name(name_begin, p);
    char* e = nullptr;
    const long rows = std::strtol(p, &e, 10);
    p = e;
    const long cols = std::strtol(p, &e, 10);
    if (e == p || rows < 0 || cols < 0) {
      if (error) *error = path + ": bad header of block '" + name + "'";
      return false;
    }
    p = e;
    Eigen::MatrixXd M(rows, cols);
    for (long i = 0; i < rows; ++i) {
      for (long j = 0; j < cols; ++j) {
        double v = std::strtod(p, &e);
        if (e == p) {
          if (error) *error = path + ": block '" + name + "' is short of numbers";
          return false;
        }
        p = e;
        if (std::abs(v) >= 1e19) v = v > 0 ? INFINITY : -INFINITY;
        M(i, j) = v;
      }
    }
    out.emplace_back(std::move(name), std::move(M));
  }
  return true;
}

inline Eigen::VectorXd asVector(const Eigen::MatrixXd& M) {
  Eigen::MatrixXd T = M.transpose();  // row-major order of the file
  return Eigen::Map<const Eigen::VectorXd>(T.data(), T.size());
}

}  // namespace detail

/// Reads `dir/static.txt` and `dir/seq.txt`. Returns false with a message on failure.
inline bool readQpSequence(const std::string& dir, QpSequence& out, std::string* error) {
  detail::Blocks st, seq;
  if (!detail::readBlocks(dir + "/static.txt", st, error)) return false;
  if (!detail::readBlocks(dir + "/seq.txt", seq, error)) return false;
  QpSequence s;
  for (auto& [name, M] : st) {
    if (name == "H") s.H = M;
    if (name == "A") s.A = M;
    if (name == "lb") s.lb = detail::asVector(M);
    if (name == "ub") s.ub = detail::asVector(M);
  }
  for (auto& [name, M] : seq) {
    if (name == "qp") {
      s.qps.emplace_back();
      continue;
    }
    if (s.qps.empty()) continue;
    SequenceQp& q = s.qps.back();
    if (name == "g") q.g = detail::asVector(M);
    if (name == "lbA") q.lbA = detail::asVector(M);
    if (name == "ubA") q.ubA = detail::asVector(M);
    if (name == "Uref") q.Uref = detail::asVector(M);
    if (name == "Yref") q.Yref = detail::asVector(M);
    if (name == "objref") q.objref = M(0, 0);
    if (name == "nact") q.nact = int(M(0, 0));
  }
  const long n = s.H.rows(), m = s.A.rows();
  bool ok = n > 0 && s.H.cols() == n && s.A.cols() == n && s.lb.size() == n && s.ub.size() == n;
  for (const SequenceQp& q : s.qps) {
    ok = ok && q.g.size() == n && q.lbA.size() == m && q.ubA.size() == m && q.Uref.size() == n;
  }
  if (!ok || s.qps.empty()) {
    if (error) *error = dir + ": missing or inconsistent blocks (H, A, lb, ub, g, lbA, ubA, Uref)";
    return false;
  }
  out = std::move(s);
  return true;
}

}  // namespace pnmpc::qp
