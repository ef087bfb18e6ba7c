cmake_minimum_required(VERSION 3.22)
project(cutcell VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# -O2, not CMake's default -O3: GCC 12.2's -O3 vectorizer was seen here to skip the float rounding
# of the last elements of a loop over coordinates (test StlReader.AsciiAndBinary... caught it).
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# The cutcell command is linked statically (glibc, libstdc++, GMP, MPFR, Boost): a run starts the
# process twice (src/cli/large_pages.cpp), and the dynamic loader took about 2 ms each time; GMP's
# calls (the union's and the exact path's rationals) go through no PLT. A/B in one loop (15
# rounds, 129,500 cells, wall of the whole command): pulley 78.7 -> 72.6 ms, turbine 53.8 -> 48.5,
# the casting set 187.6 -> 173.5 (its union -11 ms). The libraries are then found as archives for
# every target (the tests link them too, against a shared glibc). Off for the sanitizer builds.
option(CUTCELL_STATIC_CLI "Link the cutcell command statically" ON)
if(CMAKE_EXE_LINKER_FLAGS MATCHES "sanitize")
  set(CUTCELL_STATIC_CLI OFF)
endif()
if(CUTCELL_STATIC_CLI)
  set(Boost_USE_STATIC_LIBS ON)
  set(cutcell_library_suffixes ${CMAKE_FIND_LIBRARY_SUFFIXES})
  set(CMAKE_FIND_LIBRARY_SUFFIXES .a)
endif()
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(CGAL 5.5 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GMP REQUIRED IMPORTED_TARGET gmp gmpxx)
if(CUTCELL_STATIC_CLI)
  set(CMAKE_FIND_LIBRARY_SUFFIXES ${cutcell_library_suffixes})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# Every function starts on a cache line (GCC's default: 16 bytes), so that where a hot loop lies
# against the cache lines and the decoder's windows no longer depends on the size of unrelated
# code before it in the static command: a change to the OBJ/OFF readers (160 bytes less code)
# moved the self-intersection test's functions by 160 bytes and slowed the pulley's validation
# from 17 to 22 ms (15 of 15 rounds); aligned, both layouts validate in 17 ms. Aligning loops to 32
# bytes on top gained nothing (A/B, 15 rounds, three models).
add_compile_options(-falign-functions=64)
# CGAL's own precondition checks stay on in Debug; in Release they cost a lot in the union/validation.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)

# --- the parts that need CGAL: the intersection checks and the union -------------------
# Kept in their own object library so that only these translation units pay for CGAL's headers
# (precompiled once); they are linked into the one cutcell library below.
add_library(cutcell_cgal OBJECT
  src/geometry/intersections.cpp
  src/geometry/union.cpp
  src/geometry/contact_union.cpp
)
target_include_directories(cutcell_cgal PRIVATE include src)
target_link_libraries(cutcell_cgal PRIVATE CGAL::CGAL)
target_precompile_headers(cutcell_cgal PRIVATE src/geometry/cgal_pch.hpp)

# --- the exact path: exact recomputation and the Nef verification (GMP rationals, CGAL Nef) ----------
add_library(cutcell_exact OBJECT
  src/exact/exact_cells.cpp
  src/exact/nef_oracle.cpp
)
target_include_directories(cutcell_exact PRIVATE include src)
target_link_libraries(cutcell_exact PRIVATE CGAL::CGAL PkgConfig::GMP)

# --- the library: every stage, no CGAL headers outside the files above -----------------------------
add_library(cutcell_lib STATIC
  src/io/text.cpp
  src/io/stl_reader.cpp
  src/io/polygon_reader.cpp
  src/io/read_model.cpp
  src/io/weld.cpp
  src/io/atomic_file.cpp
  src/io/writers.cpp
  src/geometry/predicates.cpp
  src/geometry/topology.cpp
  src/geometry/slivers.cpp
  src/mesh/grid.cpp
  src/mesh/zeroed_memory.cpp
  src/mesh/crossings.cpp
  src/mesh/candidates.cpp
  src/mesh/clip.cpp
  src/mesh/fractions.cpp
  src/threads.cpp
  src/mesher.cpp
  src/io/ccm_reader.cpp
  src/post/fill.cpp
  src/post/fill_reader.cpp
  src/post/asm.cpp
  $<TARGET_OBJECTS:cutcell_cgal>
  $<TARGET_OBJECTS:cutcell_exact>
)
target_include_directories(cutcell_lib PUBLIC include PRIVATE src)
target_link_libraries(cutcell_lib PUBLIC PkgConfig::GMP CGAL::CGAL)

add_executable(cutcell src/cli/main.cpp src/cli/mesh_command.cpp src/cli/post_commands.cpp src/cli/large_pages.cpp)
target_include_directories(cutcell PRIVATE src)
target_link_libraries(cutcell PRIVATE cutcell_lib Boost::program_options)
if(CUTCELL_STATIC_CLI)
  target_link_options(cutcell PRIVATE -static)
  # CGAL's lazy exact values are taken through std::call_once; src/cli/once.cpp says why its
  # pthread_once replaces glibc's in the command.
  target_sources(cutcell PRIVATE src/cli/once.cpp)
  target_link_options(cutcell PRIVATE -Wl,--wrap=pthread_once)
endif()

# Our own switch: CGAL's package configuration sets BUILD_TESTING off in the cache.
option(CUTCELL_TESTS "Build the test suite" ON)
if(CUTCELL_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

# Benchmarks of the hot kernels (Google Benchmark); scripts/bench runs them.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(cutcell_bench test/bench/kernels.cpp)
  target_link_libraries(cutcell_bench PRIVATE cutcell_lib benchmark::benchmark)
  target_compile_definitions(cutcell_bench PRIVATE CUTCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
