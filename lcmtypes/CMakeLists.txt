# LCM message types (package psvf_lcm): generated at build time by one lcm-gen for
#   C++    -> INTERFACE target psvf_lcm_cpp = psvf::lcm (headers in ${CMAKE_CURRENT_BINARY_DIR}/cpp,
#             installed as include/psvf_lcm/)
#   Python -> package psvf_lcm, installed next to psvf (wheel only, component python)
#   Java   -> psvf_lcm.jar (for lcm-spy): share/psvf/java/psvf_lcm.jar; in the wheel psvf/share/
# The .lcm sources are installed as share/psvf/lcmtypes/.
find_program(LCM_GEN_EXECUTABLE lcm-gen PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT LCM_GEN_EXECUTABLE)
  find_program(LCM_GEN_EXECUTABLE lcm-gen REQUIRED)
endif()
# PkgConfig::LCM comes from cmake/psvfDependencies.cmake.

file(GLOB PSVF_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
list(SORT PSVF_LCM_FILES)
set(_gen ${CMAKE_CURRENT_BINARY_DIR})
set(_cpp_out)
set(_py_out ${_gen}/python/psvf_lcm/__init__.py)
set(_java_out)
foreach(f ${PSVF_LCM_FILES})
  get_filename_component(t ${f} NAME_WE)
  list(APPEND _cpp_out ${_gen}/cpp/psvf_lcm/${t}.hpp)
  list(APPEND _py_out ${_gen}/python/psvf_lcm/${t}.py)
  list(APPEND _java_out ${_gen}/java/psvf_lcm/${t}.java)
endforeach()

# Type stubs for the Python classes (lcm_pyi.py), so that a type checker knows the messages' fields.
find_package(Python3 COMPONENTS Interpreter)
set(_pyi_cmd)
if(Python3_Interpreter_FOUND)
  set(_pyi_cmd COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/lcm_pyi.py ${_gen}/python/psvf_lcm
                       ${PSVF_LCM_FILES})
  list(APPEND _py_out ${_gen}/python/psvf_lcm/__init__.pyi)
endif()
add_custom_command(
  OUTPUT ${_cpp_out} ${_py_out} ${_java_out}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_gen}/cpp/psvf_lcm ${_gen}/python/psvf_lcm ${_gen}/java/psvf_lcm
  COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-hpath ${_gen}/cpp --python --ppath ${_gen}/python
          --java --jpath ${_gen}/java ${PSVF_LCM_FILES}
  ${_pyi_cmd}
  DEPENDS ${PSVF_LCM_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/lcm_pyi.py
  COMMENT "lcm-gen: psvf_lcm for C++, Python and Java"
  VERBATIM)
add_custom_target(psvf_lcm_gen ALL DEPENDS ${_cpp_out} ${_py_out})

# C++: header-only types plus the LCM library.
add_library(psvf_lcm_cpp INTERFACE)
add_library(psvf::lcm ALIAS psvf_lcm_cpp)
set_target_properties(psvf_lcm_cpp PROPERTIES EXPORT_NAME lcm)
add_dependencies(psvf_lcm_cpp psvf_lcm_gen)
target_include_directories(psvf_lcm_cpp INTERFACE $<BUILD_INTERFACE:${_gen}/cpp>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(psvf_lcm_cpp INTERFACE PkgConfig::LCM)
install(TARGETS psvf_lcm_cpp EXPORT psvfTargets COMPONENT dev)
install(DIRECTORY ${_gen}/cpp/psvf_lcm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
install(FILES ${PSVF_LCM_FILES} DESTINATION ${PSVF_INSTALL_DATADIR}/lcmtypes COMPONENT runtime)

# Python: the generated package, importable as `import psvf_lcm` from the environment.
if(DEFINED SKBUILD)
  install(DIRECTORY ${_gen}/python/psvf_lcm DESTINATION . COMPONENT python)
endif()

# Java: compiled against the system lcm.jar, packed into psvf_lcm.jar.
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)
find_program(JAVAC_EXECUTABLE javac)
find_program(JAR_EXECUTABLE jar)
if(LCM_JAR AND JAVAC_EXECUTABLE AND JAR_EXECUTABLE)
  set(PSVF_LCM_JAR ${_gen}/psvf_lcm.jar CACHE INTERNAL "jar of the generated Java LCM types")
  add_custom_command(
    OUTPUT ${PSVF_LCM_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${_gen}/java/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}/java/classes
    COMMAND ${JAVAC_EXECUTABLE} -cp ${LCM_JAR} -d ${_gen}/java/classes ${_java_out}
    COMMAND ${JAR_EXECUTABLE} cf ${PSVF_LCM_JAR} -C ${_gen}/java/classes .
    DEPENDS ${_java_out}
    COMMENT "javac + jar: psvf_lcm.jar"
    VERBATIM)
  add_custom_target(psvf_lcm_jar ALL DEPENDS ${PSVF_LCM_JAR})
  install(FILES ${PSVF_LCM_JAR} DESTINATION ${PSVF_INSTALL_DATADIR}/java COMPONENT runtime)
  if(DEFINED SKBUILD)
    install(FILES ${PSVF_LCM_JAR} DESTINATION psvf/share COMPONENT python)
  endif()
else()
  message(WARNING "lcm.jar, javac or jar not found: psvf_lcm.jar (for lcm-spy) is not built")
endif()
