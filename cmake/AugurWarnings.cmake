# Strict warnings for the project's own targets (never applied to generated or third-party code).
function(augur_strict_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()
