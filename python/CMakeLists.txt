# The Python module `teach` (pybind11): build/python/teach/ holds the package (the native
# _teach module, __init__.py, the type stubs), importable by Debian's system python3 and by
# Blender once scripts/setup.sh has written its .pth file. No LibTorch.
set(TEACH_PY_DIR ${CMAKE_BINARY_DIR}/python/teach)
pybind11_add_module(teach_python MODULE ${CMAKE_SOURCE_DIR}/src/python/teach_module.cpp)
target_link_libraries(teach_python PRIVATE teach)
set_target_properties(teach_python PROPERTIES OUTPUT_NAME _teach LIBRARY_OUTPUT_DIRECTORY ${TEACH_PY_DIR})
teach_needs_plugins(teach_python)
set(copied "")
foreach(f __init__.py _teach.pyi py.typed)
  add_custom_command(OUTPUT ${TEACH_PY_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/teach/${f} ${TEACH_PY_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/teach/${f})
  list(APPEND copied ${TEACH_PY_DIR}/${f})
endforeach()
add_custom_target(teach_python_files DEPENDS ${copied})
add_dependencies(teach_python teach_python_files)

# The Blender add-on (integrations/blender/teach_blender) as the zip Blender installs:
# build/teach_blender.zip (Edit > Preferences > Add-ons > Install...).
file(GLOB TEACH_BLENDER_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/integrations/blender/teach_blender/*.py)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/teach_blender.zip
                   COMMAND ${CMAKE_COMMAND} -E tar cf ${CMAKE_BINARY_DIR}/teach_blender.zip --format=zip teach_blender
                   WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/integrations/blender
                   DEPENDS ${TEACH_BLENDER_FILES})
add_custom_target(teach_blender_addon ALL DEPENDS ${CMAKE_BINARY_DIR}/teach_blender.zip)
add_dependencies(teach_python teach_blender_addon)
