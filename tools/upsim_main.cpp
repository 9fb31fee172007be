// upsim: the command line. Thin: each subcommand parses its flags and calls the engine.
#include <CLI/CLI.hpp>
#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"upsim: simulator of ultrasonic indoor positioning systems"};
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
