// What the loop commands between solves (paper Sec. III-C, the real-time scheme): the newest
// sequence is played one element per Ts; a late solve lets the loop play the older one on, up
// to H_p steps, and then the last element is held.
#ifndef CLOTHMPC_RUNNER_SEQUENCE_PLAYER_H_
#define CLOTHMPC_RUNNER_SEQUENCE_PLAYER_H_

#include <Eigen/Core>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mpc/controller.h"

namespace clothmpc::runner {

/// The element of a sequence for one step.
struct PlayedStep {
  mesh::CornerPair corners;  ///< the proposed command (before the guard)
  Eigen::Matrix<double, 6, 1> input_local = Eigen::Matrix<double, 6, 1>::Zero();  ///< Δu played (zero once held)
  int sequence_id = -1;  ///< the sequence played (-1: none yet, the initial hold)
  int index = 0;         ///< its element
  bool held = false;     ///< a fault: the sequence is used up, or every solve so far failed
};

/// Plays the sequences of the optimiser, one element per control step.
class SequencePlayer {
 public:
  /// @param horizon_steps H_p, the length of every sequence.
  explicit SequencePlayer(int horizon_steps) : hp_(horizon_steps) {}

  /// Takes a new sequence at step k. With `time_align` a sequence planned at an earlier step
  /// starts at the element of step k (it was planned for made_at_step), else at its first.
  void Adopt(mpc::Sequence sequence, int k, bool time_align);

  /// The element for this step, and advances. `last_command` is proposed while there is no
  /// sequence; `any_solve_done` tells whether the missing sequence is a fault (every solve so
  /// far failed) or the wall clock's start, before any solve has finished.
  PlayedStep Next(const mesh::CornerPair& last_command, bool any_solve_done);

  bool has_sequence() const { return have_; }

  /// The element index a sequence made at `made_at_step` starts at when adopted at step k.
  static int StartIndex(int k, int made_at_step, bool time_align);

 private:
  int hp_;
  mpc::Sequence sequence_;
  bool have_ = false;
  int h_ = 0;
};

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_SEQUENCE_PLAYER_H_
