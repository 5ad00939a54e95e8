# Finds MPFR and GMP (Debian: libmpfr-dev, libgmp-dev) and defines MPFR::MPFR and GMP::GMP.
# With MPFR_STATIC the static archives are preferred (libmpfr.a, libgmp.a): MPFR keeps its flags
# and exponent range in thread-local variables, and from the shared library every operation
# reaches them through __tls_get_addr (which AddressSanitizer also intercepts).
find_path(MPFR_INCLUDE_DIR mpfr.h)
find_path(GMP_INCLUDE_DIR gmp.h)
if(MPFR_STATIC)
  find_library(MPFR_LIBRARY NAMES libmpfr.a mpfr)
  find_library(GMP_LIBRARY NAMES libgmp.a gmp)
else()
  find_library(MPFR_LIBRARY NAMES mpfr)
  find_library(GMP_LIBRARY NAMES gmp)
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(MPFR REQUIRED_VARS MPFR_LIBRARY GMP_LIBRARY MPFR_INCLUDE_DIR GMP_INCLUDE_DIR)
if(MPFR_FOUND AND NOT TARGET GMP::GMP)
  add_library(GMP::GMP UNKNOWN IMPORTED)
  set_target_properties(GMP::GMP PROPERTIES IMPORTED_LOCATION "${GMP_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${GMP_INCLUDE_DIR}")
endif()
if(MPFR_FOUND AND NOT TARGET MPFR::MPFR)
  add_library(MPFR::MPFR UNKNOWN IMPORTED)
  set_target_properties(MPFR::MPFR PROPERTIES IMPORTED_LOCATION "${MPFR_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${MPFR_INCLUDE_DIR}"
                        INTERFACE_LINK_LIBRARIES GMP::GMP)
endif()
mark_as_advanced(MPFR_INCLUDE_DIR GMP_INCLUDE_DIR MPFR_LIBRARY GMP_LIBRARY)
