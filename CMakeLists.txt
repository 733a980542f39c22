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

# One unit per family, compiled in parallel: the binding layer, the robot model's text (Boost
# serialization), the control laws, the plants, the closed loop with its integrators.
nanobind_add_module(_core NOMINSIZE src/cpp/bindings.cpp src/cpp/model.cpp src/cpp/controllers.cpp
                    src/cpp/plants.cpp src/cpp/simulation.cpp)
target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src/cpp")
target_link_libraries(_core PRIVATE pinocchio::pinocchio_default ${CMAKE_DL_LIBS})
target_compile_features(_core PRIVATE cxx_std_17)
# The kernel repeats the Python engine's floating-point operations in order: no fused multiply-add
# contraction (GCC contracts by default where the target has FMA, e.g. aarch64).
target_compile_options(_core PRIVATE -ffp-contract=off)
# The kernel's build, recorded in every log it writes (SimulationResult.build).
target_compile_definitions(_core PRIVATE "NNSMC_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\"")

# Run-time lookup of libpinocchio_default.so / libboost_serialization.so without LD_LIBRARY_PATH.
# The module is installed as <site-packages>/nnsmc_pin/_core*.so and the libraries live in
# <site-packages>/cmeel.prefix/lib, so the RPATH is $ORIGIN/<relative path between the two>.
# Derive it from where the library that we actually link sits, rather than hard-coding it.
get_target_property(_pin_lib pinocchio::pinocchio_default LOCATION)
get_filename_component(_pin_libdir "${_pin_lib}" DIRECTORY)
get_filename_component(_pin_libdir "${_pin_libdir}" REALPATH)
get_filename_component(_cmeel_prefix "${_pin_libdir}" DIRECTORY)
get_filename_component(_cmeel_prefix_name "${_cmeel_prefix}" NAME)
if(_cmeel_prefix_name STREQUAL "cmeel.prefix")
  get_filename_component(_site_packages "${_cmeel_prefix}" DIRECTORY)
  file(RELATIVE_PATH _rel_libdir "${_site_packages}/nnsmc_pin" "${_pin_libdir}")
  set(_core_rpath "$ORIGIN/${_rel_libdir}")
else()
  # Not a cmeel layout (e.g. a system or conda Pinocchio): fall back to the absolute directory.
  message(WARNING "Pinocchio library ${_pin_lib} is not inside a cmeel.prefix; "
                  "using an absolute RPATH ${_pin_libdir}")
  set(_core_rpath "${_pin_libdir}")
endif()
if(SKBUILD_STATE STREQUAL "editable" AND NOT _core_rpath STREQUAL _pin_libdir)
  # An editable install (with editable.rebuild) loads the module from <build-dir>/install/platlib,
  # where the relative entry points nowhere. Rebuilding editables need --no-build-isolation, so
  # this absolute directory of the environment's cmeel prefix stays valid (with isolation it
  # dangles harmlessly).
  list(APPEND _core_rpath "${_pin_libdir}")
endif()
message(STATUS "_core INSTALL_RPATH: ${_core_rpath}")
set_target_properties(_core PROPERTIES INSTALL_RPATH "${_core_rpath}" BUILD_WITH_INSTALL_RPATH OFF)

install(TARGETS _core LIBRARY DESTINATION nnsmc_pin)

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
nanobind_add_module(_codegen NOMINSIZE src/cpp/codegen.cpp src/cpp/codegen/functions_motion.cpp
                    src/cpp/codegen/functions_terms.cpp)
target_include_directories(_codegen PRIVATE "${_casadi_dir}/include" "${CMAKE_CURRENT_SOURCE_DIR}/src/cpp")
target_link_libraries(_codegen PRIVATE pinocchio::pinocchio_default "${_casadi_lib}")
target_compile_options(_codegen PRIVATE -O0)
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
