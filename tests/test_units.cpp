#include <gtest/gtest.h>

#include "cli/units.h"

using namespace ppmcl;

TEST(Units, Counts) {
    EXPECT_EQ(parseCount("10M"), 10'000'000u);
    EXPECT_EQ(parseCount("1.5k"), 1500u);
    EXPECT_EQ(parseCount("2G"), 2'000'000'000u);
    EXPECT_EQ(parseCount("12345"), 12345u);
    EXPECT_FALSE(parseCount("-3"));
    EXPECT_FALSE(parseCount("1.5"));
    EXPECT_FALSE(parseCount("10X"));
    EXPECT_FALSE(parseCount("M"));
    EXPECT_FALSE(parseCount("10MM"));
    EXPECT_FALSE(parseCount(""));
}

TEST(Units, Durations) {
    EXPECT_DOUBLE_EQ(*parseDuration("30s"), 30);
    EXPECT_DOUBLE_EQ(*parseDuration("2m"), 120);
    EXPECT_DOUBLE_EQ(*parseDuration("1.5h"), 5400);
    EXPECT_DOUBLE_EQ(*parseDuration("90"), 90);
    EXPECT_FALSE(parseDuration("soon"));
    EXPECT_FALSE(parseDuration("-1s"));
}
