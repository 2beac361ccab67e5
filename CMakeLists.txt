cmake_minimum_required(VERSION 3.20)
project(clps VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options
option(CLPS_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(CLPS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CLPS_NATIVE "Compile host hot loops for this machine's vector ISA (-march=native)" ON)
option(CLPS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLPS_BUILD_BENCH "Build clps-bench" ON)
option(CLPS_PYTHON "Build the Python module clps (pyproject.toml turns this on; docs/python.md)" OFF)
option(CLPS_MPI "Data-parallel training over MPI when CMake finds it (builds that need no MPI turn it off: FindMPI takes seconds)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code everywhere: the Python module links the same static libraries, and with
# the same flags in every Release build the package build reuses the tools' objects from ccache
# (Debian's compiler builds PIE executables anyway, so the tools' code is the same kind).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings for every target of this project (not for third-party headers: they are -isystem).
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
if(CLPS_WERROR)
  add_compile_options(-Werror)
endif()
if(CLPS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 with ASan reports its own AVX-512 intrinsics (`__m256d __Y = __Y;`, reached through
  # Eigen's reductions) as maybe-uninitialized: a known false positive that -Werror would make fatal.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()
if(CLPS_NATIVE)
  add_compile_options(-march=native)
endif()

# ---------------------------------------------------------------------------------------------
# Dependencies: all from Debian packages (scripts/bootstrap.sh installs them; docs/dependencies.md says why).
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
set(CL_TARGET_OPENCL_VERSION 120)
find_package(OpenCL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# Mesh scenes (docs/renderer.md): assimp reads the mesh files, Embree traces their rays.
find_package(assimp REQUIRED)
find_package(embree 3.13 REQUIRED)
include(FindOpenCVModules)   # Debian ships OpenCV without a CMake config for the split -dev packages

# ---------------------------------------------------------------------------------------------
# Kernel sources: kernels/*.cl embedded into the library at build time (pure CMake, no interpreter).
include(EmbedKernels)
file(GLOB CLPS_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cl
     ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.clh)
clps_embed_kernels(CLPS_EMBEDDED_CPP ${CLPS_KERNEL_SOURCES})

# ---------------------------------------------------------------------------------------------
# The library, one static library per area so that an area's tests build without the others:
#   clps_core    src/runtime, src/util and the embedded kernels: the OpenCL layer everything uses
#   clps_nn      src/nn       network ops: kernel launchers, scalar references, the model
#   clps_ps      src/ps       photometric stereo inputs, observation maps, classical solvers, evaluation
#   clps_render  src/render   synthetic training data: renderer, augmentation, batch pipeline
#   clps_train   src/train    the training scheduler: schedule, validation, checkpoints, logs
#   clps_infer   src/infer    normal estimation with a trained model (rotation ensembles, tiles)
# `clps` links them all. Public headers live in include/clps/<area>/.
function(clps_area name)
  cmake_parse_arguments(A "" "" "DIRS;DEPS" ${ARGN})
  set(sources "")
  foreach(dir ${A_DIRS})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cpp)
    list(APPEND sources ${found})
  endforeach()
  if(name STREQUAL "core")
    list(APPEND sources ${CLPS_EMBEDDED_CPP})
  endif()
  if(NOT sources)  # an area with no code yet
    add_library(clps_${name} INTERFACE)
    target_link_libraries(clps_${name} INTERFACE ${A_DEPS})
    return()
  endif()
  add_library(clps_${name} STATIC ${sources})
  target_include_directories(clps_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(clps_${name} PUBLIC ${A_DEPS})
endfunction()

clps_area(core DIRS runtime util
          DEPS OpenCL::OpenCL Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(clps_core PUBLIC CL_TARGET_OPENCL_VERSION=120
                           CLPS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
clps_area(nn DIRS nn DEPS clps_core)
clps_area(ps DIRS ps DEPS clps_core OpenCV::imgcodecs OpenCV::imgproc OpenCV::core PkgConfig::MATIO)
clps_area(render DIRS render DEPS clps_ps clps_core assimp::assimp embree)
clps_area(train DIRS train DEPS clps_nn clps_render)
clps_area(infer DIRS infer DEPS clps_nn clps_ps)
add_library(clps INTERFACE)
target_link_libraries(clps INTERFACE clps_core clps_nn clps_ps clps_render clps_train clps_infer)
# Data-parallel training over MPI (docs/training.md): clps_mpi (src/mpi) when CMake finds MPI
# (Debian's Open MPI: scripts/bootstrap.sh); clps-train, clps-bench and the MPI tests link it and
# see CLPS_HAVE_MPI. Without MPI everything else builds and clps-train trains in one process.
if(CLPS_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(CLPS_MPI AND MPI_CXX_FOUND)
  add_library(clps_mpi STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/mpi/mpi_world.cpp)
  target_include_directories(clps_mpi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(clps_mpi PUBLIC clps_core MPI::MPI_CXX)
  target_compile_definitions(clps_mpi PUBLIC CLPS_HAVE_MPI=1)
endif()

# ---------------------------------------------------------------------------------------------
# Command-line tools (src/cli): thin layers over the library; src/cli/CMakeLists.txt lists them.
add_subdirectory(src/cli)

if(CLPS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CLPS_PYTHON)
  add_subdirectory(python)
endif()
if(CLPS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
