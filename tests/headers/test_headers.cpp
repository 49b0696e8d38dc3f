// Every public header compiles on its own (one generated translation unit
// per header, each including only that header first).

#include <algorithm>
#include <string>

#include "headers/registry.hpp"
#include "support/catch.hpp"

TEST_CASE("every public header compiles on its own", "[headers]") {
  auto names = rotkit_test::compiled_headers();
  std::sort(names.begin(), names.end());
  std::string list;
  for (const auto& n : names) list += n + " ";
  INFO("compiled alone: " << list);
  CHECK(names.size() == ROTKIT_PUBLIC_HEADER_COUNT);
  CHECK(std::adjacent_find(names.begin(), names.end()) == names.end());
}
