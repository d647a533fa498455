# Writes OUT (the version header) from the current git state at build time,
# touching it only when the text changes.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE git OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR git STREQUAL "")
  set(git "unknown")
endif()
set(text "// Generated at build time by experiments/version.cmake.\n#pragma once\n#define FORESIGHT_VERSION \"${VERSION} (${git})\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
