# A user's program on the installed C++ library of nnsmc-pin: find_package(nnsmc_pin) and link
# nnsmc_pin::kernel, nothing else (see README.md).
cmake_minimum_required(VERSION 3.18)
project(controller_loop LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)  # Eigen without optimization is slow
endif()

find_package(nnsmc_pin CONFIG REQUIRED)  # -Dnnsmc_pin_DIR="$(python -m nnsmc_pin --cmake-dir)"

add_executable(controller_loop main.cpp)
target_link_libraries(controller_loop PRIVATE nnsmc_pin::kernel)
