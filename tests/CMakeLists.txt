# One GoogleTest executable per tests/test_*.cpp, each linked with the shared harness in
# tests/support; every test case is registered with CTest by gtest_discover_tests.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB CLPS_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(clps_testing STATIC ${CLPS_TEST_SUPPORT})
target_include_directories(clps_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(clps_testing PUBLIC clps GTest::gtest)
target_compile_definitions(clps_testing PUBLIC CLPS_BIN_DIR="${CMAKE_BINARY_DIR}")

file(GLOB CLPS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${CLPS_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE clps_testing GTest::gtest_main)
  # The "device" label marks tests that run OpenCL; "host" ones are what the sanitizer build runs.
  set(label host)
  file(STRINGS ${src} uses_device REGEX "CLPS_TEST_LABEL_DEVICE")
  if(uses_device)
    set(label device)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} TIMEOUT 600)
endforeach()

# Fuzz targets (tests/fuzz_*.cpp), built with clang's libFuzzer when CLPS_FUZZ is on; each is run
# for a bounded time as a CTest case.
option(CLPS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(CLPS_FUZZ)
  file(GLOB CLPS_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
  foreach(src ${CLPS_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE clps)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_test(NAME ${name} COMMAND ${name} -max_total_time=30 -rss_limit_mb=2048)
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
