cmake_minimum_required(VERSION 3.20)
project(tressel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TRESSEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TRESSEL_BUILD_TESTS "Build the test suite" ON)

add_compile_options(-Wall -Wextra)
option(TRESSEL_FUZZ "Build the libFuzzer targets (tests/fuzz; needs clang++)" OFF)
if(TRESSEL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TRESSEL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
# OpenImageIO's CMake package on Debian 12 names OpenCV's include directory;
# pkg-config avoids that trap (see shared/docs/BUILD_NOTES.md).
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

configure_file(src/core/version.h.in ${CMAKE_BINARY_DIR}/generated/tressel/version.h)

# One library per src/ folder; target_link_libraries states who may depend on whom.
function(tressel_module name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "_test\\.cpp$")
  add_library(tressel_${name} STATIC ${srcs})
  target_include_directories(tressel_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
endfunction()

tressel_module(core)
target_link_libraries(tressel_core PUBLIC glm::glm)

tressel_module(accel)
target_link_libraries(tressel_accel PUBLIC tressel_core PRIVATE embree)

tressel_module(head)
target_link_libraries(tressel_head PUBLIC tressel_core PRIVATE tinyobjloader::tinyobjloader)

tressel_module(scalp)
target_link_libraries(tressel_scalp PUBLIC tressel_core tressel_accel tressel_head PRIVATE tinyobjloader::tinyobjloader)

tressel_module(style)
target_link_libraries(tressel_style PUBLIC tressel_core tressel_accel tressel_head tressel_scalp PRIVATE TBB::tbb)

tressel_module(hair)
target_link_libraries(tressel_hair PUBLIC tressel_core tressel_style)

tressel_module(scene)
target_link_libraries(tressel_scene PUBLIC tressel_core tressel_head tressel_scalp tressel_style tressel_hair PRIVATE nlohmann_json::nlohmann_json)

tressel_module(render)
target_link_libraries(tressel_render PUBLIC tressel_core tressel_accel tressel_hair tressel_scene PRIVATE TBB::tbb)

pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
tressel_module(raster)
target_link_libraries(tressel_raster PUBLIC tressel_core tressel_hair tressel_scene PRIVATE PkgConfig::EPOXY)

tressel_module(still)
target_link_libraries(tressel_still PUBLIC tressel_core tressel_accel tressel_scene PRIVATE tressel_render tressel_raster tressel_hair)

tressel_module(image)
target_link_libraries(tressel_image PUBLIC tressel_core PRIVATE PkgConfig::OIIO)

add_executable(tressel src/cli/main.cpp)
target_link_libraries(tressel PRIVATE tressel_still tressel_render tressel_image tressel_scene CLI11::CLI11 TBB::tbb)

add_executable(tressel_bench tools/bench/bench.cpp)
target_link_libraries(tressel_bench PRIVATE tressel_render tressel_scene)
add_executable(tressel_texel_bench tools/bench/texel_bench.cpp)
target_link_libraries(tressel_texel_bench PRIVATE tressel_render tressel_scene)

if(TRESSEL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(TRESSEL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
