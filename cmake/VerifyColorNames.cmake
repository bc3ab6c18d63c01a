# cmake -DTABLE=... -DEXPECTED=... -P VerifyColorNames.cmake: fails the build (and removes the
# file) when the extracted Color Names table is not the one the tracker was written for.
file(SIZE "${TABLE}" size)
file(SHA256 "${TABLE}" sha)
if(NOT size EQUAL 1310720 OR NOT sha STREQUAL "${EXPECTED}")
  file(REMOVE "${TABLE}")
  message(FATAL_ERROR "Color Names table ${TABLE}: ${size} bytes, SHA-256 ${sha}; expected 1310720 bytes, ${EXPECTED}")
endif()
