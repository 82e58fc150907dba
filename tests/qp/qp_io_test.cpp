// writeQp/readQp round trip (bit-exact doubles, infinities) and parse errors that name the file
// and the offending token.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/qp/qp_io.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

std::string tempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/pnmpc_qp_io_" + name;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(QpIo, WriteThenReadGivesBackTheSameDoublesAndSolution) {
  std::mt19937 rng(81);
  for (int t = 0; t < 20; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 3 + t, 2 * t, 0.5);
    const std::string path = tempPath("roundtrip.qp");
    std::string error;
    ASSERT_TRUE(writeQp(path, q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA, &error, 1.5)) << error;
    QpData d;
    ASSERT_TRUE(readQp(path, d, &error)) << error;
    EXPECT_EQ(d.H, q.H);
    EXPECT_EQ(d.g, q.h);
    EXPECT_EQ(d.A, q.A);
    EXPECT_EQ(d.lb, q.lb);  // includes +-inf
    EXPECT_EQ(d.ub, q.ub);
    EXPECT_EQ(d.lbA, q.lbA);
    EXPECT_EQ(d.ubA, q.ubA);
    EXPECT_EQ(d.objective_constant, 1.5);
    EXPECT_TRUE(std::isnan(d.objective_optimal));
    ActiveSetQp<> a(int(q.H.rows()), int(q.A.rows())), b(int(q.H.rows()), int(q.A.rows()));
    ASSERT_EQ(a.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    ASSERT_EQ(b.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA), QpStatus::Optimal);
    EXPECT_EQ(a.primal(), b.primal());
    std::remove(path.c_str());
  }
}

TEST(QpIo, ReadsTheSharedFormat) {
  const std::string path = std::string(PNMPC_SHARED_DIR) + "/qp/HS21.qp";
  QpData d;
  std::string error;
  if (!std::ifstream(path)) GTEST_SKIP() << "shared QP folder not found: " << path;
  ASSERT_TRUE(readQp(path, d, &error)) << error;
  EXPECT_EQ(d.H.rows(), 2);
  EXPECT_EQ(d.A.rows(), 1);
  EXPECT_EQ(d.ubA(0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(d.objective_constant, -100.0);
  EXPECT_EQ(d.objective_optimal, -99.96);
}

TEST(QpIo, ParseErrorsNameTheFileAndTheToken) {
  const std::string path = tempPath("bad.qp");
  std::string error;
  QpData d;
  writeText(path, "2 1\n1 0\n0 1\n0 0\n1 abc\n0\n1\n-1 -1\n1 1\n");
  EXPECT_FALSE(readQp(path, d, &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("'abc'"), std::string::npos) << error;
  EXPECT_NE(error.find("A"), std::string::npos) << error;

  writeText(path, "2 1\n1 0\n0 1\n0 0\n1 1\n0\n");  // truncated
  EXPECT_FALSE(readQp(path, d, &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("end of file"), std::string::npos) << error;

  writeText(path, "two 1\n");
  EXPECT_FALSE(readQp(path, d, &error));
  EXPECT_NE(error.find("'two'"), std::string::npos) << error;

  writeText(path, "1 0\n1\n0\n\n\n-1\n1\nobjective_constant 0\nbogus 3\n");
  EXPECT_FALSE(readQp(path, d, &error));
  EXPECT_NE(error.find("'bogus'"), std::string::npos) << error;

  writeText(path, "1 0\n1\n0\n\n\n-1\n1\n");  // m = 0 and no trailer: valid
  EXPECT_TRUE(readQp(path, d, &error)) << error;
  EXPECT_EQ(d.A.rows(), 0);

  EXPECT_FALSE(readQp(tempPath("does_not_exist.qp"), d, &error));
  EXPECT_NE(error.find("does_not_exist.qp"), std::string::npos) << error;
  std::remove(path.c_str());
}

// Found by tests/fuzz/fuzz_qp_file: a header such as "3 99999290" made the reader allocate
// gigabytes before it found that the file ends; the sizes are now checked against the text first
// (the message is the usual one of a truncated file).
TEST(QpIo, AHeaderLargerThanTheFileIsRejectedBeforeAllocating) {
  QpData d;
  std::string error;
  EXPECT_FALSE(parseQp("3 99999290\n\n", "huge.qp", d, &error));
  EXPECT_NE(error.find("huge.qp"), std::string::npos) << error;
  EXPECT_NE(error.find("end of file, expected an entry of H"), std::string::npos) << error;
  EXPECT_FALSE(parseQp("100000000 100000000\n1 2 3\n", "huge.qp", d, &error));
  EXPECT_NE(error.find("end of file"), std::string::npos) << error;
  EXPECT_FALSE(parseQp("100000000 1\n1 2 oops\n", "huge.qp", d, &error));
  EXPECT_NE(error.find("'oops'"), std::string::npos) << error;
  // The smallest complete file of its header still parses.
  EXPECT_TRUE(parseQp("1 1\n1\n0\n1\n0\n1\n0\n1", "tight.qp", d, &error)) << error;
  EXPECT_EQ(d.A.rows(), 1);
}

// Found by tests/fuzz/fuzz_qp_file: the symmetry check compared norms, and inf - inf = NaN made any
// H with an infinite entry pass it; a non-finite entry must now be mirrored exactly.
TEST(QpIo, AnAsymmetricHWithAnInfiniteEntryIsRejected) {
  QpData d;
  std::string error;
  EXPECT_FALSE(parseQp("2 0\n1 inf\n0 1\n0 0\n\n\n0 0\n1 1\n", "inf.qp", d, &error));
  EXPECT_NE(error.find("not symmetric"), std::string::npos) << error;
  EXPECT_FALSE(parseQp("2 0\n1e200 1e200\n-1e200 1\n0 0\n\n\n0 0\n1 1\n", "big.qp", d, &error));
  EXPECT_NE(error.find("not symmetric"), std::string::npos) << error;
  EXPECT_TRUE(parseQp("2 0\n1 inf\ninf 1\n0 0\n\n\n0 0\n1 1\n", "sym.qp", d, &error)) << error;
  // Round-off asymmetry within 1e-12 |H| is accepted, as before.
  EXPECT_TRUE(parseQp("2 0\n1e6 1\n1.0000000001 1\n0 0\n\n\n0 0\n1 1\n", "r.qp", d, &error))
      << error;
}

}  // namespace
}  // namespace pnmpc::qp
