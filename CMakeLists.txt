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

# One library per src/ folder. tressel_module(name [NO_LIBRARY] [DEPENDS modules...]
# [PRIVATE modules...] [LIBS targets...] [PRIVATE_LIBS targets...]) states who
# may depend on whom; the same declarations are written to
# ${CMAKE_BINARY_DIR}/fences.txt, which the fence test checks every #include in
# src/ against (and docs/ARCHITECTURE.md's table against). A module may include
# the headers of its own folder, of the modules it names, and of the modules
# those name under DEPENDS (public dependencies carry over, private ones do not).
set_property(GLOBAL PROPERTY TRESSEL_MODULES "")
function(tressel_module name)
  cmake_parse_arguments(M "NO_LIBRARY" "" "DEPENDS;PRIVATE;LIBS;PRIVATE_LIBS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "_test\\.cpp$")
  if(srcs AND NOT M_NO_LIBRARY)
    add_library(tressel_${name} STATIC ${srcs})
    target_include_directories(tressel_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
    list(TRANSFORM M_DEPENDS PREPEND tressel_ OUTPUT_VARIABLE public_targets)
    list(TRANSFORM M_PRIVATE PREPEND tressel_ OUTPUT_VARIABLE private_targets)
    target_link_libraries(tressel_${name} PUBLIC ${public_targets} ${M_LIBS} PRIVATE ${private_targets} ${M_PRIVATE_LIBS})
  endif()
  set_property(GLOBAL APPEND PROPERTY TRESSEL_MODULES ${name})
  set_property(GLOBAL PROPERTY TRESSEL_DEPENDS_${name} "${M_DEPENDS}")
  set_property(GLOBAL PROPERTY TRESSEL_PRIVATE_${name} "${M_PRIVATE}")
  set_property(GLOBAL PROPERTY TRESSEL_LIBS_${name} ${M_LIBS} ${M_PRIVATE_LIBS})
endfunction()

tressel_module(core LIBS glm::glm)
tressel_module(accel DEPENDS core PRIVATE_LIBS embree TBB::tbb)
tressel_module(head DEPENDS core PRIVATE_LIBS tinyobjloader::tinyobjloader TBB::tbb)
# head.source "scan": the shipped scan assembled into the binary (src/head/scan.cpp).
set(TRESSEL_SCAN_OBJ ${CMAKE_SOURCE_DIR}/data/heads/lee_perry_smith.obj)
target_compile_definitions(tressel_head PRIVATE TRESSEL_SCAN_OBJ="${TRESSEL_SCAN_OBJ}")
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/head/scan.cpp PROPERTIES OBJECT_DEPENDS ${TRESSEL_SCAN_OBJ})
tressel_module(scalp DEPENDS core accel head PRIVATE_LIBS tinyobjloader::tinyobjloader TBB::tbb)
tressel_module(style DEPENDS core accel scalp PRIVATE_LIBS TBB::tbb)
tressel_module(hair DEPENDS core style PRIVATE_LIBS TBB::tbb)
tressel_module(scene DEPENDS core head scalp style hair PRIVATE_LIBS nlohmann_json::nlohmann_json)
tressel_module(render DEPENDS core accel hair scene PRIVATE_LIBS TBB::tbb)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
tressel_module(raster DEPENDS core hair scene PRIVATE_LIBS PkgConfig::EPOXY)
tressel_module(still DEPENDS core accel scene PRIVATE render raster hair)
# image: files and comparisons; its OpenImageIO side is the shared module
# libtressel_oiio.so (src/oiio, image/plugin.h), loaded on the first image read or
# written, so that processes which touch no image do not load OpenImageIO's 260
# shared libraries (0.7 s and 100 MB before main).
tressel_module(image DEPENDS core PRIVATE_LIBS ${CMAKE_DL_LIBS})
target_compile_definitions(tressel_image PRIVATE TRESSEL_PLUGIN_DIR="${CMAKE_BINARY_DIR}")
tressel_module(oiio NO_LIBRARY DEPENDS core image PRIVATE_LIBS PkgConfig::OIIO)
add_library(tressel_oiio MODULE src/oiio/oiio.cpp)
target_include_directories(tressel_oiio PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(tressel_oiio PRIVATE PkgConfig::OIIO glm::glm)
set_target_properties(tressel_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_dependencies(tressel_image tressel_oiio)  # whatever links image gets the module built

# The command (src/cli, an executable rather than a library).
# NO_LIBRARY: only its fences; the executable below links what it declares.
tressel_module(cli NO_LIBRARY PRIVATE still image scene PRIVATE_LIBS CLI11::CLI11 TBB::tbb)
add_executable(tressel src/cli/main.cpp)
target_link_libraries(tressel PRIVATE tressel_still tressel_image tressel_scene CLI11::CLI11 TBB::tbb)

# The fence table: "module: allowed modules | external libraries", one line each.
get_property(modules GLOBAL PROPERTY TRESSEL_MODULES)
set(fences "")
foreach(m ${modules})
  get_property(pub GLOBAL PROPERTY TRESSEL_DEPENDS_${m})
  get_property(priv GLOBAL PROPERTY TRESSEL_PRIVATE_${m})
  get_property(libs GLOBAL PROPERTY TRESSEL_LIBS_${m})
  set(allowed ${m} ${pub} ${priv})
  set(queue ${pub} ${priv})
  while(queue)
    list(POP_FRONT queue d)
    get_property(carried GLOBAL PROPERTY TRESSEL_DEPENDS_${d})
    foreach(c ${carried})
      if(NOT c IN_LIST allowed)
        list(APPEND allowed ${c})
        list(APPEND queue ${c})
      endif()
    endforeach()
  endwhile()
  list(REMOVE_DUPLICATES allowed)
  list(JOIN allowed " " allowed_s)
  list(JOIN pub " " pub_s)
  list(JOIN priv " " priv_s)
  list(JOIN libs " " libs_s)
  string(APPEND fences "${m}: ${allowed_s} | ${pub_s} | ${priv_s} | ${libs_s}\n")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/fences.txt "${fences}")

add_executable(tressel_bench tools/bench/bench.cpp)
target_link_libraries(tressel_bench PRIVATE tressel_render tressel_scene)
add_executable(tressel_model_bench tools/bench/model_bench.cpp)
target_link_libraries(tressel_model_bench PRIVATE tressel_scene)
add_executable(tressel_texel_bench tools/bench/texel_bench.cpp)
target_link_libraries(tressel_texel_bench PRIVATE tressel_still tressel_image tressel_scene)
target_compile_definitions(tressel_texel_bench PRIVATE TRESSEL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_executable(tressel_texel_criteria tools/bench/texel_criteria.cpp)
target_link_libraries(tressel_texel_criteria PRIVATE tressel_scene)
target_compile_definitions(tressel_texel_criteria PRIVATE TRESSEL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_executable(tressel_texel_shadow_probe tools/bench/texel_shadow_probe.cpp)
target_link_libraries(tressel_texel_shadow_probe PRIVATE tressel_render tressel_scene)

if(TRESSEL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(TRESSEL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
