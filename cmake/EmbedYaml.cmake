# rangenav_embed_yaml(<out_var> <delimiter> <file>...): C++ initializer lines
#   {"<name>", "<path relative to the project>", R"<delimiter>(<text>)<delimiter>"},
# one per file (<name> = the file name without .yaml), for the built-in profiles and scenes that
# are compiled into the program from configs/. The build reconfigures when a file changes.
function(rangenav_embed_yaml out_var delimiter)
  set(entries "")
  foreach(file ${ARGN})
    get_filename_component(name ${file} NAME_WE)
    file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${file})
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
    file(READ ${file} text)
    string(FIND "${text}" ")${delimiter}\"" bad_delimiter)
    if(NOT bad_delimiter EQUAL -1)
      message(FATAL_ERROR "${file} contains the raw-string delimiter )${delimiter}\"")
    endif()
    string(APPEND entries "    {\"${name}\", \"${rel}\", R\"${delimiter}(${text})${delimiter}\"},\n")
  endforeach()
  set(${out_var} "${entries}" PARENT_SCOPE)
endfunction()
