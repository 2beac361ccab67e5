# Tests live in one folder per library area: tests/<area>/test_*.cpp becomes one GoogleTest
# executable linked with clps_<area> and the shared harness in tests/support; tests/tools/ runs
# the built executables. Every test case is registered with CTest by gtest_discover_tests.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB CLPS_TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(clps_testing STATIC ${CLPS_TEST_SUPPORT})
target_include_directories(clps_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(clps_testing PUBLIC clps_core GTest::gtest)
target_compile_definitions(clps_testing PUBLIC CLPS_BIN_DIR="${CMAKE_BINARY_DIR}")

# Test cases left out of the "oclgrind" label (a gtest negative filter per executable; "*" leaves
# the executable out), each for the reason given: on the simulator every work-item is interpreted
# (thousands of times slower than PoCL), and CI gives the whole Oclgrind pass about three minutes.
# Every kernel these cases run is run, with races checked, by the op tests and by
# test_unet4d_golden (the whole network: forward, loss, backward, RMSprop) of the label.
#  - the estimator evaluates the whole network on every masked pixel of an image, per rotation:
#    UnetEvaluatesOnlyTheNeededGridPoints alone (one rotation) ran past 200 s there;
set(CLPS_OCLGRIND_SKIP_test_unet4d_estimator "*")
#  - the trainer trains and validates for several steps, each a whole-network pass over a batch;
set(CLPS_OCLGRIND_SKIP_test_trainer "*")
#  - the tools' network tests run clps-infer / clps-eval / clps-train as new processes, each
#    building every program again: 76 s for the cheapest case, past 200 s for the next;
set(CLPS_OCLGRIND_SKIP_test_clps_infer_unet4d "*")
#  - the layer-shape test runs every layer of the golden fixture's configuration through its op's
#    three passes against double-precision references (31 s on PoCL); test_unet4d_golden of the
#    label runs the same layers' kernels at the same shapes;
set(CLPS_OCLGRIND_SKIP_test_layer_shapes "*")
#  - clps-train under mpirun: the mpirun runs are the tools' (whole training runs, as above);
set(CLPS_OCLGRIND_SKIP_test_clps_train_mpi "*")
#  - the analysis scripts run clps-infer and clps-eval with the shipped model, as new processes;
set(CLPS_OCLGRIND_SKIP_test_analysis_scripts "*")
#  - the kernel-build-log test runs the shipped model through the estimator (as above); on the
#    label, oclgrind:kernel-build-logs (below) runs it on PoCL and rebuilds its programs on Oclgrind;
set(CLPS_OCLGRIND_SKIP_test_kernel_build_logs "*")
#  - clps-bench peak times millions of FMAs per work-item; conv2d and conv4d run it too, then
#    time the model's convolutions (their reference checks are the op tests' own, run there).
set(CLPS_OCLGRIND_SKIP_test_info_and_bench "ClpsBench.PeakPrintsJsonWithBothRates:ClpsBench.Conv*")

# "gpu-class": the device tests once more with the GPU row of the device table forced
# (CLPS_DEVICE_CLASS=gpu: 4-lane vectors, GPU work-groups, the strictest GPU limits checked at
# every launch), on PoCL with the "device" tests and, for the executables whose kernels that row
# changes, on Oclgrind with the "oclgrind" tests. The tools' tests are left out of the PoCL pass:
# they start the tools as new processes and run the same ops.
set(CLPS_GPU_CLASS_AREAS core nn ps render train infer)
set(CLPS_GPU_CLASS_ON_OCLGRIND test_conv2d test_transposed_conv2d test_photometric_conv test_spatial_conv
    test_conv4d_fused test_observation_map_device test_kernel_params test_winograd)

# Tests of the direct convolution kernels (their tolerances and accumulation orders): run with
# the Winograd passes off; tests/nn/test_winograd.cpp covers those (docs/winograd.md).
set(CLPS_DIRECT_CONV_TESTS test_photometric_conv test_conv4d_fused)
set(CLPS_DIRECT_CONV_PARAMS 
    "CLPS_KERNEL_PARAMS=winograd.forward_tile=0 winograd.backward_data_tile=0 winograd.backward_weights_tile=0")

foreach(area core nn ps render train infer tools)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/test_*.cpp)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    if(area STREQUAL "tools")
      target_link_libraries(${name} PRIVATE clps_testing GTest::gtest_main)
    else()
      target_link_libraries(${name} PRIVATE clps_${area} clps_testing GTest::gtest_main)
    endif()
    # "device": the test runs OpenCL (marker CLPS_TEST_LABEL_DEVICE in the file); "host": it does
    # not, and the sanitizer build runs it.
    set(label host)
    file(STRINGS ${src} uses_device REGEX "CLPS_TEST_LABEL_DEVICE")
    if(uses_device)
      set(label device)
    endif()
    set(direct_env "")
    if(name IN_LIST CLPS_DIRECT_CONV_TESTS)
      set(direct_env ENVIRONMENT "${CLPS_DIRECT_CONV_PARAMS}")
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${direct_env} LABELS "${label};${area}" TIMEOUT 900)
    # "oclgrind": every device test executable once more, whole, on the Oclgrind simulator with
    # its race and API checks (scripts/oclgrind-run.sh; any report fails it). Not part of "device".
    if(uses_device AND NOT "${CLPS_OCLGRIND_SKIP_${name}}" STREQUAL "*")
      set(filter "")
      if(DEFINED CLPS_OCLGRIND_SKIP_${name})
        set(filter "--gtest_filter=-${CLPS_OCLGRIND_SKIP_${name}}")
      endif()
      add_test(NAME oclgrind:${name} COMMAND ${PROJECT_SOURCE_DIR}/scripts/oclgrind-run.sh $<TARGET_FILE:${name}> ${filter})
      # The convolutions take longest there: started first, so that two cores finish together.
      set(cost 1)
      if(name MATCHES "conv|golden")
        set(cost 100)
      endif()
      set_tests_properties(oclgrind:${name} PROPERTIES LABELS oclgrind TIMEOUT 900 COST ${cost})
      if(name IN_LIST CLPS_DIRECT_CONV_TESTS)
        set_tests_properties(oclgrind:${name} PROPERTIES ENVIRONMENT "${CLPS_DIRECT_CONV_PARAMS}")
      endif()
      if(name IN_LIST CLPS_GPU_CLASS_ON_OCLGRIND)
        add_test(NAME oclgrind-gpu-class:${name}
                 COMMAND ${PROJECT_SOURCE_DIR}/scripts/oclgrind-run.sh $<TARGET_FILE:${name}> ${filter})
        set_tests_properties(oclgrind-gpu-class:${name} PROPERTIES LABELS "oclgrind;gpu-class" TIMEOUT 900
                             COST ${cost} ENVIRONMENT CLPS_DEVICE_CLASS=gpu)
      endif()
    endif()
    if(uses_device AND area IN_LIST CLPS_GPU_CLASS_AREAS)
      add_test(NAME gpu-class:${name} COMMAND ${name})
      set_tests_properties(gpu-class:${name} PROPERTIES LABELS "device;gpu-class;${area}" TIMEOUT 900
                           ENVIRONMENT CLPS_DEVICE_CLASS=gpu)
    endif()
  endforeach()
endforeach()

# The report's browser test decodes its screenshot with OpenCV (clps_ps's).
target_link_libraries(test_report_browser PRIVATE clps_ps)

# Every program the tools build, compiled on PoCL (both rows of the device table) and rebuilt with
# the same options on Oclgrind, each with an empty compiler log (tests/infer/test_kernel_build_logs.cpp):
# Oclgrind's ICD beside the system's, the workload on PoCL (CLPS_DEVICE), the rebuild on Oclgrind.
foreach(row cpu gpu)
  add_test(NAME oclgrind:kernel-build-logs-${row} COMMAND ${PROJECT_SOURCE_DIR}/scripts/oclgrind-run.sh
           $<TARGET_FILE:test_kernel_build_logs>)
  set(class "")
  if(row STREQUAL "gpu")
    set(class ";CLPS_DEVICE_CLASS=gpu")
  endif()
  set_tests_properties(oclgrind:kernel-build-logs-${row} PROPERTIES LABELS oclgrind TIMEOUT 900
                       ENVIRONMENT "OCLGRIND_BESIDE_SYSTEM_ICDS=1;CLPS_DEVICE=Portable;CLPS_REBUILD_DEVICE=Oclgrind${class}")
endforeach()

# Data-parallel training over MPI (tests/mpi): one executable with its own main (MPI_Init), run
# as two ranks by Open MPI's mpirun; only in builds with MPI (clps_mpi).
if(TARGET clps_mpi)
  add_executable(test_mpi_training ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi_training.cpp)
  target_link_libraries(test_mpi_training PRIVATE clps_train clps_mpi clps_testing)
  add_test(NAME mpi:training COMMAND ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe ${MPIEXEC_NUMPROC_FLAG} 2
                                     $<TARGET_FILE:test_mpi_training>)
  set_tests_properties(mpi:training PROPERTIES LABELS "device;train;mpi" TIMEOUT 600)
  # clps-train under mpirun (tests/tools/test_clps_train_mpi.cpp skips without it).
  target_compile_definitions(test_clps_train_mpi PRIVATE CLPS_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# Fuzz targets (tests/fuzz/fuzz_*.cpp), built with clang's libFuzzer when CLPS_FUZZ is on (a
# separate build dir configured with CXX=clang++); each runs for a bounded time as a CTest case.
# Without CLPS_FUZZ each target is a replay test instead (tests/fuzz/replay_main.cpp: its seeds
# in tests/fuzz/seeds/<target>/ and fixed mutations of them), so that every build compiles and
# links the targets with the same source list and runs their checks.
option(CLPS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# The parsers under test and what they call, compiled on their own (with the fuzz targets'
# instrumentation under CLPS_FUZZ: libFuzzer's coverage, ASan, UBSan), so the fuzzer sees their
# branches and the sanitizers their memory accesses; only these sources, so the clang build stays
# small. A source file the parsers start calling must be added here.
set(src_root ${PROJECT_SOURCE_DIR}/src)
add_library(clps_fuzz_parsers STATIC ${src_root}/ps/dataset_io.cpp ${src_root}/ps/requantisation.cpp
            ${src_root}/ps/observation_map.cpp ${src_root}/ps/outputs.cpp ${src_root}/ps/light_calibration.cpp
            ${src_root}/ps/camera.cpp ${src_root}/nn/safetensors.cpp ${src_root}/util/atomic_file.cpp
            ${src_root}/util/paths.cpp ${src_root}/util/progress.cpp ${src_root}/runtime/error.cpp)
target_include_directories(clps_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${src_root})
target_compile_definitions(clps_fuzz_parsers PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(clps_fuzz_parsers PUBLIC OpenCL::OpenCL nlohmann_json::nlohmann_json Threads::Threads
                      OpenCV::imgcodecs OpenCV::imgproc OpenCV::core PkgConfig::MATIO)
file(GLOB CLPS_FUZZERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
if(CLPS_FUZZ)
  target_compile_options(clps_fuzz_parsers PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  foreach(src ${CLPS_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE clps_fuzz_parsers)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_test(NAME ${name} COMMAND ${name} -max_total_time=30 -rss_limit_mb=2048)
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
else()
  foreach(src ${CLPS_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name}_replay ${src} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE clps_fuzz_parsers)
    add_test(NAME ${name}:replay COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/seeds/${name})
    set_tests_properties(${name}:replay PROPERTIES LABELS host TIMEOUT 120)
  endforeach()
endif()
