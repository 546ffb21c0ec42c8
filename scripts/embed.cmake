# Writes INPUT as a C++ raw string literal named SYMBOL into OUTPUT.
file(READ ${INPUT} content)
get_filename_component(dir ${OUTPUT} DIRECTORY)
file(MAKE_DIRECTORY ${dir})
file(WRITE ${OUTPUT} "// Generated from ${INPUT}; do not edit.\n#pragma once\nstatic const char ${SYMBOL}[] = R\"hrc_embed(${content})hrc_embed\";\n")
