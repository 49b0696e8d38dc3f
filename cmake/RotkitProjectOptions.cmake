# Compile options for rotkit's own targets (tests, benchmarks, examples,
# fuzzers) — never for the exported libraries, which carry no options.

set(ROTKIT_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wconversion -Werror)

set(ROTKIT_SANITIZER_FLAGS)
if(ROTKIT_SANITIZE)
  set(ROTKIT_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC's -Wmaybe-uninitialized is unreliable under sanitizer instrumentation
    # (GCC's manual says so) and fires inside libstdc++'s <regex>, which
    # Catch2 includes. The release build keeps it as an error.
    list(APPEND ROTKIT_WARNING_FLAGS -Wno-maybe-uninitialized)
  endif()
endif()

# rotkit_project_target(<target>): warnings as errors and, with
# ROTKIT_SANITIZE, AddressSanitizer + UBSan.
function(rotkit_project_target target)
  target_compile_options(${target} PRIVATE ${ROTKIT_WARNING_FLAGS} ${ROTKIT_SANITIZER_FLAGS})
  if(ROTKIT_SANITIZER_FLAGS)
    target_link_options(${target} PRIVATE ${ROTKIT_SANITIZER_FLAGS})
  endif()
endfunction()
