cmake_minimum_required(VERSION 3.25)
project(predictive_display LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)

# Sanitizer builds (scripts/sanitize.sh asan|tsan, docs/testing.md): PD_SANITIZE is the
# -fsanitize= list, e.g. address,undefined or thread. UBSan's findings abort, so they fail
# the test. The code sees PD_SANITIZE defined (no target_clones under it: TSan dies on an
# IFUNC resolver, which runs before TSan has started). Leaves out the benchmarks and the
# kernel-VM tests' binaries (tests/CMakeLists.txt).
set(PD_SANITIZE "" CACHE STRING "sanitizers to build with (-fsanitize=), e.g. address,undefined or thread; empty: none")
set(PD_NO_SANITIZE "" CACHE STRING "checks PD_SANITIZE leaves out (-fno-sanitize=), e.g. vptr,alignment,null")
if(PD_SANITIZE)
  add_compile_options(-fsanitize=${PD_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PD_SANITIZE})
  if(PD_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  if(PD_NO_SANITIZE)
    add_compile_options(-fno-sanitize=${PD_NO_SANITIZE})
  endif()
  add_compile_definitions(PD_SANITIZE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Protobuf REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLES REQUIRED IMPORTED_TARGET glesv2)
# The console's window: GLFW for the window and its EGL context, Dear ImGui for the HUD.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

# OpenCV 4.6 headers do arithmetic between different enums, which C++23 warns about.
# Silence that one warning wherever OpenCV is used, not all warnings.
add_library(pd_opencv INTERFACE)
target_link_libraries(pd_opencv INTERFACE opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(pd_opencv INTERFACE -Wno-deprecated-enum-enum-conversion)
add_library(pd_opencv_video INTERFACE)   # recordings (MP4) only: the rest never needs videoio
target_link_libraries(pd_opencv_video INTERFACE pd_opencv opencv_videoio)

# Before the layers: CGAL's package config declares BUILD_TESTING as an option defaulting
# to OFF, which would switch the tests off on a fresh configure if it came first.
include(CTest)

# Layers, bottom up. Each library links only the layers below it, so the build enforces
# the dependency graph of DESIGN.md.
add_subdirectory(firmware_iface)   # pd_firmware_iface: std only
add_subdirectory(drivers)          # pd_drivers: firmware_iface
add_subdirectory(core)             # pd_core_*: drivers' interfaces
add_subdirectory(mocks)            # pd_mocks: firmware_iface, drivers' interfaces, core/geometry, core/render
add_subdirectory(console)          # programs

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
