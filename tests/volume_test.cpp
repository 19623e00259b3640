#include <gtest/gtest.h>
#include "host/volume.h"
TEST(Volume, Placeholder) { EXPECT_EQ(1, 1); }
