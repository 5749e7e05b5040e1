kneectl_add_gtest(realtime_tests allocation_test.cpp)
# The file replaces the global operator new/delete with malloc/free; GCC's
# new/delete pairing check does not know they are replacements.
target_compile_options(realtime_tests PRIVATE -Wno-mismatched-new-delete)

# Every public C++ header must stand alone and compile without exceptions or
# RTTI; one generated translation unit per header.
file(GLOB kneectl_public_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/kneectl/*.hpp)
set(header_tus "")
foreach(header IN LISTS kneectl_public_headers)
  get_filename_component(stem ${header} NAME_WE)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_${stem}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"kneectl/${stem}.hpp\"\n")
  list(APPEND header_tus ${tu})
endforeach()
add_library(core_no_exceptions OBJECT instantiate.cpp ${header_tus})
target_link_libraries(core_no_exceptions PRIVATE kneectl::core kneectl_warnings)
target_compile_options(core_no_exceptions PRIVATE -fno-exceptions -fno-rtti)
# A test that fails if they stop compiling: building the object library is the check.
add_test(NAME core_headers_compile_without_exceptions_or_rtti
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target core_no_exceptions)
