# Replace the generated variable tables in docs/fmu.md:
#   <!-- BEGIN GENERATED: <Name> variables --> ... <!-- END GENERATED: <Name> variables -->
# by ${TABLES}/<Name>.variables.md (written by the describe programs at build time).
# Usage: cmake -DDOC=docs/fmu.md -DTABLES=<build>/fmus/doc -P splice_docs.cmake
file(READ "${DOC}" text)
foreach(name AUVClosedLoop AUVPlant AUVTracker)
  set(begin "<!-- BEGIN GENERATED: ${name} variables -->")
  set(end "<!-- END GENERATED: ${name} variables -->")
  file(READ "${TABLES}/${name}.variables.md" table)
  string(FIND "${text}" "${begin}" b)
  string(FIND "${text}" "${end}" e)
  if(b LESS 0 OR e LESS b)
    message(FATAL_ERROR "${DOC}: markers for ${name} not found")
  endif()
  string(LENGTH "${begin}" lb)
  math(EXPR head "${b} + ${lb}")
  string(SUBSTRING "${text}" 0 ${head} before)
  string(SUBSTRING "${text}" ${e} -1 after)
  set(text "${before}\n${table}${after}")
endforeach()
file(WRITE "${DOC}" "${text}")
