# Compiler warnings, the sanitizer build type and helpers shared by every target.
set(FLAME_WARNINGS -Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND FLAME_WARNINGS -Wshadow=local)  # clang spells it differently
  # GCC 12 at -O2 reports std::string concatenation as an overlapping memcpy (a known false
  # positive, GCC bug 105329); it would fail the Release build under -Werror.
  list(APPEND FLAME_WARNINGS -Wno-restrict)
endif()
# Release builds are made on the machine that runs them (scripts/studio, scripts/bench): let the
# compiler use its vector units (AVX2 and FMA for Eigen's products: em-kalman runs in 0.46 s
# instead of 0.76 s). AVX-512 stays off: it is no faster here, and GCC 12 warns falsely inside its
# intrinsics under Eigen. Every target of a build gets the same flags, so Eigen's objects agree on
# alignment. Turn it off for a binary meant for other machines.
option(FLAME_NATIVE "Release builds: optimise for the building machine's CPU (-march=native)" ON)
if(FLAME_NATIVE AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=native -mno-avx512f" FLAME_HAVE_MARCH_NATIVE)
  if(FLAME_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native -mno-avx512f)
  endif()
endif()

if(FLAME_WERROR)
  list(APPEND FLAME_WARNINGS -Werror)
endif()

# "Asan": line tables, AddressSanitizer + UndefinedBehaviorSanitizer. -O1 keeps the numeric tests
# (fluid solver, EM) fast enough for CI while the sanitizers still see every access. -g1 (function
# names and line numbers, no variable locations) is all a sanitizer report needs, and compiles in
# 0.61x the CPU time of -g (core/model/ModelFile.cpp: 37 s against 60 s with GCC 12): the test
# build is most of scripts/test's time. Configure with CMAKE_CXX_FLAGS=-g for a debugger session.
# With clang, Eigen's own code is left uninstrumented (cmake/sanitizer-ignorelist.txt says why): the
# learning tests then run 3.7x faster (Regularisation.Recovery… and Learners.Condensation…: 84 s to
# 23 s), every line of ours still checked.
set(FLAME_SANITIZER_IGNORE "")
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # clang 14 takes the old spelling too, and ccache 4.7 hashes the file's contents only under it
  # (-fsanitize-ignorelist= would be hashed as text: an edited list would reuse stale objects).
  # ccache also hashes the argument as written, and does not make this one relative to its base
  # folder: with an absolute path every clone missed the cache (a clean-clone CI rebuilt all). Ninja
  # runs every command in the build folder, so it is given relative to that.
  set(ignorelist "${CMAKE_CURRENT_LIST_DIR}/sanitizer-ignorelist.txt")
  if(CMAKE_GENERATOR MATCHES "Ninja")
    file(RELATIVE_PATH ignorelist "${CMAKE_BINARY_DIR}" "${ignorelist}")
  endif()
  set(FLAME_SANITIZER_IGNORE " -fsanitize-blacklist=${ignorelist}")
endif()
set(CMAKE_CXX_FLAGS_ASAN
    "-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined${FLAME_SANITIZER_IGNORE}")
set(CMAKE_C_FLAGS_ASAN "${CMAKE_CXX_FLAGS_ASAN}")
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined")
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined")
# "Tsan": ThreadSanitizer for the threading tests (capture, recording, synthesis).
set(CMAKE_CXX_FLAGS_TSAN "-O1 -g1 -fno-omit-frame-pointer -fsanitize=thread")
set(CMAKE_C_FLAGS_TSAN "${CMAKE_CXX_FLAGS_TSAN}")
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread")
set(CMAKE_SHARED_LINKER_FLAGS_TSAN "-fsanitize=thread")

# "Fuzz" (clang): every library instrumented for coverage-guided fuzzing, with ASan + UBSan.
set(CMAKE_CXX_FLAGS_FUZZ
    "-O1 -gline-tables-only -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined${FLAME_SANITIZER_IGNORE}")
set(CMAKE_C_FLAGS_FUZZ "${CMAKE_CXX_FLAGS_FUZZ}")
set(CMAKE_EXE_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined")
set(CMAKE_SHARED_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache, where installed, keeps compiled objects across build folders and clones: relative to the
# source folder and without the build folder in the hash, so that a fresh clone on the same machine
# (CI) or a second work tree reuses them. FLAME_CCACHE=OFF compiles everything afresh.
option(FLAME_CCACHE "Compile through ccache when it is installed" ON)
find_program(FLAME_CCACHE_PROGRAM ccache)
if(FLAME_CCACHE AND FLAME_CCACHE_PROGRAM)
  set(FLAME_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime ${FLAME_CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${FLAME_LAUNCHER})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FLAME_LAUNCHER})
endif()

find_program(FLAME_LLD ld.lld)
if(FLAME_LLD)
  add_link_options(-fuse-ld=lld)
endif()

# flame_library(NAME SOURCES... ) — a static library whose headers are included as "<module>/<File>.h".
function(flame_target_defaults target)
  target_compile_options(${target} PRIVATE ${FLAME_WARNINGS})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()
