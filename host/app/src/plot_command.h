// `clothmpc plot SWEEP_DIR`: the figure of a sweep's matrix (the paper's ablation figures,
// Sec. IV-B and V), drawn by tools/plot/sweep_plot.py from SWEEP_DIR/matrix.resolved.json and
// SWEEP_DIR/results.csv.
#ifndef CLOTHMPC_APP_PLOT_COMMAND_H_
#define CLOTHMPC_APP_PLOT_COMMAND_H_

namespace clothmpc::app {

/// Runs `clothmpc plot` with the arguments argv[first..argc) (SWEEP_DIR, --out DIR, --figure
/// NAME, --list; it parses them itself). Writes <figure>.png, <figure>.pdf and <figure>.json
/// into SWEEP_DIR or --out. Returns the exit status: 0 ok, 2 bad input (the script's one-line
/// message is on stderr, nothing written), 1 when Python, numpy or matplotlib is missing or
/// the script fails otherwise.
/// @throws InputError (exit 2) for bad arguments or a folder that is not a sweep folder.
int PlotCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_PLOT_COMMAND_H_
