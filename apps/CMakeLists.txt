# `rangenav --version`: the project version, plus the commit when configured inside a git checkout
# (without git, or outside a checkout, the version alone). The build re-configures when the
# checkout's HEAD moves, so the commit stays current; only version.cpp depends on the header.
set(RANGENAV_GIT_COMMIT "")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE RANGENAV_GIT_COMMIT
    RESULT_VARIABLE git_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT git_rc EQUAL 0)
    set(RANGENAV_GIT_COMMIT "")
  else()
    execute_process(COMMAND ${GIT_EXECUTABLE} diff-index --quiet HEAD --
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} RESULT_VARIABLE git_dirty ERROR_QUIET)
    if(NOT git_dirty EQUAL 0)
      set(RANGENAV_GIT_COMMIT "${RANGENAV_GIT_COMMIT}-dirty")
    endif()
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --absolute-git-dir
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE git_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(EXISTS "${git_dir}/logs/HEAD")
      set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${git_dir}/logs/HEAD")
    endif()
  endif()
endif()
configure_file(Version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apps/GeneratedVersion.hpp @ONLY)

add_executable(rangenav main.cpp version.cpp Console.cpp CliFiles.cpp cmd_io.cpp cmd_demo.cpp cmd_targets.cpp cmd_navigate.cpp cmd_calibrate.cpp cmd_render.cpp cmd_pipeline.cpp cmd_batch.cpp Signals.cpp)
target_link_libraries(rangenav PRIVATE rangenav::sim rangenav::io rangenav::filters rangenav::camera rangenav::calibration rangenav::pipeline rangenav::planning rangenav::navigation rangenav::viz
  CLI11::CLI11 nlohmann_json::nlohmann_json rangenav_warnings)
target_include_directories(rangenav PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
install(TARGETS rangenav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
