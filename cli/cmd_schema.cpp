// ftstune schema: every key a problem file may hold (section.key, unit, rule, default,
// meaning), produced from the sections' descriptions; the README's key table is this
// output (a test holds it to that).
#include <iostream>
#include <memory>

#include "cli/command.hpp"

namespace ftstune {

void add_schema(CLI::App& app, Commands& c) {
  auto* cmd = app.add_subcommand("schema", "print every problem-file key (the README's key table, markdown)");
  c.add(cmd, [] {
    std::cout << all_keys_markdown();
    return 0;
  });
}

}  // namespace ftstune
