// Reading and writing QPs in the dense text format of the Maros-Meszaros folder
// (../shared/qp/README.md): "n m", H (n rows), g, A (m rows), lbA, ubA, lb, ub,
// "objective_constant c", "objective_optimal f*" (the last two lines are optional here).
// Not for the control loop: these functions allocate and do I/O.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace pnmpc::qp {

/// A QP as stored in a `.qp` file: min 1/2 x'Hx + g'x + c, lbA <= A x <= ubA, lb <= x <= ub.
struct QpData {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::MatrixXd A;
  Eigen::VectorXd lbA, ubA, lb, ub;
  double objective_constant = 0.0;
  double objective_optimal = std::numeric_limits<double>::quiet_NaN();  ///< NaN when absent
};

namespace detail {

class QpTokenReader {
 public:
  QpTokenReader(const std::string& path, std::string text) : path_(path), text_(std::move(text)) {}

  bool next(std::string* tok) {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    *tok = text_.substr(start, pos_ - start);
    ++count_;
    return true;
  }

  bool number(double* out, const char* what, std::string* error) {
    std::string tok;
    if (!next(&tok)) return fail(error, "unexpected end of file, expected " + std::string(what));
    const char* b = tok.c_str();
    char* e = nullptr;
    errno = 0;
    const double v = std::strtod(b, &e);
    if (e == b || *e != '\0' || std::isnan(v)) {
      return fail(error, "token '" + tok + "' is not a number (expected " + what + ")");
    }
    *out = v;
    return true;
  }

  bool integer(int* out, const char* what, std::string* error) {
    std::string tok;
    if (!next(&tok)) return fail(error, "unexpected end of file, expected " + std::string(what));
    const char* b = tok.c_str();
    char* e = nullptr;
    const long v = std::strtol(b, &e, 10);
    if (e == b || *e != '\0' || v < 0 || v > 100000000) {
      return fail(error, "token '" + tok + "' is not a valid " + what);
    }
    *out = static_cast<int>(v);
    return true;
  }

  bool fail(std::string* error, const std::string& msg) const {
    if (error) {
      *error =
          path_ + ":" + std::to_string(line_) + ": token " + std::to_string(count_) + ": " + msg;
    }
    return false;
  }

 private:
  std::string path_;
  std::string text_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int count_ = 0;
};

inline bool readBlock(QpTokenReader& rd, double* data, long count, const char* what,
                      std::string* error) {
  for (long i = 0; i < count; ++i) {
    if (!rd.number(data + i, what, error)) return false;
  }
  return true;
}

// H = H' up to 1e-12 max(1, |H|) in the Frobenius norm, the norm taken over the finite entries
// (scaled by the largest, so that no square overflows); a non-finite entry must be mirrored
// exactly (inf - inf would make any tolerance meaningless).
inline bool symmetric(const Eigen::MatrixXd& H) {
  double big = 1;
  for (Eigen::Index k = 0; k < H.size(); ++k) {
    const double a = std::abs(H.data()[k]);
    if (std::isfinite(a) && a > big) big = a;
  }
  double diff2 = 0, norm2 = 0;  // of H / big
  for (Eigen::Index j = 0; j < H.cols(); ++j) {
    for (Eigen::Index i = 0; i < H.rows(); ++i) {
      const double a = H(i, j), b = H(j, i);
      if (std::isfinite(a)) norm2 += (a / big) * (a / big);
      if (a == b) continue;
      if (!std::isfinite(a) || !std::isfinite(b)) return false;
      const double d = a / big - b / big;
      diff2 += d * d;
    }
  }
  return std::sqrt(diff2) <= 1e-12 * std::max(1.0 / big, std::sqrt(norm2));
}

inline std::string formatDouble(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  char buf[40];
  for (int prec = 1; prec <= 17; ++prec) {  // shortest string that reads back exactly
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

/// The whole content of a file; false (with "PATH: cannot open file") when it cannot be read.
inline bool readWholeFile(const std::string& path, std::string& text, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = path + ": cannot open file";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  text = ss.str();
  return true;
}

}  // namespace detail

/// Parses the text of a `.qp` file; `name` stands for the file in error messages. On failure
/// returns false and, if `error` is given, names the line, the token number and the offending
/// token. The sizes in the header are checked against the length of the text before anything is
/// allocated, so a corrupt header cannot ask for more memory than the file could fill.
inline bool parseQp(const std::string& text, const std::string& name, QpData& out,
                    std::string* error) {
  detail::QpTokenReader rd(name, text);
  int n = 0, m = 0;
  if (!rd.integer(&n, "variable count n", error) || !rd.integer(&m, "row count m", error)) {
    return false;
  }
  if (n < 1) return rd.fail(error, "n must be at least 1");
  // n n + n + m n + 2 m + 2 n numbers follow, each of at least one character and a separator.
  // When the text is too short for them, the same reads run without storage: they stop at the
  // first bad token or at the end of the text with the usual message, and nothing of the size
  // the header asks for is allocated.
  const long long numbers = static_cast<long long>(n) * (n + m + 3) + 2LL * m;
  if (numbers > static_cast<long long>(text.size() / 2 + 1)) {
    const std::pair<long long, const char*> blocks[] = {
        {static_cast<long long>(n) * n, "an entry of H"},
        {n, "an entry of g"},
        {static_cast<long long>(m) * n, "an entry of A"},
        {m, "an entry of lbA"},
        {m, "an entry of ubA"},
        {n, "an entry of lb"},
        {n, "an entry of ub"}};
    double ignored = 0;
    for (const auto& block : blocks) {
      for (long long i = 0; i < block.first; ++i) {
        if (!rd.number(&ignored, block.second, error)) return false;
      }
    }
    return rd.fail(error, "the file is too short for n = " + std::to_string(n) +
                              " and m = " + std::to_string(m));  // not reached
  }
  QpData d;
  d.H.resize(n, n);
  d.g.resize(n);
  d.A.resize(m, n);
  d.lbA.resize(m);
  d.ubA.resize(m);
  d.lb.resize(n);
  d.ub.resize(n);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Hr(n, n), Ar(m, n);
  if (!detail::readBlock(rd, Hr.data(), long(n) * n, "an entry of H", error) ||
      !detail::readBlock(rd, d.g.data(), n, "an entry of g", error) ||
      !detail::readBlock(rd, Ar.data(), long(m) * n, "an entry of A", error) ||
      !detail::readBlock(rd, d.lbA.data(), m, "an entry of lbA", error) ||
      !detail::readBlock(rd, d.ubA.data(), m, "an entry of ubA", error) ||
      !detail::readBlock(rd, d.lb.data(), n, "an entry of lb", error) ||
      !detail::readBlock(rd, d.ub.data(), n, "an entry of ub", error)) {
    return false;
  }
  d.H = Hr;
  d.A = Ar;
  std::string tok;
  while (rd.next(&tok)) {
    if (tok == "objective_constant") {
      if (!rd.number(&d.objective_constant, "the objective constant", error)) return false;
    } else if (tok == "objective_optimal") {
      if (!rd.number(&d.objective_optimal, "the optimal objective", error)) return false;
    } else {
      return rd.fail(error, "unexpected token '" + tok + "' after the bounds");
    }
  }
  if (!detail::symmetric(d.H)) return rd.fail(error, "H is not symmetric");
  out = std::move(d);
  return true;
}

/// Reads a `.qp` file. On failure returns false and, if `error` is given, names the file, the
/// line, the token number and the offending token.
inline bool readQp(const std::string& path, QpData& out, std::string* error) {
  std::string text;
  return detail::readWholeFile(path, text, error) && parseQp(text, path, out, error);
}

/// Writes a QP so that readQp() gives back the same doubles (shortest round-trip formatting).
template <typename DH, typename Dg, typename DA, typename Dlb, typename Dub, typename DlbA,
          typename DubA>
bool writeQp(const std::string& path, const Eigen::MatrixBase<DH>& H,
             const Eigen::MatrixBase<Dg>& g, const Eigen::MatrixBase<DA>& A,
             const Eigen::MatrixBase<Dlb>& lb, const Eigen::MatrixBase<Dub>& ub,
             const Eigen::MatrixBase<DlbA>& lbA, const Eigen::MatrixBase<DubA>& ubA,
             std::string* error, double objective_constant = 0.0,
             double objective_optimal = std::numeric_limits<double>::quiet_NaN()) {
  const long n = H.rows(), m = A.rows();
  if (H.cols() != n || g.size() != n || (m > 0 && A.cols() != n) || lb.size() != n ||
      ub.size() != n || lbA.size() != m || ubA.size() != m) {
    if (error) *error = path + ": inconsistent sizes";
    return false;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    if (error) *error = path + ": cannot open for writing";
    return false;
  }
  auto line = [&](auto&& row) {
    for (long i = 0; i < row.size(); ++i) {
      if (i) out << ' ';
      out << detail::formatDouble(double(row(i)));
    }
    out << '\n';
  };
  out << n << ' ' << m << '\n';
  for (long i = 0; i < n; ++i) line(H.row(i));
  line(g.transpose());
  for (long i = 0; i < m; ++i) line(A.row(i));
  line(lbA.transpose());
  line(ubA.transpose());
  line(lb.transpose());
  line(ub.transpose());
  out << "objective_constant " << detail::formatDouble(objective_constant) << '\n';
  if (!std::isnan(objective_optimal)) {
    out << "objective_optimal " << detail::formatDouble(objective_optimal) << '\n';
  }
  out.close();
  if (!out) {
    if (error) *error = path + ": write failed";
    return false;
  }
  return true;
}

inline bool writeQp(const std::string& path, const QpData& d, std::string* error) {
  return writeQp(path, d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA, error, d.objective_constant,
                 d.objective_optimal);
}

}  // namespace pnmpc::qp
