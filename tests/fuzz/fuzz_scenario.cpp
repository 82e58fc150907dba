// Fuzz target: bytes -> YAML text given to pnmpc::sim::parseScenario. Oracle: no crash, no
// undefined behaviour, no leak; a rejected scenario is a pnmpc::sim::ScenarioError whose message
// starts with the file name and names a field. Any other exception escaping is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "pnmpc/sim/scenario_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const pnmpc::sim::Scenario s = pnmpc::sim::parseScenario(text, "fuzz.yaml");
    (void)s;
  } catch (const pnmpc::sim::ScenarioError& e) {
    const std::string what = e.what();
    if (what.rfind("fuzz.yaml", 0) != 0 || e.field().empty()) {
      std::fprintf(stderr, "fuzz_scenario finding: malformed ScenarioError '%s' (field '%s')\n",
                   what.c_str(), e.field().c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_scenario finding: %s escaped: %s\n", typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz_scenario finding: a non-std exception escaped\n");
    std::abort();
  }
  return 0;
}
