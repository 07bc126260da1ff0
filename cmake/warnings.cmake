# Warnings are errors for the project's own targets.
add_library(ugv_warnings INTERFACE)
target_compile_options(ugv_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference -Wimplicit-fallthrough
  -Werror)
