#include "qsc/runtime/base/progress.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>
#include <string>
#include <thread>

namespace qsc::runtime {
namespace {

TEST(ProgressText, ShowsTheBarTheFractionAndTheTime) {
  EXPECT_EQ(ProgressText("abstraction", std::make_pair(4ull, 10ull), "cells", 1.25),
            "abstraction  [########            ]  40%  (4 / 10 cells)  1.2 s");
  EXPECT_EQ(ProgressText("certificate", std::make_pair(10ull, 10ull), "", 0), "certificate  [####################] 100%  (10 / 10)  0.0 s");
  EXPECT_EQ(ProgressText("fixed points", std::nullopt, "", 61.04), "fixed points  61.0 s");
  // A count beyond its total (a phase that underestimated it) stays a full bar.
  EXPECT_EQ(ProgressText("x", std::make_pair(12ull, 10ull), "", 0).substr(0, 29), "x  [####################] 100");
}

// What a line drew through a pipe while `use` ran, up to and with its destructor.
std::string Drawn(const std::function<void(ProgressLine&)>& use) {
  int ends[2];
  if (::pipe(ends) != 0) return "pipe failed";
  {
    ProgressLine line(ends[1]);
    use(line);
  }
  ::close(ends[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t got; (got = ::read(ends[0], buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(got));
  ::close(ends[0]);
  return text;
}

// Through a pipe: each redraw erases the line first, the phase and fraction appear, and the
// destructor leaves the line erased.
TEST(ProgressLine, RedrawsThePhaseAndErasesItAtTheEnd) {
  const std::string text = Drawn([](ProgressLine& line) {
    line.Phase("abstraction", "cells");
    line.Update(3, 6);
    std::this_thread::sleep_for(std::chrono::milliseconds(450));
  });
  EXPECT_EQ(text.rfind("\r\033[K", 0), 0u);
  EXPECT_NE(text.find("abstraction  [##########          ]  50%  (3 / 6 cells)"), std::string::npos) << text;
  EXPECT_EQ(text.substr(text.size() - 4), "\r\033[K");
}

TEST(ProgressLine, ShowsAStepAfterThePhaseWithItsOwnCount) {
  const std::string text = Drawn([](ProgressLine& line) {
    line.Phase("fixed points");
    line.Update("round 2", "checked", 1, 4);
    std::this_thread::sleep_for(std::chrono::milliseconds(450));
    line.Phase("controller");  // a new phase drops the step
    std::this_thread::sleep_for(std::chrono::milliseconds(450));
  });
  EXPECT_NE(text.find("fixed points: round 2  [#####               ]  25%  (1 / 4 checked)"), std::string::npos) << text;
  const std::size_t controller = text.find("controller");
  ASSERT_NE(controller, std::string::npos) << text;
  EXPECT_EQ(text.find("round 2", controller), std::string::npos) << text;
}

}  // namespace
}  // namespace qsc::runtime
