#include <rotkit/errors.hpp>
#include <rotkit/errors.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/errors.hpp") {
  try {
    throw rotkit::invalid_input("f: bad");
  } catch (const std::invalid_argument& e) {
    return std::string(e.what()) == "rotkit: f: bad";
  }
}
