cmake_minimum_required(VERSION 3.20)
project(clps VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------------------------
# Options
option(CLPS_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(CLPS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CLPS_NATIVE "Compile host hot loops for this machine's vector ISA (-march=native)" ON)
option(CLPS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLPS_BUILD_BENCH "Build clps-bench" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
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
include(FindOpenCVModules)   # Debian ships OpenCV without a CMake config for the split -dev packages

# ---------------------------------------------------------------------------------------------
# Kernel sources: kernels/*.cl embedded into the library at build time (pure CMake, no interpreter).
include(EmbedKernels)
file(GLOB CLPS_KERNEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cl
     ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.clh)
clps_embed_kernels(CLPS_EMBEDDED_CPP ${CLPS_KERNEL_SOURCES})

# ---------------------------------------------------------------------------------------------
# The library: every .cpp under src/ except the command-line tools (src/cli).
file(GLOB_RECURSE CLPS_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER CLPS_LIB_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(clps STATIC ${CLPS_LIB_SOURCES} ${CLPS_EMBEDDED_CPP})
target_include_directories(clps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(clps PUBLIC CL_TARGET_OPENCL_VERSION=120
                           CLPS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(clps PUBLIC OpenCL::OpenCL Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
                      OpenCV::imgcodecs OpenCV::imgproc OpenCV::core PkgConfig::MATIO)

# ---------------------------------------------------------------------------------------------
# Command-line tools: one src/cli/<name>.cpp per executable, thin layers over the library.
file(GLOB CLPS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
foreach(src ${CLPS_CLI_SOURCES})
  get_filename_component(tool ${src} NAME_WE)
  add_executable(${tool} ${src})
  target_link_libraries(${tool} PRIVATE clps CLI11::CLI11)
  install(TARGETS ${tool} RUNTIME DESTINATION bin)
endforeach()

if(CLPS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CLPS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
