// Inputs read whole and refused when they are no file; outputs replaced whole, never onto a
// directory or a device, and temporaries of a killed writer removed by the next one.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <thread>
#include <vector>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/text.hpp"

namespace coni {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string errorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

// A fresh folder per test, removed after it.
class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::path(::testing::TempDir()) / ("coni_files_" + std::to_string(::getpid()) + "_" +
                                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }
  std::string file(const std::string& name) const { return (folder_ / name).string(); }
  int entries() const { return static_cast<int>(std::distance(fs::directory_iterator(folder_), fs::directory_iterator())); }
  fs::path folder_;
};

TEST_F(FilesTest, AtomicWriteReplacesTheFileWholeAndLeavesNothingElse) {
  const std::string path = file("out.csv");
  writeFileAtomically(path, "first\n");
  writeFileAtomically(path, "second\n");
  EXPECT_EQ(slurp(path), "second\n");
  EXPECT_EQ(entries(), 1);
  EXPECT_NE(errorOf([] { writeFileAtomically("/nonexistent/dir/out.csv", "x"); }).find("folder '/nonexistent/dir' does not exist"),
            std::string::npos);
}

TEST_F(FilesTest, OutputsRefuseDirectoriesDevicesAndFolderNames) {
  EXPECT_EQ(errorOf([&] { writeFileAtomically(folder_.string(), "x"); }), folder_.string() + ": is a directory, expected a file name");
  EXPECT_EQ(errorOf([&] { writeFileAtomically(file("sub/"), "x"); }), file("sub/") + ": names a folder, expected a file name");
  EXPECT_EQ(errorOf([] { requireOutputPath(""); }), "output path is empty: expected a file name");
  // As root, a rename onto /dev/null would replace the device with a file.
  EXPECT_NE(errorOf([] { writeFileAtomically("/dev/null", "x"); }).find("/dev/null: is not a regular file"), std::string::npos);
  struct stat status {};
  ASSERT_EQ(::stat("/dev/null", &status), 0);
  EXPECT_TRUE(S_ISCHR(status.st_mode)) << "/dev/null is no longer a device";
  ASSERT_EQ(::mkfifo(file("fifo").c_str(), 0600), 0);
  EXPECT_NE(errorOf([&] { requireOutputPath(file("fifo")); }).find("is not a regular file"), std::string::npos);
  EXPECT_NO_THROW(requireOutputPath(file("new.csv")));
  EXPECT_EQ(entries(), 1);  // the FIFO only: nothing was written
}

TEST_F(FilesTest, AFailedWriteKeepsTheOldFileAndNoTemporary) {
  const std::string path = file("ref.csv");
  writeFileAtomically(path, "old\n");
  EXPECT_THROW(writeFileAtomically(path,
                                   [](std::ostream& out) {
                                     out << "half a fi";
                                     throw InputError("the producer failed");
                                   }),
               InputError);
  EXPECT_EQ(slurp(path), "old\n");
  EXPECT_EQ(entries(), 1);
}

TEST_F(FilesTest, AnExistingFileKeepsItsPermissionsAndALinkStaysALink) {
  const std::string path = file("ref.csv"), link = file("link.csv");
  writeFileAtomically(path, "old\n");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  fs::create_symlink(path, link);
  writeFileAtomically(link, "new\n");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(path), "new\n");
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

// A writer killed (SIGKILL: no handler runs) in the middle of its content leaves the old file
// and a temporary named after its PID; the next write beside it removes that temporary.
TEST_F(FilesTest, AWriterKilledMidWayLeavesTheOldFileAndATemporaryTheNextWriteRemoves) {
  const std::string path = file("ref.csv");
  writeFileAtomically(path, "old\n");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    try {
      writeFileAtomically(path, [&](std::ostream& out) {
        for (int i = 0; i < 200000; ++i) out << "0.123456789,";  // past the write buffer: on disk
        out.flush();
        const char byte = 'x';
        if (::write(ready[1], &byte, 1) != 1) ::_exit(2);
        while (true) ::pause();  // killed here, mid-write
      });
    } catch (...) {
    }
    ::_exit(3);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  const std::string temporary = temporaryPathFor(path, child);
  EXPECT_EQ(fs::path(temporary).filename().string(), ".ref.csv.coni-tmp." + std::to_string(child));
  EXPECT_GT(fs::file_size(temporary), 1000000u) << "the child had written part of its content";
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

  EXPECT_EQ(slurp(path), "old\n") << "the killed write must not touch the old file";
  EXPECT_TRUE(fs::exists(temporary));
  writeFileAtomically(path, "new\n");  // the rerun
  EXPECT_EQ(slurp(path), "new\n");
  EXPECT_FALSE(fs::exists(temporary)) << "the stale temporary of a dead writer is removed";
  EXPECT_EQ(entries(), 1);
}

TEST_F(FilesTest, TemporariesOfLiveWritersAndOtherFilesAreKept) {
  const std::string path = file("ref.csv");
  // PID 1 is always alive: its temporary may be a write in progress.
  const std::string live = temporaryPathFor(path, 1);
  writeFileAtomically(live, "in progress");
  // Names that only look similar belong to someone else.
  for (const char* name : {".ref.csv.coni-tmp.", ".ref.csv.coni-tmp.12x", ".other.csv.coni-tmp.999999999", "ref.csv.tmp.1"})
    writeFileAtomically(file(name), "keep");
  writeFileAtomically(path, "new\n");
  EXPECT_TRUE(fs::exists(live));
  EXPECT_EQ(entries(), 6);
}

TEST_F(FilesTest, InputsRefuseDirectoriesDevicesAndOversizedFiles) {
  EXPECT_EQ(errorOf([&] { readInputFile(folder_.string(), 100); }), folder_.string() + ": is a directory, expected a file");
  EXPECT_EQ(errorOf([] { readInputFile("/dev/zero", 100); }), "/dev/zero: is a device, expected a file");
  EXPECT_EQ(errorOf([&] { readInputFile(file("none"), 100); }), file("none") + ": cannot open file");
  writeFileAtomically(file("big"), std::string(3u << 20, 'x'));
  EXPECT_EQ(errorOf([&] { readInputFile(file("big"), 2u << 20); }), file("big") + ": larger than the limit of 2 MiB for this kind of file");
  EXPECT_EQ(readInputFile(file("big"), 3u << 20).size(), 3u << 20);
  EXPECT_NO_THROW(requireInputFile(file("big")));
  EXPECT_THROW(requireInputFile(folder_.string()), InputError);
  // A pipe with no writer reads as empty instead of blocking.
  ASSERT_EQ(::mkfifo(file("fifo").c_str(), 0600), 0);
  EXPECT_EQ(readInputFile(file("fifo"), 100), "");
}

TEST_F(FilesTest, AReadErrorIsNamed) {
  if (!fs::exists("/proc/self/mem")) GTEST_SKIP() << "no /proc";
  // Reading /proc/self/mem at offset 0 fails (nothing is mapped there): EIO.
  EXPECT_NE(errorOf([] { readInputFile("/proc/self/mem", 100); }).find("/proc/self/mem: cannot read ("), std::string::npos);
}

// A pipe gives its bytes once: the lines are read once, in blocks, and a byte limit refuses an
// endless input after at most that much (the writer is still writing), not at its end.
TEST_F(FilesTest, InputLinesReadAPipeOnceAndRefuseItPastTheByteLimitWhileReading) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::thread writer([fd = fds[1]] {
    const std::string line(99, 'x');
    for (int i = 0; i < 100000; ++i)  // 10 MB, far past the limit
      if (::write(fd, (line + "\n").data(), 100) != 100) break;  // EPIPE once the reader gave up
    ::close(fd);
  });
  std::signal(SIGPIPE, SIG_IGN);
  const std::string path = "/proc/self/fd/" + std::to_string(fds[0]);
  std::string error;
  int lines = 0;
  {
    InputLines in(path, 1 << 20);
    EXPECT_TRUE(in.startsWith("xx"));  // a look ahead consumes nothing
    std::string_view line;
    error = errorOf([&] {
      while (in.next(line)) ++lines;
    });
  }
  ::close(fds[0]);
  writer.join();
  EXPECT_NE(error.find("larger than the limit of 1 MiB"), std::string::npos) << error;
  // Refused within one block (64 KiB, 656 lines) of the limit, and no line past it.
  EXPECT_GT(lines, 10485 - 656);
  EXPECT_LE(lines, 10486);
}

TEST_F(FilesTest, InputLinesGiveEachLineOnceAndTellALastLineWithoutItsEnd) {
  const std::string text = "a\n\nbc\nlast";
  InputLines in{std::string_view(text)};
  std::string_view line;
  std::vector<std::string> seen;
  bool cut = false;
  while (in.next(line)) seen.emplace_back(line), cut = in.cut();
  EXPECT_EQ(seen, (std::vector<std::string>{"a", "", "bc", "last"}));
  EXPECT_TRUE(cut);
  writeFileAtomically(file("f.txt"), "one\ntwo\n");
  InputLines from_file(file("f.txt"), 100);
  ASSERT_TRUE(from_file.next(line));
  EXPECT_EQ(line, "one");
  EXPECT_EQ(from_file.rest(), "two\n");
  EXPECT_NE(errorOf([&] { InputLines too_small(file("f.txt"), 4); }).find("larger than the limit"), std::string::npos);
}

// Two outputs of one command on one file: the second would overwrite the first.
TEST_F(FilesTest, OutputsNamingOneFileAreRefusedByPathLinkOrInode) {
  const std::string a = file("a.csv"), b = file("b.csv");
  EXPECT_NO_THROW(requireDistinctOutputs({{"-o", a}, {"--playback", b}, {"--other", ""}}));
  const std::string same = errorOf([&] { requireDistinctOutputs({{"-o", a}, {"--playback", file("x/../a.csv")}}); });
  EXPECT_NE(same.find("'-o " + a + "' and '--playback "), std::string::npos) << same;
  EXPECT_NE(same.find("name the same file"), std::string::npos) << same;
  writeFileAtomically(a, "x");
  fs::create_symlink(a, file("link.csv"));
  EXPECT_NE(errorOf([&] { requireDistinctOutputs({{"-o", a}, {"--playback", file("link.csv")}}); }), "no error");
  fs::create_hard_link(a, file("hard.csv"));
  EXPECT_NE(errorOf([&] { requireDistinctOutputs({{"-o", file("hard.csv")}, {"--playback", a}}); }), "no error");
  fs::create_symlink(file("missing.csv"), file("dangling.csv"));  // the file a dangling link would make
  EXPECT_NE(errorOf([&] { requireDistinctOutputs({{"-o", file("missing.csv")}, {"--playback", file("dangling.csv")}}); }),
            "no error");
}

// A dangling link is written through, as a shell's '>' does: its target is made, the link kept.
TEST_F(FilesTest, ADanglingLinkIsWrittenThroughToItsTarget) {
  fs::create_symlink("target.csv", file("link.csv"));  // relative: from the link's folder
  writeFileAtomically(file("link.csv"), "through\n");
  EXPECT_TRUE(fs::is_symlink(file("link.csv")));
  EXPECT_EQ(slurp(file("target.csv")), "through\n");
  fs::create_symlink(file("no/such/target.csv"), file("lost.csv"));
  const std::string error = errorOf([&] { writeFileAtomically(file("lost.csv"), "x"); });
  EXPECT_NE(error.find("a symbolic link to '" + file("no/such/target.csv") + "', whose folder"), std::string::npos) << error;
  EXPECT_TRUE(fs::is_symlink(file("lost.csv")));
}

TEST(Escape, ControlCharactersAreShownEscapedOnOneLine) {
  EXPECT_EQ(escapeControl("a\nb\tc\rd\x1b" "e\\f"), "a\\nb\\tc\\rd\\x1be\\f");
  // The digest every results file's spec_hash holds: its offset basis is 1469598103934665603
  // (the standard's 14695981039346656037 without its last digit), kept so that old results
  // files still resume; what matters is that it is fixed and that a changed byte changes it.
  EXPECT_EQ(fnv1a64Hex(""), "14650fb0739d0383");
  EXPECT_EQ(fnv1a64Hex("a"), "44bd8ad473cd9906");
  EXPECT_NE(fnv1a64Hex("ab"), fnv1a64Hex("aa"));
}

// The pages' and reports' bytes: exactly & < > " become entities, ' and the rest stay.
TEST(Escape, HtmlEscapesTheFourCharactersThePagesNeed) {
  EXPECT_EQ(escapeHtml("a<b>&\"c\"'d\xc3\xa9"), "a&lt;b&gt;&amp;&quot;c&quot;'d\xc3\xa9");
  EXPECT_EQ(escapeHtml(""), "");
}

TEST(Escape, FixedWritesTheDigitsAsked) {
  EXPECT_EQ(formatFixed(0.30, 2), "0.30");
  EXPECT_EQ(formatFixed(2.0 / 3.0, 3), "0.667");
  EXPECT_EQ(formatFixed(-1.25, 0), "-1");
  EXPECT_EQ(formatFixed(std::numeric_limits<double>::quiet_NaN(), 1), "nan");
  EXPECT_EQ(formatFixed(-std::numeric_limits<double>::infinity(), 1), "-inf");
}

}  // namespace
}  // namespace coni
