# SYNET_SANITIZE=ON: every target in the tree gets ASan + UBSan, and UBSan
# findings abort (so a test that trips one fails).
if(SYNET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
