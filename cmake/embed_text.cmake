# Writes OUTPUT, a C++ source defining `extern const char NAME[]` (declared in HEADER) in
# NAMESPACE with the bytes of INPUT as a raw string literal (build-time embedding of text assets).
# Usage: cmake -DINPUT=file -DOUTPUT=file.cpp -DNAME=kName -DNAMESPACE=teach::io -DHEADER=teach/io/x.h -P embed_text.cmake
file(READ "${INPUT}" content)
set(delim "teach_embed")
string(FIND "${content}" ")${delim}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter )${delim}\"")
endif()
file(WRITE "${OUTPUT}.tmp" "// Generated from ${INPUT} by cmake/embed_text.cmake; do not edit.\n"
     "#include \"${HEADER}\"\n\nnamespace ${NAMESPACE} {\n\n"
     "extern const char ${NAME}[] = R\"${delim}(${content})${delim}\";\n\n}  // namespace ${NAMESPACE}\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
