# cmake -DBUILD_DIR=<psvf build tree> -DSOURCE_DIR=<consumer project> -DWORK_DIR=<scratch>
#       -DGENERATOR=<generator> -DCXX=<compiler> [-DEXE=<program>] [-DARGS=<a;b;...>]
#       -P run_consumer.cmake
# Installs the build tree (components dev and runtime) to a scratch prefix, then configures, builds
# and runs the consumer program (default psvf_consumer) with ARGS.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix" --component dev)
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix" --component runtime)
# The exported targets name targets, never a library or include path of the machine they were built on.
file(GLOB _exports "${WORK_DIR}/prefix/lib*/cmake/psvf/psvfTargets*.cmake")
if(NOT _exports)
  message(FATAL_ERROR "no psvfTargets*.cmake under ${WORK_DIR}/prefix/lib*/cmake/psvf")
endif()
foreach(f ${_exports})
  file(STRINGS "${f}" _abs REGEX "INTERFACE_(LINK_LIBRARIES|INCLUDE_DIRECTORIES) \"(/|[^\"]*[;:]/)")
  if(_abs)
    message(FATAL_ERROR "absolute paths in the exported targets (${f}):\n${_abs}")
  endif()
endforeach()
if(NOT EXE)
  set(EXE psvf_consumer)
endif()
# @RANDOM_PORT@ in ARGS: a private UDP port below the ephemeral range, drawn per run.
string(RANDOM LENGTH 5 ALPHABET 0123456789 _seed)
math(EXPR _port "20000 + ${_seed} % 12000")
string(REPLACE "@RANDOM_PORT@" "${_port}" ARGS "${ARGS}")
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/${EXE}" ${ARGS})
