# One executable per tool: clps_tool(<name> <areas...>) builds src/cli/<name>.cpp and links the
# library areas it uses (see the top-level CMakeLists.txt), nothing more.
function(clps_tool name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  set(libs "")
  foreach(area ${ARGN})
    list(APPEND libs clps_${area})
  endforeach()
  target_link_libraries(${name} PRIVATE ${libs} CLI11::CLI11)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  install(TARGETS ${name} RUNTIME DESTINATION bin)
endfunction()

clps_tool(clps-info core)
clps_tool(clps-infer infer nn ps core)
clps_tool(clps-eval infer nn ps core)
clps_tool(clps-render render ps core)
clps_tool(clps-train train nn render ps core)
