// The world's part of movement (docs/model.md, "Movement"): the move phase
// with mobility on, and the landing check of mobility.hold_range.
#include <algorithm>

#include "world.hpp"

namespace mrta {

void World::move_mobile() {
  // Positions are those of this cycle (a landing of this cycle may have
  // computed them already: the motion depends on nothing else).
  mobility_->advance_to(now());
  sync_mobility();
}

void World::sync_mobility() {
  // A robot's area is the grid cell it is in; World::move keeps the area
  // lists (the coordinators' pools) as with the area moves.
  for (int r = 0; r < robot_count(); ++r) {
    move(r, mobility_->area_of(r));
  }
  mobility_->rebuild();
}

bool World::landed_in_range(Task& task) {
  const auto found = std::find_if(in_flight_.begin(), in_flight_.end(),
                                  [&](const auto& flight) { return flight.first == task.id; });
  const int sender = found->second;
  *found = in_flight_.back();
  in_flight_.pop_back();
  // The robots' positions of this cycle: the land phase runs before the
  // move phase, so they are computed here first (the same positions the
  // move phase then commits).
  mobility_->advance_to(now());
  const bool ok = in_range(sender, task.robot);
  notify([&](WorldObserver& o) { o.on_transfer_landed(task, sender, ok); });
  if (ok) {
    return true;
  }
  // Drifted apart: the transfer failed, the task never moved. It is back in
  // its sender's queue as if the sender had postponed it in the award cycle
  // (j += 1), undecided for this cycle; at its deadline it fails instead
  // (model 5.2). The receiver's reservation is already released.
  set_state(task, TaskState::Queued);
  task.robot = sender;
  task.transferred = false;
  task.on_gpu = 0;  // its GPU reservation was released by land()
  task.decided_at = -1;
  Robot& robot = mutable_robot(sender);
  insert_queued(robot, task);
  if (!robot.up && !failure_policy_.hold_queue) {
    // The sender has failed since, and its queue is a lost one
    // (docs/model.md "Robot failures").
    remove_queued(robot, task);
    lose(task);
    return false;
  }
  if (now() > task.deadline) {
    remove_queued(robot, task);
    fail(task);
    return false;
  }
  task.postponements += 1;
  notify([&](WorldObserver& o) { o.on_postpone(task); });
  return false;
}

}  // namespace mrta
