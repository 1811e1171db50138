# The `smap` command links Ceres' dependencies statically: glog, gflags, SuiteSparse and
# OpenBLAS (with its Fortran runtime), and libstdc++. Loading them as shared objects costs
# every process ~11 ms before main(), the dynamic loader resolving OpenBLAS' 14 000 symbol
# relocations across 26 objects (perf; bench/RESULTS.md "Process start"), which is most of
# a small graph's whole run. A target opts in with smap_link_static_dependencies(target);
# the library targets, the tests and the Python module keep the shared objects (a module
# cannot hold the non-PIC parts, and the tests check the libblas.so.3 binding).
#
# Debian's Ceres config names the shared objects in Ceres::ceres' INTERFACE_LINK_LIBRARIES;
# that list becomes a choice on the consuming target's SMAP_STATIC_DEPENDENCIES property.
option(SMAP_STATIC_CLI "Link the smap command against static Ceres dependencies and OpenBLAS" ON)
if(SMAP_STATIC_CLI AND CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  # The sanitizers' runtime must interpose malloc and operator new on shared libraries.
  message(STATUS "smap: sanitizer build, the smap command links the shared libraries")
  set(SMAP_STATIC_CLI OFF)
endif()

set(SMAP_STATIC_CLI_READY OFF)
if(SMAP_STATIC_CLI)
  set(_smap_missing "")
  foreach(_lib glog gflags spqr cxsparse cholmod amd camd ccolamd colamd suitesparseconfig)
    find_library(SMAP_STATIC_${_lib} NAMES lib${_lib}.a)
    if(NOT SMAP_STATIC_${_lib})
      list(APPEND _smap_missing lib${_lib}.a)
    endif()
  endforeach()
  # Debian's libopenblas-pthread-dev: the pthread OpenBLAS the libblas.so.3 alternative runs.
  find_library(SMAP_STATIC_openblas NAMES libopenblas.a PATH_SUFFIXES openblas-pthread)
  find_library(SMAP_SHARED_metis NAMES metis libmetis.so.5)  # no static metis in Debian
  # glog's libunwind and the liblzma it reads compressed debug sections with (libunwind-dev
  # depends on liblzma-dev). Not position independent, linkable since the executable has a
  # fixed address (-no-pie below); as shared objects they cost each process ~1 ms (two more
  # objects to map and relocate: bench/RESULTS.md "Process start").
  find_library(SMAP_STATIC_unwind NAMES libunwind.a)
  find_library(SMAP_STATIC_lzma NAMES liblzma.a)
  foreach(_var SMAP_STATIC_openblas SMAP_SHARED_metis SMAP_STATIC_unwind SMAP_STATIC_lzma)
    if(NOT ${_var})
      list(APPEND _smap_missing ${_var})
    endif()
  endforeach()
  foreach(_lib gfortran quadmath gomp gcc_eh)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${_lib}.a
                    OUTPUT_VARIABLE SMAP_STATIC_${_lib} OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${SMAP_STATIC_${_lib}}" OR NOT EXISTS "${SMAP_STATIC_${_lib}}")
      list(APPEND _smap_missing lib${_lib}.a)
    endif()
  endforeach()
  if(_smap_missing)
    message(STATUS "smap: the smap command links the shared libraries (not found: "
                   "${_smap_missing}; Debian: libopenblas-pthread-dev)")
  else()
    set(SMAP_STATIC_CLI_READY ON)
  endif()
endif()

# For scripts/quickstart, which installs every archive above and checks that they were used.
set(SMAP_STATIC_CLI_LINKED ${SMAP_STATIC_CLI_READY} CACHE INTERNAL "smap links statically")

if(SMAP_STATIC_CLI_READY)
  get_target_property(_smap_ceres_shared Ceres::ceres INTERFACE_LINK_LIBRARIES)
  # In link order: glog and gflags, SuiteSparse (SPQR and CHOLMOD before the orderings
  # they call), then LAPACK and the BLAS of OpenBLAS and the Fortran runtime they need.
  # GCC's unwinder (libgcc_eh.a) comes before glog's libunwind, which defines the same
  # _Unwind_* functions: bound to those, every C++ exception (CLI11 ends --version with
  # one) was unwound by libunwind, two sigprocmask calls a frame (480 for --version).
  set(_smap_ceres_static
      Threads::Threads -Wl,-u,_Unwind_RaiseException ${SMAP_STATIC_gcc_eh}
      ${SMAP_STATIC_glog} ${SMAP_STATIC_gflags} ${SMAP_STATIC_unwind} ${SMAP_STATIC_lzma}
      ${SMAP_STATIC_spqr} ${SMAP_STATIC_cxsparse} ${SMAP_STATIC_cholmod} ${SMAP_STATIC_amd}
      ${SMAP_STATIC_camd} ${SMAP_STATIC_ccolamd} ${SMAP_STATIC_colamd}
      ${SMAP_STATIC_suitesparseconfig} ${SMAP_SHARED_metis} ${SMAP_STATIC_openblas}
      ${SMAP_STATIC_gfortran} ${SMAP_STATIC_quadmath} ${SMAP_STATIC_gomp} m dl rt
      Eigen3::Eigen)
  set(_smap_static "$<BOOL:$<TARGET_PROPERTY:SMAP_STATIC_DEPENDENCIES>>")
  set_property(TARGET Ceres::ceres PROPERTY INTERFACE_LINK_LIBRARIES
               "$<$<NOT:${_smap_static}>:${_smap_ceres_shared}>"
               "$<${_smap_static}:${_smap_ceres_static}>")
  message(STATUS "smap: the smap command links OpenBLAS, SuiteSparse, glog and gflags statically")
endif()

# smap_link_static_dependencies(TARGET): the executable TARGET links the static libraries
# above (when they were found). The BLAS symbols the libraries are told apart by, and the
# OpenMP runtime's max-active-levels, stay visible to dlsym (batch_ls/linear_algebra.h); the
# target compiles compare/cli/blas_threads.cc with SMAP_STATIC_BLAS=1 so that OpenBLAS
# starts with one thread.
function(smap_link_static_dependencies target)
  if(NOT SMAP_STATIC_CLI_READY)
    return()
  endif()
  set_target_properties(${target} PROPERTIES SMAP_STATIC_DEPENDENCIES ON)
  set(_exported dgemm_ dpotrf_ openblas_get_config openblas_set_num_threads
                openblas_get_num_threads omp_get_max_active_levels omp_set_max_active_levels)
  # -no-pie: linked at a fixed address, the executable carries none of the 18 600 relative
  # relocations the dynamic loader otherwise applies at every start, each page of them
  # faulted in and copied (239 page faults instead of 282 for tinyGrid3D; 1–4 % of the
  # wall time on the small graphs, bench/RESULTS.md "Process start").
  set(_options -static-libstdc++ -static-libgcc -no-pie)
  foreach(_symbol ${_exported})
    list(APPEND _options "LINKER:-u,${_symbol}" "LINKER:--export-dynamic-symbol=${_symbol}")
  endforeach()
  target_link_options(${target} PRIVATE ${_options})
endfunction()
