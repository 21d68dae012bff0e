cmake_minimum_required(VERSION 3.25)
project(maskslam_consumer LANGUAGES CXX)
find_package(maskslam REQUIRED)
add_executable(consumer main.cpp)
# The SLAM core, and the rendered worlds this program tracks.
target_link_libraries(consumer PRIVATE maskslam::maskslam maskslam::sim)
