// Progress of a long `mrtasim run` or `mrtasim sweep` on standard error. Nothing is shown for
// the first second; then, on a terminal, one line rewritten in place (\r),
// else a plain line at every 10% or every 5 seconds. Never written into a
// result file.
#ifndef MRTASIM_PROGRESS_HPP
#define MRTASIM_PROGRESS_HPP

#include <fmt/format.h>
#include <unistd.h>
#include <cmath>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <string_view>

namespace mrtasim {

// The rate shown: `per_run` units of `unit` per finished run (e.g. the
// cycles of a run), or runs when `unit` is "runs".
struct Rate {
  double per_run = 1;
  const char* unit = "runs";
};

class Progress {
 public:
  // `total` runs; `enabled` false shows nothing.
  Progress(std::size_t total, bool enabled, Rate rate = {})
      : total_(total),
        rate_(rate),
        enabled_(enabled && total > 0),
        terminal_(::isatty(STDERR_FILENO) == 1),
        start_(Clock::now()),
        last_shown_(start_) {}

  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // One run finished (called from any thread); `what` names it, or is empty.
  void done(std::string_view what = {}) {
    if (!enabled_) {
      return;
    }
    const std::lock_guard lock(mutex_);
    ++done_;
    const auto now = Clock::now();
    if (now - start_ < kQuiet) {
      return;
    }
    const std::size_t decile = done_ * 10 / total_;
    const bool due = terminal_ ? now - last_shown_ >= kTerminalPeriod || done_ == total_
                               : decile > last_decile_ || now - last_shown_ >= kPlainPeriod;
    if (!due && shown_) {
      return;
    }
    last_shown_ = now;
    last_decile_ = decile;
    show(fmt::format("{}/{} runs{}, {}", done_, total_,
                     what.empty() ? std::string() : fmt::format(", {} done", what), rates(now)));
  }

  // After the last run: the closing line, if anything was shown at all.
  void finish() {
    if (!enabled_) {
      return;
    }
    const std::lock_guard lock(mutex_);
    if (!shown_) {
      return;
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    show(fmt::format("{}/{} runs in {:.1f} s", done_, total_, seconds));
    if (terminal_) {
      std::fputc('\n', stderr);
    }
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr auto kQuiet = std::chrono::seconds(1);
  static constexpr auto kTerminalPeriod = std::chrono::milliseconds(100);
  static constexpr auto kPlainPeriod = std::chrono::seconds(5);

  [[nodiscard]] std::string rates(Clock::time_point now) const {
    const double seconds = std::chrono::duration<double>(now - start_).count();
    const double units = static_cast<double>(done_) * rate_.per_run;
    const double left = seconds / static_cast<double>(done_) * static_cast<double>(total_ - done_);
    return fmt::format("{:.{}f} {}/s, {} left", units / seconds, units / seconds < 10 ? 1 : 0,
                       rate_.unit, duration(left));
  }

  // m:ss, or h:mm:ss from an hour on.
 public:
  static std::string duration(double seconds) {
    const auto s = std::llround(seconds);
    if (s >= 3600) {
      return fmt::format("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60);
    }
    return fmt::format("{}:{:02}", s / 60, s % 60);
  }

 private:
  void show(const std::string& line) {
    if (terminal_) {
      // Back to the line start, a bar of the share done, the text, then
      // erase what is left of the previous, longer line.
      constexpr std::size_t kWidth = 24;
      const std::size_t filled = done_ * kWidth / total_;
      const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
      std::fprintf(stderr, "\rmrtasim: [%s] %s\x1b[K", bar.c_str(), line.c_str());
    } else {
      std::fprintf(stderr, "mrtasim: %s\n", line.c_str());
    }
    std::fflush(stderr);
    shown_ = true;
  }

  std::mutex mutex_;
  std::size_t total_;
  Rate rate_;
  bool enabled_;
  bool terminal_;
  Clock::time_point start_;
  Clock::time_point last_shown_;
  std::size_t done_ = 0;
  std::size_t last_decile_ = 0;
  bool shown_ = false;
};

}  // namespace mrtasim

#endif  // MRTASIM_PROGRESS_HPP
