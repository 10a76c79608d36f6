# Traversability grids (image and ground), the corridor and the STOP
# decision: on-board code, Eigen only.
#
# Eigen is header-only and the same for every architecture. A cross build's
# find_package looks only inside the target sysroot, where Debian's
# libeigen3-dev (installed for the host) is not, so fall back to the host's
# headers there.
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  find_path(SYNET_EIGEN3_INCLUDE Eigen/Core PATHS /usr/include/eigen3 /usr/local/include/eigen3 NO_CMAKE_FIND_ROOT_PATH)
  if(NOT SYNET_EIGEN3_INCLUDE)
    message(FATAL_ERROR "Eigen 3 not found: apt-get install libeigen3-dev (scripts/install_deps.sh does)")
  endif()
  add_library(Eigen3::Eigen INTERFACE IMPORTED)
  set_target_properties(Eigen3::Eigen PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${SYNET_EIGEN3_INCLUDE})
endif()
add_library(synet_grid STATIC grid.cpp ground_projection.cpp stop_decision.cpp safety_monitor.cpp)
target_include_directories(synet_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(synet_grid PUBLIC Eigen3::Eigen)
synet_set_warnings(synet_grid)
