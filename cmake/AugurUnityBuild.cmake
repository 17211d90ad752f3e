# AugurUnityBuild: augur_unity_build(target) compiles a target's sources in batches of eight
# (CMake's UNITY_BUILD), when AUGUR_UNITY_BUILD is on (the default).
#
# Why: most of the cost of a source file above core is not its own code but what its headers
# make every file compile again: CLI11's validator objects (about 10 CPU-s per file), the
# nlohmann-json and gtest templates. A batch compiles them once. A developer who rebuilds one
# file often can switch it off (-DAUGUR_UNITY_BUILD=OFF).
#
# Sources of one target share a batch, so file-local names (an anonymous namespace, static
# functions) must not repeat within a target: share such a helper instead of copying it.
option(AUGUR_UNITY_BUILD "Compile the larger targets in unity batches (a cheaper full build)" ON)

function(augur_unity_build target)
  if(NOT AUGUR_UNITY_BUILD)
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # In a batch every source is an included file, so GCC takes a class of a .cpp with a member
    # of that file's anonymous namespace for a header type that leaks it: not so here.
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-subobject-linkage>)
  endif()
endfunction()
