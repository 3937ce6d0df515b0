// The main() of the test programs that run as heatgeo's own programs do:
// with the process-wide threading set-up (heatgeo/process_init.h) first.
#include <gtest/gtest.h>

#include "heatgeo/process_init.h"

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
