# The Python module clps._clps (pybind11), built by scikit-build-core from pyproject.toml
# (`pip install .`): the bindings in python/src/, linked with the library areas they use, and
# installed with the pure-Python part (python/clps/) and the shipped model. Only the `python`
# install component goes into the wheel (the tools' install rules are not part of it).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.12 CONFIG REQUIRED)

# NO_EXTRAS: without pybind11's link-time optimisation, whose link compiles the module again (half a
# minute here, every build, even when ccache has its object); the library's objects are not LTO
# anyway. scikit-build-core strips the installed module (install.strip).
pybind11_add_module(_clps MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(_clps PRIVATE clps_infer clps_render clps_ps clps_nn clps_core)
install(TARGETS _clps LIBRARY DESTINATION clps COMPONENT python)
install(FILES ${PROJECT_SOURCE_DIR}/models/clps-default.safetensors DESTINATION clps/models COMPONENT python)
# PYBIND11_MODULE is a variadic macro called without its optional arguments, which -Wpedantic
# reports in C++17 (and -Werror would make fatal).
target_compile_options(_clps PRIVATE -Wno-pedantic)
