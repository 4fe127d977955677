# Fails if the bare-metal link contains an allocator, exception machinery or thread-safe-static
# guards. Run as: cmake -DNM=<nm> -DELF=<file> -P check_symbols.cmake
execute_process(COMMAND ${NM} ${ELF} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${ELF}")
endif()
# Mangled operator new/new[]/delete/delete[] are _Znw*, _Zna*, _Zdl*, _Zda*.
set(forbidden "^(malloc|_malloc_r|free|_free_r|calloc|_calloc_r|realloc|_realloc_r|_sbrk|_sbrk_r|_Znw[jm].*|_Zna[jm].*|_Zdl.*|_Zda.*|__cxa_guard_.*|__cxa_throw|__cxa_allocate_exception)$")
string(REPLACE "\n" ";" lines "${symbols}")
set(hits "")
foreach(line IN LISTS lines)
  # nm lines: "<address> <type> <name>" or "         U <name>".
  string(REGEX MATCH "[^ ]+$" name "${line}")
  if(name MATCHES "${forbidden}")
    list(APPEND hits "${line}")
  endif()
endforeach()
if(hits)
  list(JOIN hits "\n  " text)
  message(FATAL_ERROR "forbidden symbols in ${ELF}:\n  ${text}")
endif()
message(STATUS "no allocator, exception or static-guard symbols in ${ELF}")
