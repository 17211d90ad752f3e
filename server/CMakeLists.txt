# augurd and its libraries (the daemon engineer extends this file).
add_subdirectory(registry)
