# The AVX2 kernel's object (src/sim/batch_kernel_avx2.cpp) may define, for
# the linker to merge with other objects' copies (weak, vague-linkage or
# unique symbols), only what is its own: instantiations on an xsimd
# architecture above the SSE2 baseline (avx2, and in unoptimised builds the
# sse3 … sse4_2, avx halves xsimd builds it from, which no baseline object
# instantiates) or names renamed for it. Anything else could be an AVX2 copy of an inline
# function that SSE2-only code also calls, which the linker may pick.
# Eigen's empty constructors of its index constants (Eigen::all, Eigen::last)
# appear in unoptimised builds and hold no vector instruction; they are allowed.
# Usage: cmake -DNM=nm -DOBJECTS=<the kneectl_sim objects> -P batch_avx2_symbols.cmake
set(object "")
foreach(o IN LISTS OBJECTS)
  if(o MATCHES "batch_kernel_avx2\\.cpp\\.o(bj)?$")
    set(object "${o}")
  endif()
endforeach()
if(object STREQUAL "")
  message(FATAL_ERROR "no batch_kernel_avx2 object among: ${OBJECTS}")
endif()
execute_process(COMMAND ${NM} -C "${object}" OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${object}")
endif()
string(REPLACE "\n" ";" lines "${symbols}")
set(bad "")
set(checked 0)
foreach(line IN LISTS lines)
  if(line MATCHES "^[0-9a-f]* *([WVu]) (.*)$")
    set(name "${CMAKE_MATCH_2}")
    math(EXPR checked "${checked} + 1")
    if(name MATCHES "xsimd::(avx|fma3|sse3|ssse3|sse4_1|sse4_2)" OR name MATCHES "kneectl_avx2_" OR name STREQUAL "DW.ref.__gxx_personality_v0"
       OR name MATCHES "^Eigen::(internal::all_t|internal::FixedInt<[0-9]+>|symbolic::)")
      continue()
    endif()
    list(APPEND bad "${name}")
  endif()
endforeach()
if(bad)
  string(REPLACE ";" "\n  " text "${bad}")
  message(FATAL_ERROR "the AVX2 kernel's object shares these symbols with other objects:\n  ${text}")
endif()
message(STATUS "${object}: ${checked} mergeable symbols, all the AVX2 kernel's own")
