# SPH_SLIP tests: C++ (Debian's GoogleTest) against the real liblammps of
# cmake/build.sh, and the Python tests (pytest on Debian's python3), all
# registered in CTest. Configured by cmake/run_tests.sh.
cmake_minimum_required(VERSION 3.16)
project(sph_slip_tests CXX)

set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(LAMMPS_SOURCE_DIR "" CACHE PATH "src/ of the LAMMPS copy that was built")
set(LAMMPS_BINARY_DIR "" CACHE PATH "LAMMPS build directory (liblammps.so)")
set(LAMMPS_VERSION_NUMBER "" CACHE STRING "YYYYMMDD of that tree")
set(SPH_SLIP_PYTHON /usr/bin/python3 CACHE FILEPATH "Debian's python3")
set(SPH_SLIP_ENV "" CACHE STRING "environment for tests (PATH, PYTHONPATH, ...)")

find_package(GTest REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
find_library(LAMMPS_LIB lammps PATHS ${LAMMPS_BINARY_DIR} NO_DEFAULT_PATH REQUIRED)

enable_testing()
set(SPH_SLIP_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../src/SPH_SLIP)

function(sph_slip_gtest name)
  add_executable(${name} ${name}.cpp lammps_fixture.cpp)
  target_include_directories(${name} PRIVATE ${LAMMPS_SOURCE_DIR} ${LAMMPS_BINARY_DIR}/styles
                             ${SPH_SLIP_SRC} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE LAMMPS_EXCEPTIONS SPH_SLIP_LAMMPS_VERSION=${LAMMPS_VERSION_NUMBER}
                             LAMMPS_SMALLBIG)
  target_link_libraries(${name} PRIVATE ${LAMMPS_LIB} MPI::MPI_CXX GTest::gtest)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${SPH_SLIP_ENV}")
endfunction()

sph_slip_gtest(test_kernel)
sph_slip_gtest(test_pair_tvf)

# one CTest entry per Python test file (python.<file>), so that a failure
# names itself and ctest -j can run files side by side; -R python runs them all
file(GLOB SPH_SLIP_PYTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
foreach(pyfile ${SPH_SLIP_PYTESTS})
  get_filename_component(stem ${pyfile} NAME_WE)
  string(REGEX REPLACE "^test_" "" stem ${stem})
  add_test(NAME python.${stem} COMMAND ${SPH_SLIP_PYTHON} -m pytest -q -p no:cacheprovider ${pyfile}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.${stem} PROPERTIES ENVIRONMENT "${SPH_SLIP_ENV}" TIMEOUT 3000)
endforeach()
