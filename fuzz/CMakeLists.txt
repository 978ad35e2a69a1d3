# libFuzzer targets, one per parser (RANGENAV_FUZZ=ON with clang; see docs/fuzzing.md). The
# libraries are built with -fsanitize=fuzzer-no-link,address,undefined by the top-level
# CMakeLists.txt; the targets link libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RANGENAV_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
endif()

# RANGENAV_FUZZ_COVERAGE (make fuzz-coverage, build-fuzz-cov/): the files that interpret the
# bytes also get clang's source-based coverage (-fprofile-instr-generate -fcoverage-mapping), the
# others keep exactly the flags of build-fuzz/, so ccache serves them. scripts/fuzz-coverage.sh
# runs each target once over its corpus and reports the line coverage of these files per target.
if(RANGENAV_FUZZ_COVERAGE)
  set(rangenav_parser_sources
    io:UsfIO.cpp io:PgmIO.cpp io:PcdIO.cpp io:Detail.cpp io:Describe.cpp io:RangeIO.cpp io:CloudFile.cpp
    mapping:MapIO.cpp camera:ModelConfig.cpp calibration:Manifest.cpp calibration:Csv.cpp
    pipeline:Pipeline.cpp pipeline:Params.cpp sim:Scene.cpp navigation:World.cpp core:Yaml.cpp)
  foreach(entry ${rangenav_parser_sources})
    string(REPLACE ":" ";" parts ${entry})
    list(GET parts 0 dir)
    list(GET parts 1 file)
    set_property(SOURCE ${PROJECT_SOURCE_DIR}/${dir}/${file} DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}
      APPEND PROPERTY COMPILE_OPTIONS -fprofile-instr-generate -fcoverage-mapping)
  endforeach()
  add_link_options(-fprofile-instr-generate)  # the profile runtime, for every executable below
endif()

add_library(rangenav_fuzz_util STATIC FuzzUtil.cpp)
target_link_libraries(rangenav_fuzz_util PUBLIC rangenav::core PRIVATE rangenav_warnings)

# rangenav_add_fuzzer(NAME LIBS...): fuzz/NAME.cpp -> build-fuzz/fuzz/NAME.
set(RANGENAV_FUZZERS "")
function(rangenav_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rangenav_fuzz_util ${ARGN} rangenav_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(RANGENAV_FUZZERS ${RANGENAV_FUZZERS} ${name} PARENT_SCOPE)
endfunction()

rangenav_add_fuzzer(fuzz_usf rangenav::io)
rangenav_add_fuzzer(fuzz_pcd rangenav::io)
rangenav_add_fuzzer(fuzz_pgm rangenav::io rangenav::mapping)
rangenav_add_fuzzer(fuzz_model_yaml rangenav::calibration)
rangenav_add_fuzzer(fuzz_pipeline_yaml rangenav::pipeline)
rangenav_add_fuzzer(fuzz_calibration_manifest rangenav::calibration)
rangenav_add_fuzzer(fuzz_validation_manifest rangenav::calibration)
rangenav_add_fuzzer(fuzz_target_csv rangenav::calibration)
rangenav_add_fuzzer(fuzz_scene_yaml rangenav::sim)
rangenav_add_fuzzer(fuzz_world_yaml rangenav::navigation)
rangenav_add_fuzzer(fuzz_ros_map rangenav::navigation rangenav::mapping)
rangenav_add_fuzzer(fuzz_movingai_map rangenav::navigation rangenav::mapping)

# The seed generator: small valid inputs written by our own writers (fuzz/make_seeds.cpp).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE rangenav::io rangenav::calibration rangenav::mapping rangenav::sim
  rangenav_warnings)

add_custom_target(fuzzers DEPENDS ${RANGENAV_FUZZERS} fuzz_make_seeds)
