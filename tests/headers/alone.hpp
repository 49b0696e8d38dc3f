#pragma once
// The test of every header-alone executable (tests/CMakeLists.txt): each
// alone/<header>.cpp includes one public header and then this file, and gives
// ROTKIT_HEADER_ALONE a body that calls into the header and says whether the
// calls gave what they should. Each is linked into an executable of its own,
// so a template the header uses but does not define fails to link there (one
// executable for all would find it in another header's object file). This
// file includes nothing, so that it cannot supply what a header misses.

namespace rotkit_test {

/// The header this executable stands for.
const char* header_alone_name();
/// Calls into the header; true when they gave what they should.
bool header_alone_use();

}  // namespace rotkit_test

#define ROTKIT_HEADER_ALONE(name)                                   \
  const char* rotkit_test::header_alone_name() { return name; }     \
  bool rotkit_test::header_alone_use()
