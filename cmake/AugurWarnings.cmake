# Strict warnings for the project's own targets (never applied to generated or third-party code).
function(augur_strict_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # Only the fuzz preset builds with clang: core carries GCC-only `#pragma GCC optimize`
    # lines (clang gets -ffp-contract=off from core/CMakeLists.txt instead).
    target_compile_options(${target} PRIVATE -Wno-unknown-pragmas)
  endif()
endfunction()
