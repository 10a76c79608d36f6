# Traversability grids (image and ground), the corridor and the STOP
# decision: on-board code, Eigen only.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(synet_grid STATIC grid.cpp ground_projection.cpp stop_decision.cpp safety_monitor.cpp)
target_include_directories(synet_grid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(synet_grid PUBLIC Eigen3::Eigen)
synet_set_warnings(synet_grid)
