// imunav stateinfo: the filter's state table.
#include <cstdio>

#include "commands.hpp"
#include "imunav/fusion/state.hpp"

namespace imunav::cli {
namespace {

void print_stateinfo() {
  static const char* elements[] = {"qw", "qx", "qy", "qz", "pn", "pe", "pd", "vn", "ve", "vd", "dax",
                                   "day", "daz", "dvx", "dvy", "dvz", "mn", "me", "md", "bmx", "bmy", "bmz"};
  std::printf("%-32s %-7s %-5s %s\n", "State", "Index", "Unit", "Error-state index");
  for (const auto& b : fusion::State::kTable)
    std::printf("%-32s %2d:%-4d %-5s %d:%d\n", b.name, b.idx + 1, b.idx + b.dim, b.unit[0] ? b.unit : "-",
                b.err_idx + 1, b.err_idx + b.err_dim);
  std::printf("\n%-6s %-8s %s\n", "Index", "Element", "State");
  for (const auto& b : fusion::State::kTable)
    for (int i = 0; i < b.dim; ++i) std::printf("%-6d %-8s %s\n", b.idx + i + 1, elements[b.idx + i], b.name);
  std::printf(
      "\n22 nominal states (insfilterMARG order), 21 error states: the attitude error is a rotation\n"
      "vector in the body frame; the covariance is kept 21x21 and mapped to 22x22 for the quaternion.\n");
  std::printf("\nOptional, after them (`imunav online --scale-factors`; ErrorStateFilter<T, ScaleFactors>,\n"
              "28 nominal and 27 error states; w_meas = (1 + k_g) w + b per axis, likewise the accelerometer):\n");
  for (const auto& b : fusion::State::kScaleFactorTable)
    if (b.idx >= fusion::kNominalDim)
      std::printf("%-38s %2d:%-4d %-5s %d:%d\n", b.name, b.idx + 1, b.idx + b.dim, "-", b.err_idx + 1,
                  b.err_idx + b.err_dim);
}

}  // namespace

void add_stateinfo_command(CLI::App& app, Commands& out) {
  auto* cmd = app.add_subcommand("stateinfo", "print the filter's state table (insfilterMARG layout)");
  out.push_back({cmd, [] {
                   print_stateinfo();
                   return 0;
                 }});
}

}  // namespace imunav::cli
