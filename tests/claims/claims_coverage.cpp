// Prints the coverage of the evaluator's 95 % interval of a difference over
// N synthetic experiments for several numbers of training seeds (not a test:
// a measurement). Usage: claims_coverage [N=400] [RESAMPLES=1000]
#include <cstdio>
#include <cstdlib>

#include "coverage.h"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 400;
  const int resamples = argc > 2 ? std::atoi(argv[2]) : 1000;
  for (int seeds : {1, 2, 3, 5, 10, 20, 40}) {
    int covered = 0;
    for (int i = 0; i < n; ++i) covered += claims_test::covers(i, seeds, resamples);
    std::printf("seeds %2d: %d of %d covered (%.1f %%)\n", seeds, covered, n, 100.0 * covered / n);
  }
}
