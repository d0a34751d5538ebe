# A program outside the tree that links the installed engine (sdk_check.sh builds it).
cmake_minimum_required(VERSION 3.25)
project(interfero_sdk_host CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(Interfero REQUIRED)
add_executable(sdk_host main.cpp)
target_link_libraries(sdk_host PRIVATE Interfero::engine Interfero::app)
