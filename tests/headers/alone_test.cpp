// The one test case of each header-alone executable (see alone.hpp).

#include "headers/alone.hpp"
#include "support/catch.hpp"

TEST_CASE("included alone, the header compiles, links and runs", "[headers]") {
  INFO("header: " << rotkit_test::header_alone_name());
  CHECK(rotkit_test::header_alone_use());
}
