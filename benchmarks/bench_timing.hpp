// Clocks shared by the benchmarks.
#pragma once

#include <time.h>

namespace pnmpc::bench {

/// CPU time of this thread [µs]: unlike the wall clock it does not count the time slices the
/// scheduler gave to other processes (the benchmark machine is shared).
inline double threadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e6 + double(ts.tv_nsec) * 1e-3;
}

}  // namespace pnmpc::bench
