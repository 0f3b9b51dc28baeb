#include "cancellation.hpp"

#include <sys/mman.h>

#include <atomic>
#include <new>

namespace mrta {

namespace {

// The state lives in a page of its own mapped MAP_SHARED: a child process
// forked later shares the page (not a copy of it), so it sees cancel().
std::shared_ptr<CancellationToken::State> make_shared_state() {
  void* page = ::mmap(nullptr, sizeof(CancellationToken::State), PROT_READ | PROT_WRITE,
                      MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (page == MAP_FAILED) {
    throw std::bad_alloc();
  }
  static std::atomic<std::uint64_t> next_id{1};
  auto* state = new (page) CancellationToken::State();
  state->id = next_id.fetch_add(1);
  return {state, [](CancellationToken::State* s) {
            s->~State();
            ::munmap(s, sizeof(CancellationToken::State));
          }};
}

// Raises the level, never lowers it (a cancel stays a cancel).
void raise_to(CancellationToken::State& state, std::int32_t level) noexcept {
  std::int32_t current = state.level.load(std::memory_order_relaxed);
  while (current < level &&
         !state.level.compare_exchange_weak(current, level, std::memory_order_relaxed)) {
  }
}

}  // namespace

CancellationToken::CancellationToken() : state_(make_shared_state()) {}

void CancellationToken::stop_starting() const noexcept {
  raise_to(*state_, State::kStopStarting);
}

void CancellationToken::cancel() const noexcept {
  raise_to(*state_, State::kCancel);
}

bool CancellationToken::stopping() const noexcept {
  return state_->stopping();
}

bool CancellationToken::cancelled() const noexcept {
  return state_->cancelled();
}

}  // namespace mrta
