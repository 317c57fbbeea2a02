#include "grasp/session/counters.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace grasp::session {
namespace {

struct DemoStats {
  std::uint64_t first = 0;
  std::uint64_t second = 0;
  std::array<std::uint64_t, 4> by_code{};
  std::uint64_t last = 0;
};

TEST(CounterSet, EachFieldCountsIntoItsOwnSlotOfTheSnapshot) {
  CounterSet<DemoStats> c;
  c.add(&DemoStats::first);
  c.add(&DemoStats::second, 5);
  c.add(&DemoStats::last, 2);
  c.sub(&DemoStats::last);
  c.add(&DemoStats::by_code, 2, 3);
  c.add(&DemoStats::by_code, 4);  // out of range: ignored
  const DemoStats s = c.snapshot();
  EXPECT_EQ(s.first, 1u);
  EXPECT_EQ(s.second, 5u);
  EXPECT_EQ(s.last, 1u);
  EXPECT_EQ(s.by_code, (std::array<std::uint64_t, 4>{0, 0, 3, 0}));
  EXPECT_EQ(c.load(&DemoStats::second), 5u);
}

}  // namespace
}  // namespace grasp::session
