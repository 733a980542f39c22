# The allocation check: ControllerStep::step under a malloc-counting executable (main.cpp).
cmake_minimum_required(VERSION 3.18)
project(allocation_check LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(nnsmc_pin CONFIG REQUIRED)

add_executable(allocation_check main.cpp)
target_link_libraries(allocation_check PRIVATE nnsmc_pin::kernel)
# The replaced malloc, free, ... of main.cpp are the process's: exported, every library's calls
# (libnnsmc_kernel.so, Pinocchio, libstdc++) reach them.
set_target_properties(allocation_check PROPERTIES ENABLE_EXPORTS ON)
