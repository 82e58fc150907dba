// Fuzz target: bytes -> the text of a `.qp` file given to pnmpc::qp::parseQp (the reader behind
// readQp). Oracles: no crash, no undefined behaviour, no leak, no huge allocation; a failure
// returns false with a non-empty message naming the input; a success gives consistent sizes,
// no NaN, a symmetric H, and survives a writeQp/parseQp round trip bit for bit.
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "pnmpc/core/qp/qp_io.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_qp_file finding: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool hasNaN(const Eigen::MatrixXd& x) { return x.array().isNaN().any(); }

bool sameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pnmpc::qp::QpData d;
  std::string error;
  if (!pnmpc::qp::parseQp(text, "fuzz.qp", d, &error)) {
    if (error.empty()) finding("failure without a message", "");
    if (error.rfind("fuzz.qp:", 0) != 0) finding("message does not name the input", error);
    return 0;
  }
  const long n = d.H.rows(), m = d.A.rows();
  if (n < 1 || d.H.cols() != n || d.g.size() != n || d.A.cols() != n || d.lb.size() != n ||
      d.ub.size() != n || d.lbA.size() != m || d.ubA.size() != m) {
    finding("inconsistent sizes", std::to_string(n) + " " + std::to_string(m));
  }
  if (hasNaN(d.H) || hasNaN(d.g) || hasNaN(d.A) || hasNaN(d.lb) || hasNaN(d.ub) || hasNaN(d.lbA) ||
      hasNaN(d.ubA)) {
    finding("NaN accepted", "");
  }
  // Symmetry as documented: mirrored non-finite entries equal, the finite difference small in
  // the Frobenius norm relative to max(1, |H|) (squares in long double: no overflow here).
  long double diff2 = 0, norm2 = 0;
  for (long i = 0; i < n; ++i) {
    for (long j = 0; j < n; ++j) {
      const double a = d.H(i, j), b = d.H(j, i);
      if (std::isfinite(a)) norm2 += static_cast<long double>(a) * a;
      if (a == b) continue;
      if (!std::isfinite(a) || !std::isfinite(b)) finding("an asymmetric infinite H accepted", "");
      diff2 += static_cast<long double>(a - b) * (a - b);
    }
  }
  if (std::sqrt(diff2) > 1.001e-12 * std::max(1.0L, std::sqrt(norm2)))
    finding("an asymmetric H accepted", "");
  // Round trip through writeQp: the same doubles come back.
  static const std::string path =
      std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/pnmpc_fuzz_qp_" +
      std::to_string(getpid()) + ".qp";
  if (!pnmpc::qp::writeQp(path, d, &error)) finding("writeQp failed", error);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  std::remove(path.c_str());
  pnmpc::qp::QpData e;
  if (!pnmpc::qp::parseQp(ss.str(), "roundtrip.qp", e, &error)) finding("re-read failed", error);
  if (!sameBits(d.H, e.H) || !sameBits(d.g, e.g) || !sameBits(d.A, e.A) || !sameBits(d.lb, e.lb) ||
      !sameBits(d.ub, e.ub) || !sameBits(d.lbA, e.lbA) || !sameBits(d.ubA, e.ubA)) {
    finding("round trip changed the data", "");
  }
  return 0;
}
