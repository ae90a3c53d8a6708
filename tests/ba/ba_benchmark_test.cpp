// The BA benchmark (`fslam bench ba`, ba_benchmark.h): it times both implementations on a small graph, on dense and
// on sparse flow weights (the classical source's case), and names a bad option.
#include "fslam/ba/ba_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "fslam/util/check.h"

namespace fslam::ba {
namespace {

TEST(BaBenchmark, TimesBothImplementationsOnDenseAndSparseWeights) {
  for (const double fraction : {1.0, 0.2}) {
    BaBenchOptions options;
    options.keyframes = {4};
    options.height = 8;
    options.width = 10;
    options.repeats = 1;
    options.weighted_fraction = fraction;
    const std::vector<BaBenchRow> rows = run_ba_benchmark(options);
    ASSERT_EQ(rows.size(), 2u);
    for (const BaBenchRow& row : rows) {
      EXPECT_EQ(row.keyframes, 4);
      EXPECT_EQ(row.edges, 12);  // up to 3 predecessors, both ways: (1 + 2 + 3) · 2; no long-range pair below 9
      EXPECT_TRUE(std::isfinite(row.ms_per_step) && row.ms_per_step > 0) << row.implementation;
    }
    const std::string table = ba_benchmark_markdown(rows, options);
    EXPECT_EQ(table.find("20 % of the pixels weighted") != std::string::npos, fraction < 1.0) << table;
  }
}

TEST(BaBenchmark, NamesAWeightedFractionOutsideZeroToOne) {
  for (const double fraction : {0.0, -0.5, 1.5, std::nan("")}) {
    BaBenchOptions options;
    options.weighted_fraction = fraction;
    try {
      options.check();
      ADD_FAILURE() << "accepted --weighted-fraction " << fraction;
    } catch (const fslam::Error& e) {
      EXPECT_NE(std::string(e.what()).find("--weighted-fraction"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace fslam::ba
