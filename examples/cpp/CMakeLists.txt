# A standalone project that consumes an installed auvtrack:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<auvtrack install prefix>
#   cmake --build build-example && ./build-example/paper_scenario && ./build-example/batch_study
cmake_minimum_required(VERSION 3.18)
project(auvtrack_example LANGUAGES CXX)  # the package config enables C itself where MPI needs it

find_package(auvtrack 0.1 CONFIG REQUIRED)

add_executable(paper_scenario paper_scenario.cpp)
target_link_libraries(paper_scenario PRIVATE auvtrack::auvtrack)

add_executable(batch_study batch_study.cpp)
target_link_libraries(batch_study PRIVATE auvtrack::auvtrack)
