// index.html in a real browser: headless Chromium opens the report from the file system with
// every network request refused, and must print nothing to its console (no error, no failed
// load) and draw every plot as an SVG of non-zero size. A screenshot is kept as an artefact.

#include "qmpc_test_paths.hpp"
#include "support/read.hpp"
#include "support/run_app.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;

/// Runs headless Chromium on `url` with `flags`; returns its exit status, stdout and stderr.
int chromium(const std::string& flags, const std::string& url, std::string& out,
             const fs::path& log) {
  // no sandbox: test machines run as root; all hosts resolve to nothing, so any attempt to
  // reach the network fails and shows up as a console message
  const std::string cmd = std::string(QMPC_CHROMIUM) +
                          " --headless --no-sandbox --disable-gpu --no-first-run "
                          "--host-resolver-rules='MAP * ~NOTFOUND' --enable-logging=stderr "
                          "--v=0 --virtual-time-budget=30000 " +
                          flags + " '" + url + "' 2>'" + log.string() + "'";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 65536> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  return pclose(pipe);
}

TEST(ReportInBrowser, LoadsOfflineWithoutConsoleMessagesAndDrawsEveryPlot) {
  const fs::path dir = fs::path(QMPC_TEST_TMP) / "browser";
  const fs::path artefacts = fs::path(QMPC_TEST_TMP) / "artefacts";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::create_directories(artefacts);
  const outcome o =
      run_qmpc({"report", std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json", "--steps", "40",
                "--monte-carlo", "4", "--out", (dir / "report").string()});
  ASSERT_EQ(o.code, 0) << o.err;
  const fs::path index = fs::absolute(dir / "report" / "index.html");
  const std::string html = read(index);
  // no resource is fetched from anywhere: no src= or href= pointing off the page
  EXPECT_FALSE(std::regex_search(html, std::regex(R"re(<(script|link|img)[^>]+(src|href)=)re")));

  std::string dom;
  const fs::path log = dir / "chromium.log";
  ASSERT_EQ(chromium("--dump-dom", "file://" + index.string(), dom, log), 0) << read(log);
  // console messages (errors, failed loads, uncaught exceptions) are logged as CONSOLE lines
  std::string console;
  std::istringstream lines(read(log));
  for (std::string line; std::getline(lines, line);)
    if (line.find(":CONSOLE") != std::string::npos) console += line + "\n";
  EXPECT_EQ(console, "") << "the page wrote to its console";

  // every plot container holds an SVG with a positive width and height
  const std::regex container(R"re(<div class="plot" id="(plot-\d+)")re");
  const std::regex svg_size(R"re(<svg[^>]*\swidth="([0-9.]+)"[^>]*\sheight="([0-9.]+)")re");
  std::vector<std::string> ids;
  std::vector<std::size_t> starts;
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), container);
       it != std::sregex_iterator(); ++it) {
    ids.push_back((*it)[1]);
    starts.push_back(static_cast<std::size_t>(it->position()));
  }
  EXPECT_GE(ids.size(), 8U) << "expected the eight plots of a report with Monte Carlo";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::size_t end = i + 1 < starts.size() ? starts[i + 1] : dom.size();
    const std::string part = dom.substr(starts[i], end - starts[i]);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(part, m, svg_size)) << ids[i] << " has no SVG";
    EXPECT_GT(std::stod(m[1]), 0) << ids[i];
    EXPECT_GT(std::stod(m[2]), 0) << ids[i];
    EXPECT_NE(part.find("data-rendered=\"true\""), std::string::npos) << ids[i];
  }
  EXPECT_NE(dom.find("data-plots-rendered=\"true\""), std::string::npos);

  // the screenshot, kept for people to look at
  const fs::path shot = artefacts / "report.png";
  fs::remove(shot);
  std::string ignored;
  ASSERT_EQ(chromium("--hide-scrollbars --window-size=1200,5000 --screenshot=" + shot.string(),
                     "file://" + index.string(), ignored, dir / "screenshot.log"),
            0)
      << read(dir / "screenshot.log");
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 10000U);
}

} // namespace
} // namespace qmpc::test
