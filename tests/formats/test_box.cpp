// Box: minimum image and wrapping on a non-cubic periodic box.
#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "formats/box.hpp"

using jamlines::Box;

TEST(Box, VolumeAndEdges) {
  const Box b({2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(b.volume(), 24.0);
  EXPECT_TRUE(b.valid());
  EXPECT_FALSE(Box().valid());
}

TEST(Box, RejectsBadEdges) {
  EXPECT_THROW(Box({0.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(Box({1.0, -1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(Box({1.0, 1.0, std::numeric_limits<double>::quiet_NaN()}), std::invalid_argument);
}

TEST(Box, MinimumImageIsShortest) {
  const Box b({2.0, 3.0, 4.0});
  const auto d = b.minimum_image({1.9, -2.9, 2.1});
  EXPECT_NEAR(d[0], -0.1, 1e-15);
  EXPECT_NEAR(d[1], 0.1, 1e-15);
  EXPECT_NEAR(d[2], -1.9, 1e-15);
}

TEST(Box, WrapIntoHalfOpenInterval) {
  const Box b({2.0, 3.0, 4.0});
  const auto x = b.wrap({-0.5, 7.0, 4.0});
  EXPECT_NEAR(x[0], 1.5, 1e-15);
  EXPECT_NEAR(x[1], 1.0, 1e-15);
  EXPECT_EQ(x[2], 0.0);
  // A tiny negative coordinate must not wrap to exactly L.
  const auto y = b.wrap({-1e-18, 0.0, 0.0});
  EXPECT_LT(y[0], 2.0);
  EXPECT_GE(y[0], 0.0);
}
