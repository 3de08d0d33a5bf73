#include <gtest/gtest.h>
TEST(Vo, Placeholder) {}
