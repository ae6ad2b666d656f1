// parallel_rows: every row once, and, when rows throw, the lowest row's exception, as a serial
// loop gives it, whatever the threads' scheduling (a damaged file's message names one chunk).
#include "multirig/base/parallel_rows.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace multirig {
namespace {

TEST(ParallelRows, RunsEveryRowOnce) {
    std::vector<std::atomic<int>> seen(1000);
    parallel_rows(0, 1000, 2, [&](int y) { ++seen[size_t(y)]; });
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
}

TEST(ParallelRows, TheLowestFailingRowsErrorIsRethrown) {
    // Rows from 300 on throw; the low ones are slow, so that a high row would throw first.
    for (int round = 0; round < 20; ++round) {
        try {
            parallel_rows(0, 2000, 2, [](int y) {
                if (y < 300) {
                    volatile double x = 0;
                    for (int i = 0; i < 2000; ++i) x = x + i;
                    return;
                }
                throw std::runtime_error(std::to_string(y));
            });
            FAIL() << "nothing was thrown";
        } catch (const std::runtime_error& e) {
            EXPECT_EQ(std::string(e.what()), "300") << "round " << round;
        }
    }
}

}  // namespace
}  // namespace multirig
