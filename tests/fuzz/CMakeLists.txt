# libFuzzer targets (configure with clang++ and -DTRESSEL_FUZZ=ON; tools/fuzz does).
# The libraries are built with -fsanitize=fuzzer-no-link,address,undefined by
# the top-level CMakeLists.txt; each target links the fuzzer's main.
foreach(target scene head_obj scalp_obj cyhair info)
  add_executable(fuzz_${target} ${target}_fuzz.cpp)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
target_link_libraries(fuzz_scene PRIVATE tressel_scene)
target_link_libraries(fuzz_head_obj PRIVATE tressel_head)
target_link_libraries(fuzz_scalp_obj PRIVATE tressel_scalp tressel_accel)
target_link_libraries(fuzz_cyhair PRIVATE tressel_hair)
target_link_libraries(fuzz_info PRIVATE tressel_scene tressel_hair TBB::tbb)
target_compile_definitions(fuzz_info PRIVATE TRESSEL_FUZZ_FILES="${CMAKE_CURRENT_SOURCE_DIR}/files")
