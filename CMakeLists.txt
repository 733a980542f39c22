cmake_minimum_required(VERSION 3.18...3.31)

project(nnsmc_pin LANGUAGES C CXX)

# -O3 -DNDEBUG is CMake's Release default for GCC/Clang. Do not add -march=native: it changes
# Eigen's alignment/vectorization ABI against the prebuilt libpinocchio_*.so of the pin wheel
# (crash seen in ~ModelTpl).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

# nanobind's CMake package lives inside the nanobind Python package.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT
  OUTPUT_STRIP_TRAILING_WHITESPACE
  COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# The pin wheel (and its cmeel-* dependencies: boost, eigen, urdfdom, coal, ...) installs headers,
# shared libraries and CMake configs under <site-packages>/cmeel.prefix. `python -m cmeel cmake`
# prints that prefix (os.pathsep-separated if several site dirs carry one).
# (stderr is captured: cmeel prints "argcomplete is not available" there on every call.)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE _cmeel_prefixes
  OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_VARIABLE _cmeel_stderr
  RESULT_VARIABLE _cmeel_result)
if(NOT _cmeel_result EQUAL 0 OR _cmeel_prefixes STREQUAL "")
  message(FATAL_ERROR "`${Python_EXECUTABLE} -m cmeel cmake` failed (${_cmeel_result}), "
                      "is pin installed in the build environment?\n${_cmeel_stderr}")
endif()
string(REPLACE ":" ";" _cmeel_prefixes "${_cmeel_prefixes}")
list(PREPEND CMAKE_PREFIX_PATH ${_cmeel_prefixes})
message(STATUS "cmeel prefix path: ${_cmeel_prefixes}")

# Let pinocchio's find_dependency(Boost ...) use cmeel-boost's BoostConfig.cmake rather than CMake's
# FindBoost module (which warns about the unknown Boost 1.90 with CMake < 3.30).
set(CMAKE_FIND_PACKAGE_PREFER_CONFIG ON)
find_package(pinocchio CONFIG REQUIRED)
message(STATUS "Pinocchio ${pinocchio_VERSION} from ${pinocchio_DIR}")

# The build's memory (targets: one compiler at most 2 GB, the whole build 3 GB, on 2 cores). The
# three heaviest units, the model's text (Boost serialization) and the generator's two symbolic
# units (1.4-1.7 GB with GCC's smaller garbage-collection step, below), take turns in a pool of
# depth 1. The others (at most 1.1 GB each) run in a pool of one job per core but one, and no more
# than the free memory holds at 1.2 GB a job beside a heavy one: 2 compilers on 2 cores, where
# Ninja's default would run 4 (5 GB). Figures: benchmarks/bench_install.py. Pools need the Ninja
# generator, which scikit-build-core uses.
cmake_host_system_information(RESULT _cores QUERY NUMBER_OF_LOGICAL_CORES)
cmake_host_system_information(RESULT _free_mib QUERY AVAILABLE_PHYSICAL_MEMORY)
math(EXPR _light_jobs "${_cores} - 1")
math(EXPR _memory_jobs "(${_free_mib} - 1900) / 1200")
if(_memory_jobs LESS _light_jobs)
  set(_light_jobs ${_memory_jobs})
endif()
if(_light_jobs LESS 1)
  set(_light_jobs 1)
endif()
message(STATUS "Compile pools: 1 heavy job beside ${_light_jobs} light (${_cores} cores, ${_free_mib} MiB free)")
set_property(GLOBAL APPEND PROPERTY JOB_POOLS nnsmc_heavy=1 nnsmc_light=${_light_jobs})
set(CMAKE_JOB_POOL_COMPILE nnsmc_light)  # every target below, nanobind's own library included
function(nnsmc_heavy_units target)
  add_library(${target} OBJECT ${ARGN})
  target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src/cpp")
  target_link_libraries(${target} PRIVATE pinocchio::pinocchio_default)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                             VISIBILITY_INLINES_HIDDEN ON JOB_POOL_COMPILE nnsmc_heavy)
  target_compile_options(${target} PRIVATE -ffp-contract=off)  # as _core's (below)
endfunction()

# The kernel: one unit per family (the robot model's text (Boost serialization), its rigid-body
# terms, the control laws with their real-time step, the plants, the closed loop with its
# integrators, the record files) in one shared library, nnsmc_kernel, which a user's C++ links through the
# installed package config (nnsmc_pin::kernel, below) and the binding layer _core links too.
nnsmc_heavy_units(nnsmc_model_text src/cpp/model.cpp)
add_library(nnsmc_kernel SHARED src/cpp/dynamics.cpp src/cpp/controllers.cpp src/cpp/plants.cpp src/cpp/hydraulic_stepping.cpp
                               src/cpp/simulation.cpp src/cpp/record_file.cpp
                               src/cpp/plant_link.cpp src/cpp/udp_link.cpp src/cpp/plant_server.cpp src/cpp/loop.cpp
                               src/cpp/loop_log.cpp src/cpp/realtime_session.cpp)
add_library(nnsmc_pin::kernel ALIAS nnsmc_kernel)
target_include_directories(nnsmc_kernel PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src/cpp>"
                                               "$<INSTALL_INTERFACE:nnsmc_pin/include>")
target_link_libraries(nnsmc_kernel PUBLIC pinocchio::pinocchio_default PRIVATE nnsmc_model_text ${CMAKE_DL_LIBS})
target_compile_features(nnsmc_kernel PUBLIC cxx_std_17)
# Only what the headers declare NNSMC_API (nnsmc/api.hpp) is exported: the library's interface, not
# the Pinocchio and Eigen code the units compile inline.
set_target_properties(nnsmc_kernel PROPERTIES EXPORT_NAME kernel CXX_VISIBILITY_PRESET hidden
                                              VISIBILITY_INLINES_HIDDEN ON)
# The kernel repeats the Python engine's floating-point operations in order: no fused multiply-add
# contraction (GCC contracts by default where the target has FMA, e.g. aarch64).
target_compile_options(nnsmc_kernel PRIVATE -ffp-contract=off)
# The record files are read once, before a loop starts: their unit's templates (a reader and a
# writer instantiated over every struct of a run) at -O1 cost half the CPU of -O3 (12 s against
# 24 s, 0.86 GB against 1.0 GB, measured at a load of 4 on 2 cores).
set_source_files_properties(src/cpp/record_file.cpp PROPERTIES COMPILE_OPTIONS -O1)

# The binding layer: the Python module, nothing but bindings*.cpp over the kernel.
nanobind_add_module(_core NOMINSIZE src/cpp/bindings.cpp src/cpp/bindings_realtime.cpp)
target_link_libraries(_core PRIVATE nnsmc_kernel)
target_compile_options(_core PRIVATE -ffp-contract=off)
# The kernel's build, recorded in every log it writes (SimulationResult.build).
target_compile_definitions(_core PRIVATE "NNSMC_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\"")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC collects its garbage when its heap has grown by ggc-min-expand percent (30-100 by the
  # machine's memory); 20 trades CPU for memory in three units: bindings.cpp 1.25 -> 1.05 GB (+4 s),
  # model.cpp 1.71 -> 1.44 GB (+8 s), codegen/functions_terms.cpp 1.84 -> 1.61 GB (+4.5 s). The
  # heavy pool's turns stay shorter than the light pool's work beside them.
  set_source_files_properties(src/cpp/bindings.cpp src/cpp/model.cpp src/cpp/codegen/functions_terms.cpp
                              PROPERTIES COMPILE_OPTIONS "--param=ggc-min-expand=20")
endif()

# Run-time lookup of libpinocchio_default.so / libboost_serialization.so without LD_LIBRARY_PATH.
# The module is installed as <site-packages>/nnsmc_pin/_core*.so, the kernel as
# <site-packages>/nnsmc_pin/lib/libnnsmc_kernel.so, and Pinocchio's libraries live in
# <site-packages>/cmeel.prefix/lib, so each RPATH is $ORIGIN/<relative path between the two>.
# Derive it from where the library that we actually link sits, rather than hard-coding it.
get_target_property(_pin_lib pinocchio::pinocchio_default LOCATION)
get_filename_component(_pin_libdir "${_pin_lib}" DIRECTORY)
get_filename_component(_pin_libdir "${_pin_libdir}" REALPATH)
get_filename_component(_cmeel_prefix "${_pin_libdir}" DIRECTORY)
get_filename_component(_cmeel_prefix_name "${_cmeel_prefix}" NAME)
if(_cmeel_prefix_name STREQUAL "cmeel.prefix")
  get_filename_component(_site_packages "${_cmeel_prefix}" DIRECTORY)
  file(RELATIVE_PATH _rel_libdir "${_site_packages}/nnsmc_pin" "${_pin_libdir}")
  file(RELATIVE_PATH _kernel_rel_libdir "${_site_packages}/nnsmc_pin/lib" "${_pin_libdir}")
  set(_core_rpath "$ORIGIN/${_rel_libdir}")
  set(_kernel_rpath "$ORIGIN/${_kernel_rel_libdir}")
else()
  # Not a cmeel layout (e.g. a system or conda Pinocchio): fall back to the absolute directory.
  message(WARNING "Pinocchio library ${_pin_lib} is not inside a cmeel.prefix; "
                  "using an absolute RPATH ${_pin_libdir}")
  set(_core_rpath "${_pin_libdir}")
  set(_kernel_rpath "${_pin_libdir}")
endif()
if(SKBUILD_STATE STREQUAL "editable" AND NOT _core_rpath STREQUAL _pin_libdir)
  # An editable install (with editable.rebuild) loads the module from <build-dir>/install/platlib,
  # where the relative entry points nowhere. Rebuilding editables need --no-build-isolation, so
  # this absolute directory of the environment's cmeel prefix stays valid (with isolation it
  # dangles harmlessly).
  list(APPEND _core_rpath "${_pin_libdir}")
  list(APPEND _kernel_rpath "${_pin_libdir}")
endif()
list(PREPEND _core_rpath "$ORIGIN/lib")  # the kernel, installed beside the module
message(STATUS "_core INSTALL_RPATH: ${_core_rpath}; nnsmc_kernel INSTALL_RPATH: ${_kernel_rpath}")
set_target_properties(_core PROPERTIES INSTALL_RPATH "${_core_rpath}" BUILD_WITH_INSTALL_RPATH OFF)
set_target_properties(nnsmc_kernel PROPERTIES INSTALL_RPATH "${_kernel_rpath}" BUILD_WITH_INSTALL_RPATH OFF)

install(TARGETS _core LIBRARY DESTINATION nnsmc_pin)

# The C++ library as a package: the kernel in nnsmc_pin/lib, its headers in nnsmc_pin/include, and
# the config that find_package(nnsmc_pin) reads in nnsmc_pin/lib/cmake/nnsmc_pin (imported target
# nnsmc_pin::kernel; it finds Pinocchio in the cmeel prefix beside the package, see
# cmake/nnsmc_pinConfig.cmake.in). nnsmc_pin.cmake_dir() and `python -m nnsmc_pin --cmake-dir` give
# the folder.
include(CMakePackageConfigHelpers)
set(NNSMC_CMAKE_DIR nnsmc_pin/lib/cmake/nnsmc_pin)
install(TARGETS nnsmc_kernel EXPORT nnsmc_pinTargets LIBRARY DESTINATION nnsmc_pin/lib)
install(DIRECTORY src/cpp/nnsmc/ DESTINATION nnsmc_pin/include/nnsmc FILES_MATCHING PATTERN "*.hpp")
install(EXPORT nnsmc_pinTargets NAMESPACE nnsmc_pin:: DESTINATION ${NNSMC_CMAKE_DIR})
configure_package_config_file(cmake/nnsmc_pinConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/nnsmc_pinConfig.cmake"
                              INSTALL_DESTINATION ${NNSMC_CMAKE_DIR})
# The version of the Python distribution (pyproject.toml), which scikit-build-core passes.
if(NOT SKBUILD_PROJECT_VERSION)
  set(SKBUILD_PROJECT_VERSION 0.0.0)
endif()
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/nnsmc_pinConfigVersion.cmake"
                                 VERSION ${SKBUILD_PROJECT_VERSION} COMPATIBILITY ExactVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/nnsmc_pinConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/nnsmc_pinConfigVersion.cmake" DESTINATION ${NNSMC_CMAKE_DIR})

# The generator of the generated dynamics (src/cpp/codegen.cpp): Pinocchio's algorithms on
# casadi::SX and CasADi's C code generator, from the casadi wheel (its headers and libcasadi.so
# sit in the package's folder). Without optimization: its templates cost minutes and gigabytes
# at -O1, and it runs once per model structure. It records the C compiler, which compiles the
# code it writes.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import casadi, os; print(os.path.dirname(casadi.__file__))"
  OUTPUT_VARIABLE _casadi_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE
  COMMAND_ERROR_IS_FATAL ANY)
find_library(_casadi_lib casadi PATHS "${_casadi_dir}" NO_DEFAULT_PATH REQUIRED)
message(STATUS "casadi from ${_casadi_dir}")
# The arm joint collection (src/cpp/codegen/joint_collection.hpp) needs Boost's relaxed variant get
# and the algorithms' asserts off, in every build type.
nnsmc_heavy_units(nnsmc_symbolic src/cpp/codegen/functions_motion.cpp src/cpp/codegen/functions_terms.cpp)
nanobind_add_module(_codegen NOMINSIZE src/cpp/codegen.cpp)
foreach(_target nnsmc_symbolic _codegen)
  target_include_directories(${_target} PRIVATE "${_casadi_dir}/include" "${CMAKE_CURRENT_SOURCE_DIR}/src/cpp")
  target_compile_options(${_target} PRIVATE -O0)
  target_compile_definitions(${_target} PRIVATE BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT NDEBUG)
endforeach()
target_link_libraries(_codegen PRIVATE nnsmc_symbolic pinocchio::pinocchio_default "${_casadi_lib}")
target_compile_definitions(_codegen PRIVATE "NNSMC_C_COMPILER=\"${CMAKE_C_COMPILER}\"")
get_filename_component(_casadi_parent "${_casadi_dir}" DIRECTORY)
if(_cmeel_prefix_name STREQUAL "cmeel.prefix" AND _casadi_parent STREQUAL _site_packages)
  set(_codegen_rpath "$ORIGIN/../casadi;${_core_rpath}")
else()
  set(_codegen_rpath "${_casadi_dir};${_core_rpath}")
endif()
if(SKBUILD_STATE STREQUAL "editable")
  list(APPEND _codegen_rpath "${_casadi_dir}")
endif()
set_target_properties(_codegen PROPERTIES INSTALL_RPATH "${_codegen_rpath}" BUILD_WITH_INSTALL_RPATH OFF)
install(TARGETS _codegen LIBRARY DESTINATION nnsmc_pin)

# Bundled URDF files: <repo>/urdf -> nnsmc_pin/urdf in the wheel (see nnsmc_pin.resources.urdf_dir).
install(DIRECTORY urdf/ DESTINATION nnsmc_pin/urdf)
