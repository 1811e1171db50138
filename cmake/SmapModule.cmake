# smap_install_headers(DIR): installs DIR/*.h under include/smap/DIR.
function(smap_install_headers dir)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${SMAP_INCLUDE_INSTALL_DIR}/${dir}
          FILES_MATCHING PATTERN "*.h")
endfunction()
