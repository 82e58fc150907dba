// The small Maros-Meszaros problems in ../shared/qp (not written by us), with their published
// optima: counts those solved to 1e-6 relative objective error, prints the table, and asserts
// that no problem gets a wrong Optimal, that every PD problem is solved and that at least 24 of
// the 27 PSD ones are.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/qp/qp_io.hpp"

namespace pnmpc::qp {
namespace {

// name -> Hessian class (PD, PSD, INDEF) from index.tsv.
std::map<std::string, std::string> readIndex(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::ifstream in(dir + "/index.tsv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> f;
    std::string tok;
    while (std::getline(ss, tok, '\t')) f.push_back(tok);
    if (f.size() > 8) out[f[0]] = f[8];
  }
  return out;
}

TEST(QpMarosMeszaros, SolvesThePdAndMostPsdProblemsAndNeverLies) {
  const std::string dir = std::string(PNMPC_SHARED_DIR) + "/qp";
  const std::map<std::string, std::string> index = readIndex(dir);
  if (index.empty()) GTEST_SKIP() << "Maros-Meszaros set not found in " << dir;
  std::map<std::string, int> solved, total;
  int wrong_optimal = 0;
  std::printf("%-10s %-5s %-16s %16s %16s %9s %6s %10s\n", "name", "H", "status", "objective",
              "reference", "rel_err", "iter", "time_us");
  for (const auto& [name, cls] : index) {
    QpData d;
    std::string error;
    ASSERT_TRUE(readQp(dir + "/" + name + ".qp", d, &error)) << error;
    QpSettings settings;
    settings.max_iterations = 20000;
    ActiveSetQp<> s(int(d.H.rows()), int(d.A.rows()), settings);
    const QpStatus st = s.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA);
    const double f = s.info().objective + d.objective_constant;
    const double rel =
        std::abs(f - d.objective_optimal) / std::max(1.0, std::abs(d.objective_optimal));
    const bool ok = st == QpStatus::Optimal && rel <= 1e-6;
    if (st == QpStatus::Optimal && !ok) ++wrong_optimal;
    ++total[cls];
    if (ok) ++solved[cls];
    std::printf("%-10s %-5s %-16s %16.8e %16.8e %9.1e %6d %10.1f\n", name.c_str(), cls.c_str(),
                toString(st), f, d.objective_optimal, rel, s.info().iterations,
                s.info().solve_time_us);
    EXPECT_TRUE(ok || st != QpStatus::Optimal) << name << ": Optimal with error " << rel;
  }
  for (const auto& [cls, n] : total) {
    std::printf("Maros-Meszaros %s: %d of %d solved to 1e-6\n", cls.c_str(), solved[cls], n);
  }
  EXPECT_EQ(wrong_optimal, 0);
  EXPECT_EQ(solved["PD"], total["PD"]);
  EXPECT_GE(solved["PSD"], 24);
}

}  // namespace
}  // namespace pnmpc::qp
