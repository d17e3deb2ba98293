#include "servotune/sdk/status.h"

#include <gtest/gtest.h>

namespace servotune {
namespace {

TEST(Status, FieldPrefixBuildsAPath) {
  Status s = InvalidArgument("freq_hz[17]", "12.5 is not greater than the previous 12.5");
  EXPECT_EQ(s.WithFieldPrefix("plant").field(), "plant.freq_hz[17]");
  EXPECT_EQ(s.WithFieldPrefix("plant").ToString(),
            "invalid_argument: plant.freq_hz[17]: 12.5 is not greater than the previous 12.5");
  EXPECT_EQ(InvalidArgument("[3]", "bad").WithFieldPrefix("cases").field(), "cases[3]");
  EXPECT_TRUE(Status::Ok().WithFieldPrefix("x").field().empty());
}

}  // namespace
}  // namespace servotune
