// What the benchmark programs share: their [runs] [size] [spp] arguments and the median.
#pragma once

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace tressel::bench {

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Args {
  int runs, size, spp;
};

/// Reads argv[1..3] as runs, image size and spp over the given defaults; false (after
/// printing the usage line) if any is out of range.
inline bool parse_args(int argc, char** argv, const char* name, const char* extra, Args* a) {
  if (argc > 1) a->runs = std::atoi(argv[1]);
  if (argc > 2) a->size = std::atoi(argv[2]);
  if (argc > 3) a->spp = std::atoi(argv[3]);
  if (a->runs < 1 || a->size < 16 || a->spp < 1) {
    std::fprintf(stderr, "usage: %s [runs>=1] [size>=16] [spp>=1]%s\n", name, extra);
    return false;
  }
  return true;
}

}  // namespace tressel::bench
