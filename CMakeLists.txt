cmake_minimum_required(VERSION 3.22)
project(SLStudio VERSION 2.0.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLSTUDIO_BUILD_APP "Build the Qt desktop application" ON)
option(SLSTUDIO_BUILD_TESTS "Build the tests" ON)
option(SLSTUDIO_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(SLSTUDIO_WITH_ARAVIS "Build the Aravis (GenICam) camera backend" ON)
option(SLSTUDIO_WITH_DC1394 "Build the IIDC (libdc1394) camera backend" ON)
option(SLSTUDIO_WITH_GLFW "Build the GLFW projector backend" ON)
# Sanitizer build, e.g. -DSLSTUDIO_SANITIZE=address,undefined,float-cast-overflow (CI builds the
# core, the CLI and their tests this way). Every finding is fatal, so a test that trips one fails.
set(SLSTUDIO_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (empty: none)")
if(SLSTUDIO_SANITIZE)
  add_compile_options(-fsanitize=${SLSTUDIO_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SLSTUDIO_SANITIZE})
endif()

# Warnings are ours to keep clean; no -march flags (Eigen types cross into Debian's PCL).
# Kernels rely on if-conversion of float selects: no errno, no FP traps.
add_compile_options(-Wall -Wextra -fno-math-errno -fno-trapping-math)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.10 REQUIRED COMPONENTS common io)
find_package(Threads REQUIRED)

# Where the shared example data lives by default (overridable at run time by $SLSTUDIO_DATA).
set(SLSTUDIO_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Example data folder")
set(SLSTUDIO_RESOURCE_DIR "${CMAKE_SOURCE_DIR}/resources")

add_subdirectory(src)

if(SLSTUDIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLSTUDIO_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: benchmarks disabled")
  endif()
endif()
