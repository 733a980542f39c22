# The C++ programs tests/test_installed_cpp.py builds against the INSTALLED package, in one build:
# the example a user copies (examples/controller_loop) and the allocation check.
cmake_minimum_required(VERSION 3.18)
project(nnsmc_pin_installed_checks LANGUAGES CXX)

add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/../../examples/controller_loop" controller_loop)
add_subdirectory(allocation_check)
