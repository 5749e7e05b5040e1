#include <gtest/gtest.h>
#include "kneectl/core.hpp"
TEST(Smoke, Builds) { kneectl::KneePlant<double> p({}); EXPECT_GT(p.params().shank.mass_kg, 0.0); }
