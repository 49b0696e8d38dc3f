// rotkit::invalid_input: type, prefix and message.

#include <rotkit/errors.hpp>

#include <stdexcept>

#include "support/catch.hpp"

TEST_CASE("invalid_input is an invalid_argument with a prefixed message", "[errors]") {
  try {
    throw rotkit::invalid_input("f: bad thing");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()) == "rotkit: f: bad thing");
  }
  CHECK_THROWS_AS(throw rotkit::invalid_input("x"), std::invalid_argument);
}
