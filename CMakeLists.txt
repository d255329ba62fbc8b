cmake_minimum_required(VERSION 3.18)
project(pmcdt_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if (NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# One translation unit per algorithm; every *.cpp in _core is part of the module.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/pmcdt/_core/*.cpp")
nanobind_add_module(_core NB_STATIC ${CORE_SOURCES})
target_compile_options(_core PRIVATE -O3 -Wall -Wextra)
install(TARGETS _core LIBRARY DESTINATION pmcdt)

# The viewer page and the browser decoder (web/, with its vendored
# robust-predicates) ship inside the package and are served at /static.
install(FILES web/index.html web/viewer.js web/viewer.css web/pmcdt.js web/pmcdt.d.ts
        DESTINATION pmcdt/server/static)
install(DIRECTORY web/src web/vendor web/adapters DESTINATION pmcdt/server/static)
