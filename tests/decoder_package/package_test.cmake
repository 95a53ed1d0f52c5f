# CTest driver (cmake -P): installs the `decoder` component of BUILD_DIR to a fresh prefix, checks that it holds
# the runtime package and nothing else, builds the C consumer of this folder against it with the C compiler only,
# runs it on the golden stream, and checks what the decoder needs at link time and run time.
# Inputs: BUILD_DIR, WORK_DIR, C_COMPILER, GENERATOR, GOLDEN_DIR, NM, READELF.
cmake_minimum_required(VERSION 3.20)
set(prefix ${WORK_DIR}/prefix)
set(consumer ${WORK_DIR}/consumer)
file(REMOVE_RECURSE ${WORK_DIR})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

# 1. The component installs exactly the decoder: header, libraries, package config.
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --component decoder --prefix ${prefix})
file(GLOB_RECURSE installed RELATIVE ${prefix} ${prefix}/*)
foreach(f IN LISTS installed)
  if(NOT f MATCHES "^(include/tdct_decoder\\.h|lib/libtdct_decoder\\.(a|so(\\.[0-9.]+)?)|lib/cmake/gltf_tdct_decoder/gltf_tdct_decoder(Config|ConfigVersion|Targets|Targets-[a-z]+)\\.cmake)$")
    message(FATAL_ERROR "the decoder component installs ${f}, which is not part of the runtime package")
  endif()
endforeach()
foreach(f include/tdct_decoder.h lib/libtdct_decoder.a lib/cmake/gltf_tdct_decoder/gltf_tdct_decoderConfig.cmake
          lib/cmake/gltf_tdct_decoder/gltf_tdct_decoderConfigVersion.cmake)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "the decoder component does not install ${f}")
  endif()
endforeach()

# 2. A C-only project finds the package through CMAKE_PREFIX_PATH alone and links it.
run(${CMAKE_COMMAND} -S ${CMAKE_CURRENT_LIST_DIR} -B ${consumer} -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${consumer})
set(programs ${consumer}/consumer_static)
if(EXISTS ${consumer}/consumer_shared)
  list(APPEND programs ${consumer}/consumer_shared ${prefix}/lib/libtdct_decoder.so)
endif()

# 3. Bit-exact decoding of the golden stream; a mismatch is reported as a failure.
foreach(program IN LISTS programs)
  if(program MATCHES "consumer_")
    run(${program} ${GOLDEN_DIR}/golden_v1_0_grid.tdct ${GOLDEN_DIR}/golden_v1_0_grid.f32)
    string(STRIP "${run_output}" run_output)
    message(STATUS "${run_output}")
    execute_process(COMMAND ${program} ${GOLDEN_DIR}/golden_v1_0_grid.tdct ${GOLDEN_DIR}/golden_v1_0_grid.tdct
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      message(FATAL_ERROR "${program} accepts an output that differs from the expected one")
    endif()
  endif()
endforeach()

# 4. Run-time dependencies: libc, libm and the C++ runtime (libstdc++, libgcc_s), nothing else.
foreach(binary IN LISTS programs)
  run(${READELF} -d ${binary})
  string(REGEX MATCHALL "Shared library: \\[[^]]+\\]" entries "${run_output}")
  set(needed "")
  foreach(entry IN LISTS entries)
    string(REGEX REPLACE "Shared library: \\[(.*)\\]" "\\1" lib "${entry}")
    list(APPEND needed ${lib})
    if(NOT lib MATCHES "^(libc|libm|libstdc\\+\\+|libgcc_s|libtdct_decoder|ld-linux[-a-z0-9_]*)\\.so")
      message(FATAL_ERROR "${binary} needs ${lib}")
    endif()
  endforeach()
  list(JOIN needed " " needed)
  message(STATUS "${binary} needs: ${needed}")
endforeach()

# 5. Built without exceptions and RTTI: no throw, catch or unwind-resume references, no type_info objects.
run(${NM} ${prefix}/lib/libtdct_decoder.a)
string(REGEX MATCHALL "[^\n]*(__cxa_throw|__cxa_begin_catch|__gxx_personality_v0|_Unwind_Resume| _ZTI| _ZTS)[^\n]*"
       forbidden "${run_output}")
if(forbidden)
  message(FATAL_ERROR "libtdct_decoder.a uses exceptions or RTTI:\n${forbidden}")
endif()
# 6. Nothing from the C++ runtime either: the static library links into a C program with -lm alone.
run(${NM} -u -C ${prefix}/lib/libtdct_decoder.a)
string(REGEX MATCHALL "U (operator [a-z]+|std::[^\n]+|__cxa_[a-z_]+)" cxx_runtime "${run_output}")
if(cxx_runtime)
  list(REMOVE_DUPLICATES cxx_runtime)
  list(JOIN cxx_runtime ", " cxx_runtime)
  message(FATAL_ERROR "libtdct_decoder.a needs the C++ runtime: ${cxx_runtime}")
endif()
