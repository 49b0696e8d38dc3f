#pragma once
// Each generated one-include translation unit registers the header it
// compiled on its own; test_headers.cpp checks that all of them did.

#include <string>
#include <vector>

namespace rotkit_test {

inline std::vector<std::string>& compiled_headers() {
  static std::vector<std::string> names;
  return names;
}

struct RegisterHeader {
  explicit RegisterHeader(const char* name) { compiled_headers().emplace_back(name); }
};

}  // namespace rotkit_test
