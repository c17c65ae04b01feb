# The generated reference pages (docs/cli.md, docs/config.md) against what the binary prints, and
# every command, flag and config key named in README.md and docs/*.md against the binary
# (tools/gen_docs --check). Needs the CLI and the shipped plug-ins, which the full build has.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_reference
  COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/gen_docs" --check
          --binary "$<TARGET_FILE:clothmpc>")
set_tests_properties(docs_reference PROPERTIES LABELS "docs" TIMEOUT 120)
