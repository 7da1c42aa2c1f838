#include <gtest/gtest.h>
#include "claims/claims.h"
TEST(Stats, Mean) { EXPECT_EQ(claims::mean({1, 2, 3}), 2); }
