// registry_watch_test.cpp: the inotify watcher: add, replace, rename, delete, debounce, in-place
// .so overwrite.
#include <atomic>
#include <mutex>

#include "plugin_test_support.hpp"

namespace augur::test {
namespace {

using registry::ModelRegistry;
using registry::RegistryOptions;
using registry::Snapshot;

std::string version_of(const ModelRegistry& registry, const std::string& name) {
  auto model = registry.snapshot()->find(name);
  return model != nullptr ? model->entry().version : "";
}

// Created, atomically replaced, renamed in, renamed out and deleted files all reach the catalogue.
TEST(RegistryWatch, SeesEveryKindOfChange) {
  TempDir dir, outside;
  ModelRegistry registry(dir.path());
  registry.start();
  EXPECT_TRUE(registry.snapshot()->entries.empty());

  write_file(dir / "w.json", signature_model("w", 1));  // IN_CREATE + IN_CLOSE_WRITE
  EXPECT_TRUE(eventually([&] { return version_of(registry, "w") == "1"; }));

  write_file_atomically(dir / "w.json", signature_model("w", 2));  // IN_MOVED_TO over it
  EXPECT_TRUE(eventually([&] { return version_of(registry, "w") == "2"; }));

  copy_file(so_path("tp_versioned_v1"), dir / "p.so");  // a cp of a .so
  EXPECT_TRUE(eventually([&] { return version_of(registry, "versioned") == "1"; }));

  std::filesystem::rename(dir / "p.so", outside / "p.so");  // IN_MOVED_FROM
  EXPECT_TRUE(eventually([&] { return registry.snapshot()->find("versioned") == nullptr; }));

  std::filesystem::rename(outside / "p.so", dir / "q.so");  // IN_MOVED_TO of a new name
  EXPECT_TRUE(eventually([&] { return version_of(registry, "versioned") == "1"; }));

  std::filesystem::remove(dir / "w.json");  // IN_DELETE
  EXPECT_TRUE(eventually([&] { return registry.snapshot()->find("w") == nullptr; }));
  EXPECT_EQ(registry.snapshot()->entries.size(), 1u);

  write_file(dir / "bad.json", "{");  // a bad file appears as an error entry
  EXPECT_TRUE(eventually([&] {
    const auto* e = entry_for(*registry.snapshot(), "bad.json");
    return e != nullptr && e->last_error_id == "augur.json.104";
  }));
  registry.stop();
}

// A slow write (chunks closer together than the debounce) is loaded once, complete: no
// intermediate error for the half-written file is ever published.
TEST(RegistryWatch, DebounceCoalescesASlowWrite) {
  TempDir dir;
  RegistryOptions options;
  options.debounce =
      std::chrono::milliseconds(300);  // far above the 10 ms gaps, even on a loaded machine
  ModelRegistry registry(dir.path(), options);
  std::mutex mutex;
  std::vector<Snapshot> published;
  registry.subscribe([&](const Snapshot& s) {
    std::lock_guard<std::mutex> lock(mutex);
    published.push_back(s);
  });
  registry.start();
  const std::string text = signature_model("slow", 1);
  {
    std::ofstream out(dir / "slow.json", std::ios::binary);
    for (std::size_t at = 0; at < text.size(); at += 64) {
      out << text.substr(at, 64) << std::flush;  // each flush is an IN_MODIFY
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  EXPECT_TRUE(eventually([&] { return version_of(registry, "slow") == "1"; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(published.size(), 2u);  // the initial (empty) scan and the one complete load
  EXPECT_EQ(published[1]->num_errors(), 0u);
}

// Overwriting a loaded .so in place cannot crash sessions of the old version (they run from a
// private copy), and the new version takes over for new sessions.
TEST(RegistryWatch, InPlaceOverwriteOfLoadedSoIsSafe) {
  TempDir dir;
  copy_file(so_path("tp_versioned_v1"), dir / "p.so");
  ModelRegistry registry(dir.path());
  registry.start();
  auto old_session = registry.snapshot()->find("versioned")->create_session();
  EXPECT_EQ(old_session->observe(0).log_p, -1.0);

  copy_file(so_path("tp_versioned_v2"), dir / "p.so");  // truncates and rewrites the same inode
  EXPECT_TRUE(eventually([&] { return version_of(registry, "versioned") == "2"; }));
  EXPECT_EQ(old_session->observe(0).log_p, -2.0);  // v1 arithmetic: -t * 1, t = 2
  EXPECT_EQ(registry.snapshot()->find("versioned")->create_session()->observe(0).log_p,
            -2.0);  // v2: -1 * 2
}

// A name released by a deleted file is taken by the file that was waiting for it.
TEST(RegistryWatch, WaitingDuplicateTakesOverWhenHolderIsDeleted) {
  TempDir dir;
  write_file(dir / "first.json", signature_model("twin", 1));
  ModelRegistry registry(dir.path());
  registry.start();
  write_file(dir / "second.json", signature_model("twin", 2));
  EXPECT_TRUE(eventually([&] {
    const auto* e = entry_for(*registry.snapshot(), "second.json");
    return e != nullptr && e->last_error_id == "augur.registry.201";
  }));
  EXPECT_EQ(version_of(registry, "twin"), "1");
  std::filesystem::remove(dir / "first.json");
  EXPECT_TRUE(eventually([&] { return version_of(registry, "twin") == "2"; }));
}

// Kubernetes-style volumes swap a "..data" symlink atomically; the models are symlinks through
// it. The swap alone (no event on the model's own name) reloads them.
TEST(RegistryWatch, SymlinkSwapOfDataDirectoryReloadsModels) {
  TempDir dir;
  std::filesystem::create_directory(dir / "..v1");
  write_file(dir / "..v1/m.json", signature_model("m", 1));
  std::filesystem::create_directory_symlink("..v1", dir / "..data");
  std::filesystem::create_symlink("..data/m.json", dir / "m.json");
  ModelRegistry registry(dir.path());
  registry.start();
  EXPECT_EQ(version_of(registry, "m"), "1");

  std::filesystem::create_directory(dir / "..v2");
  write_file(dir / "..v2/m.json", signature_model("m", 2));
  std::filesystem::create_directory_symlink("..v2", dir / "..data_tmp");
  std::filesystem::rename(dir / "..data_tmp", dir / "..data");
  EXPECT_TRUE(eventually([&] { return version_of(registry, "m") == "2"; }));
}

}  // namespace
}  // namespace augur::test
