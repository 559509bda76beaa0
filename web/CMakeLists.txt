# saic-web: the live view (README.md in this folder). The page's files (page/) are built into the
# binary, so that it serves them from any working directory and an image needs only the binary;
# Chart.js comes from Debian's libjs-chart.js at run time.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# page_assets.cc: every file of page/ as a string (regenerated when a file changes).
set(page_files index.html app.js style.css)
set(page_types "text/html" "application/javascript" "text/css")
set(page_cc "// Generated from web/page/ by web/CMakeLists.txt: do not edit.\n#include \"server.h\"\n\nnamespace saic::web {\n\n")
set(page_table "const PageFile kPageFiles[] = {\n")
set(page_n 0)
foreach(file type IN ZIP_LISTS page_files page_types)
  set(path ${CMAKE_CURRENT_SOURCE_DIR}/page/${file})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${path})
  file(READ ${path} body)
  string(MAKE_C_IDENTIFIER "${file}" id)
  string(APPEND page_cc "static const char k_${id}[] = R\"saicpage(${body})saicpage\";\n")
  if(file STREQUAL index.html)
    string(APPEND page_table "    {\"/\", \"${type}\", k_${id}},\n")
  endif()
  string(APPEND page_table "    {\"/${file}\", \"${type}\", k_${id}},\n")
  math(EXPR page_n "${page_n} + 1")
endforeach()
math(EXPR page_n "${page_n} + 1")  # "/" too
string(APPEND page_cc "\n${page_table}};\nconst int kNumPageFiles = ${page_n};\n\n}  // namespace saic::web\n")
# (written as is, no substitution; copied only when it changed, so that nothing rebuilds for nothing)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc.new "${page_cc}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc.new
               ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc COPYONLY)

# saic_web: the view, the DDS side and the HTTP side (tests/web links it too).
add_library(saic_web STATIC access.cc json.cc view.cc web_node.cc server.cc
                            ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc)
add_library(saic::web ALIAS saic_web)
target_include_directories(saic_web PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(saic_web PUBLIC saic::node PkgConfig::HTTPLIB spdlog::spdlog)
saic_set_warnings(saic_web)

add_executable(saic-web main.cc)
target_link_libraries(saic-web PRIVATE saic::web)
saic_set_warnings(saic-web)
