#include "clothmpc/runner/sequence_player.h"

#include <algorithm>
#include <utility>

namespace clothmpc::runner {

int SequencePlayer::StartIndex(int k, int made_at_step, bool time_align) {
  return time_align ? std::max(0, k - made_at_step) : 0;
}

void SequencePlayer::Adopt(mpc::Sequence sequence, int k, bool time_align) {
  sequence_ = std::move(sequence);
  have_ = true;
  h_ = StartIndex(k, sequence_.made_at_step, time_align);
}

PlayedStep SequencePlayer::Next(const mesh::CornerPair& last_command, bool any_solve_done) {
  PlayedStep p;
  p.corners = last_command;
  p.held = have_ ? h_ >= hp_ : any_solve_done;
  if (!have_) return p;
  p.corners = sequence_.absolute_W[std::min(h_, hp_ - 1)];
  if (h_ < hp_) p.input_local = sequence_.inputs_local[h_];
  p.sequence_id = sequence_.id;
  p.index = h_;
  ++h_;
  return p;
}

}  // namespace clothmpc::runner
