// The watcher behind `tressel render --watch`: writes in place, renames over,
// removal and creation (in a directory that did not exist) are changes; reading
// and writing other files beside them are not.
#include "core/file_watch.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

using namespace tressel;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/tressel_watch_XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

}  // namespace

TEST(FileWatch, SeesEveryKindOfChange) {
  TempDir dir;
  const fs::path a = dir.path / "scene.json", b = dir.path / "sub" / "head.obj";
  write(a, "{}");
  FileWatcher w;
  w.watch({a.string(), b.string()});
  EXPECT_FALSE(w.wait(0));

  write(a, "{ }");  // in place
  EXPECT_TRUE(w.wait(2000));
  EXPECT_FALSE(w.wait(0)) << "a change is reported once";

  write(dir.path / "other.png", "x");  // beside it: not watched
  EXPECT_FALSE(w.wait(150));

  write(dir.path / ".scene.json.swp", "{  }");  // an editor's rename over it
  fs::rename(dir.path / ".scene.json.swp", a);
  EXPECT_TRUE(w.wait(2000));

  fs::create_directory(dir.path / "sub");  // a file in a directory that was missing
  write(b, "v 0 0 0\n");
  EXPECT_TRUE(w.wait(2000));

  fs::remove(b);
  EXPECT_TRUE(w.wait(2000));
}

TEST(FileWatch, WaitTimesOutAndRewatchingKeepsWhatWasSeen) {
  TempDir dir;
  const fs::path a = dir.path / "a.json", b = dir.path / "b.obj";
  write(a, "1");
  write(b, "1");
  FileWatcher w;
  w.watch({a.string()});
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(w.wait(120));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(120));

  // A change made before the set grows is still reported after it.
  write(a, "22");
  w.watch({a.string(), b.string()});
  EXPECT_TRUE(w.wait(0));
  // settle() returns once nothing has changed for its quiet time.
  t0 = std::chrono::steady_clock::now();
  w.settle(50, 1000);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(900));
  write(b, "22");
  EXPECT_TRUE(w.wait(2000));
}
