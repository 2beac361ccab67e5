// clps-bench: microbenchmarks of the kernels on the chosen OpenCL device, printing JSON.
#include "clps/cli/app.hpp"
#include "harness.hpp"

int main(int argc, char** argv) {
  CLI::App app{"clps-bench: kernel microbenchmarks on the chosen OpenCL device (JSON on stdout)", "clps-bench"};
  app.require_subcommand(1);
  std::function<int()> chosen;
  auto& cmds = clps::bench::commands();
  std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (auto& c : cmds) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    auto fn = c.setup(*sub);
    sub->callback([fn, &chosen] { chosen = fn; });
  }
  return clps::cli::run(app, argc, argv, [&] { return chosen ? chosen() : 0; });
}
