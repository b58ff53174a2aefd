# One helper registers a test executable with its CTest label.
include(GoogleTest)
find_package(GTest REQUIRED)

function(ngf_test name label)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE ngf_core GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS ${label} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endfunction()

ngf_test(test_rheology unit)
ngf_test(test_hdf5_writer unit)
target_include_directories(test_hdf5_writer SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_hdf5_writer PRIVATE ${HDF5_C_LIBRARIES})
ngf_test(test_jacobian unit)
