#pragma once
// Command-line entry points of the analysis part; src/app/main.cpp dispatches `lfdem analyze` and
// `lfdem rigidity` here (argv[0] is the subcommand name). Return the process exit code.
namespace lfdem::analysis {
// lfdem analyze TRAJ.h5 [-o ANALYSIS.h5] [--from-strain 2] [--rmax R] [--dr DR]
//               [--inside member|interior|allnbr|isolated] [--no-correlations]
int analyze_main(int argc, char** argv);
// lfdem rigidity NETWORK.txt [--json] [--check]
int rigidity_main(int argc, char** argv);
}  // namespace lfdem::analysis
