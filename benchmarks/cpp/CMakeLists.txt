# The C++ side of docs/performance.md section 5: simulate() timed from C++, with output on
# the 6001-point grid and with a single output point (the integration alone). Consumes an
# installed auvtrack like examples/cpp:
#   cmake -S benchmarks/cpp -B build/bench-cpp -DCMAKE_BUILD_TYPE=Release \
#         -DCMAKE_PREFIX_PATH=<auvtrack install prefix>
#   cmake --build build/bench-cpp && ./build/bench-cpp/bench_simulate [repeats]
# bench_batch: run_batch() on 1 and N threads against N processes (the campaigns' scaling):
#   ./build/bench-cpp/bench_batch [runs per worker] [workers]
cmake_minimum_required(VERSION 3.18)
project(auvtrack_bench_cpp LANGUAGES CXX)

find_package(auvtrack 0.1 CONFIG REQUIRED)

add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE auvtrack::auvtrack)

add_executable(bench_batch bench_batch.cpp)
target_link_libraries(bench_batch PRIVATE auvtrack::auvtrack)
