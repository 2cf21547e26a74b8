cmake_minimum_required(VERSION 3.22)
project(auvsurvey VERSION 0.1.0
        DESCRIPTION "Multi-altitude, multi-sensor AUV survey planning and processing tools"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(AUVSURVEY_BUILD_TESTS "Build the unit, command-line and man-page tests" ON)
option(AUVSURVEY_BUILD_BENCHMARKS "Build the benchmarks in tests/bench" ON)
set(AUVSURVEY_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
# libFuzzer targets for every reader (tests/fuzz/README.md); needs clang.
option(AUVSURVEY_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(AUVSURVEY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(AUVSURVEY_SANITIZE)
  # -O1 whatever the build type: the sanitized suite must fit CI's time limit,
  # and -O2's inlining makes reports harder to read for little speed.
  add_compile_options(-fsanitize=${AUVSURVEY_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O1)
  add_link_options(-fsanitize=${AUVSURVEY_SANITIZE})
endif()
if(AUVSURVEY_FUZZ OR AUVSURVEY_SANITIZE MATCHES "address")
  # Under ASan, Eigen stops trusting malloc's alignment and frees its aligned
  # blocks by an offset it stored before them (Eigen/src/Core/util/Memory.h),
  # while Debian's PCL, built without ASan, allocates them with plain malloc:
  # a cloud PCL filled and our code frees (voxel_downsample's, inlined at
  # -O1) was a heap-buffer-overflow report. ASan's malloc is 16-byte aligned
  # on x86-64 as glibc's is, so every target frees as PCL does.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Debug sections are most of a build's disk (CGAL's and PCL's templates): 1.4 GB
# of the build, 149 MB of libauvsurvey_eval alone. Compressed, they take a sixth
# as much, so a build fits a nearly full disk (CI once ran out of space here).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-gz=zlib AUVSURVEY_HAVE_COMPRESSED_DEBUG)
if(AUVSURVEY_HAVE_COMPRESSED_DEBUG)
  add_compile_options($<$<CONFIG:Debug,RelWithDebInfo>:-gz=zlib>)
  add_link_options($<$<CONFIG:Debug,RelWithDebInfo>:-gz=zlib>)
endif()

include(GNUInstallDirs)

# PCL drags in VTK, Qt and OpenNI; link only the libraries actually used.
add_link_options(LINKER:--as-needed)

# Every dependency comes from a Debian 12 package (scripts/install-deps.sh).
find_package(octomap REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search filters features surface registration)
find_package(CGAL REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(GDAL REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
# binary_compressed PCD is LZF; liblzf is the library PCL's copy came from.
find_path(LZF_INCLUDE_DIR liblzf/lzf.h REQUIRED)
find_library(LZF_LIBRARY lzf REQUIRED)

add_subdirectory(lib)
add_subdirectory(tools)
add_subdirectory(man)

if(AUVSURVEY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AUVSURVEY_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
