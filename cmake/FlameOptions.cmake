# Compiler warnings, the sanitizer build type and helpers shared by every target.
set(FLAME_WARNINGS -Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND FLAME_WARNINGS -Wshadow=local)  # clang spells it differently
  # GCC 12 at -O2 reports std::string concatenation as an overlapping memcpy (a known false
  # positive, GCC bug 105329); it would fail the Release build under -Werror.
  list(APPEND FLAME_WARNINGS -Wno-restrict)
endif()
if(FLAME_WERROR)
  list(APPEND FLAME_WARNINGS -Werror)
endif()

# "Asan": debug info, AddressSanitizer + UndefinedBehaviorSanitizer. -O1 keeps the numeric tests
# (fluid solver, EM) fast enough for CI while the sanitizers still see every access.
set(CMAKE_CXX_FLAGS_ASAN "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined")
set(CMAKE_C_FLAGS_ASAN "${CMAKE_CXX_FLAGS_ASAN}")
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined")
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined")
# "Tsan": ThreadSanitizer for the threading tests (capture, recording, synthesis).
set(CMAKE_CXX_FLAGS_TSAN "-O1 -g -fno-omit-frame-pointer -fsanitize=thread")
set(CMAKE_C_FLAGS_TSAN "${CMAKE_CXX_FLAGS_TSAN}")
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread")

# "Fuzz" (clang): every library instrumented for coverage-guided fuzzing, with ASan + UBSan.
set(CMAKE_CXX_FLAGS_FUZZ "-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined")
set(CMAKE_C_FLAGS_FUZZ "${CMAKE_CXX_FLAGS_FUZZ}")
set(CMAKE_EXE_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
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
