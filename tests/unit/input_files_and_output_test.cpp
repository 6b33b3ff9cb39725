// The files people name on the command line and the output the programs write, where a
// mistake or a full disk used to end a program with an uncaught exception (issue 29): each is
// now one clear error, or counted and reported.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "console/common/link_flags.h"
#include "console/common/master_config.h"
#include "console/common/program.h"
#include "console/display/hud.h"
#include "console/sim/rig_config.h"
#include "core/io/bounded_file.h"
#include "core/link/curve_keys.h"

namespace pd {
namespace {

namespace fs = std::filesystem;

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          fmt::format("pd-input-files-{}-{}", ::getpid(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return (dir / name).string();
  }
  fs::path dir;
};

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

using BoundedFile = TempDir;

TEST_F(BoundedFile, AFolderAMissingFileAndAnEndlessDeviceAreEachNamed) {
  auto folder = io::read_bounded_file(dir.string(), 1024, "a test file");
  ASSERT_FALSE(folder);
  EXPECT_EQ(folder.error(), dir.string() + ": is a folder, not a test file");
  auto missing = io::read_bounded_file((dir / "nothing").string(), 1024, "a test file");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(has(missing.error(), "nothing: cannot read: No such file or directory")) << missing.error();
  const auto start = std::chrono::steady_clock::now();
  auto endless = io::read_bounded_file("/dev/zero", 1 << 20, "a test file");
  ASSERT_FALSE(endless);
  EXPECT_EQ(endless.error(), "/dev/zero: larger than 1 MiB: too large for a test file");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5)) << "read no further than the bound";
}

TEST_F(BoundedFile, TheLargestValidSizeIsReadAndOneByteMoreIsRefused) {
  const std::string exact = write("exact", std::string(4096, 'x'));
  auto ok = io::read_bounded_file(exact, 4096, "a test file");
  ASSERT_TRUE(ok) << ok.error();
  EXPECT_EQ(ok->size(), 4096u);
  const std::string over = write("over", std::string(4097, 'x'));
  auto refused = io::read_bounded_file(over, 4096, "a test file");
  ASSERT_FALSE(refused);
  EXPECT_TRUE(has(refused.error(), "larger than 4 KiB")) << refused.error();
  // A pipe has no size to check beforehand: the read itself stops at the bound.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string data(10000, 'y');   // within the pipe's buffer: the write never waits
  ASSERT_EQ(::write(fds[1], data.data(), data.size()), static_cast<ssize_t>(data.size()));
  ::close(fds[1]);
  auto piped = io::read_bounded_file(fmt::format("/dev/fd/{}", fds[0]), 4096, "a test file");
  ::close(fds[0]);
  ASSERT_FALSE(piped);
  EXPECT_TRUE(has(piped.error(), "larger than 4 KiB")) << piped.error();
}

TEST_F(BoundedFile, AFileWithoutItsMagicIsRefusedAtItsFirstBytes) {
  const std::string good = write("good", "# pd-hid-recording 1\nrest\n");
  EXPECT_TRUE(io::read_bounded_file(good, 1 << 20, "a recording", "# pd-hid-recording"));
  auto zero = io::read_bounded_file("/dev/zero", size_t{1} << 30, "a recording", "# pd-hid-recording");
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error(), "/dev/zero: not a recording");
  auto empty = io::read_bounded_file(write("empty", ""), 1 << 20, "a recording", "# pd-hid-recording");
  ASSERT_FALSE(empty);
  EXPECT_TRUE(has(empty.error(), "not a recording"));
}

using ConfigFiles = TempDir;

TEST_F(ConfigFiles, ARigConfigurationThatIsAFolderOrEndlessIsAClearError) {
  auto folder = sim::load_rig_config(dir.string());
  ASSERT_FALSE(folder);
  EXPECT_TRUE(has(folder.error(), "is a folder, not a rig configuration")) << folder.error();
  auto endless = sim::load_rig_config("/dev/zero");
  ASSERT_FALSE(endless);
  EXPECT_TRUE(has(endless.error(), "too large for a rig configuration")) << endless.error();
}

// Found by tests/fuzz/config_fuzz: a number beyond a double's range is nlohmann's out_of_range,
// not its parse_error, and escaped the loader (pd-sim ended in std::terminate).
TEST_F(ConfigFiles, ARigConfigurationWithANumberBeyondADoubleIsAClearError) {
  auto huge = sim::load_rig_config(write("huge.json", R"({"link": {"delay_ms": 1e400}})"));
  ASSERT_FALSE(huge);
  EXPECT_TRUE(has(huge.error(), "huge.json: not valid JSON")) << huge.error();
}

TEST_F(ConfigFiles, AMasterConfigurationThatIsAFolderIsAClearError) {
  auto folder = console::load_master_config(dir.string(), 0x046d, 0xc626);
  ASSERT_FALSE(folder);
  EXPECT_TRUE(has(folder.error(), "is a folder, not a master configuration")) << folder.error();
}

using KeyFiles = TempDir;

TEST_F(KeyFiles, APublicKeyGivenAsTheSecretKeyIsNamedSo) {
  const auto k = link::generate_keypair();
  ASSERT_TRUE(k);
  const std::string base = (dir / "remote").string();
  ASSERT_TRUE(link::write_keypair(base, *k, false));
  auto pub = link::read_keypair(base + ".pub");
  ASSERT_FALSE(pub);
  EXPECT_EQ(pub.error(), fmt::format("{0}.pub: this is a public key; give the secret key {0}.key", base));
  // A list of operators' keys is no key pair either, whatever its name.
  const std::string list = write("operators", k->public_key + " bench\n");
  ::chmod(list.c_str(), 0644);
  auto from_list = link::read_keypair(list);
  ASSERT_FALSE(from_list);
  EXPECT_TRUE(has(from_list.error(), "this is a public key")) << from_list.error();
  // A secret key that others can read is still refused as such.
  ASSERT_EQ(::chmod((base + ".key").c_str(), 0644), 0);
  auto open_key = link::read_keypair(base + ".key");
  ASSERT_FALSE(open_key);
  EXPECT_TRUE(has(open_key.error(), "others can read this secret key")) << open_key.error();
}

TEST_F(KeyFiles, AKeyFileThatIsAFolderOrEndlessIsAClearError) {
  auto folder = link::read_keypair(dir.string());
  ASSERT_FALSE(folder);
  EXPECT_TRUE(has(folder.error(), "is a folder, not a key file")) << folder.error();
  auto endless = link::read_public_keys("/dev/zero");
  ASSERT_FALSE(endless);
  EXPECT_TRUE(has(endless.error(), "too large for a key file")) << endless.error();
}

TEST(Endpoints, PortsOutsideTheRangeAndMalformedEndpointsAreRefused) {
  using console::check_endpoint;
  for (const char* good : {"tcp://*:5570", "tcp://127.0.0.1:1", "tcp://robot.local:65535", "tcp://[::1]:5570",
                           "ipc:///run/pd/link"})
    EXPECT_TRUE(check_endpoint(good, true)) << good;
  EXPECT_TRUE(check_endpoint("tcp://127.0.0.1:*", true)) << "any free port, for --listen";
  EXPECT_FALSE(check_endpoint("tcp://127.0.0.1:*", false)) << "a console connects to one port";
  EXPECT_FALSE(check_endpoint("tcp://*:5570", false)) << "and to one host";
  struct Bad {
    const char* endpoint;
    const char* says;
  };
  for (const Bad& b : {Bad{"tcp://127.0.0.1:99999", "the port '99999' is not one of 1-65535"},
                       Bad{"tcp://127.0.0.1:0", "the port '0'"}, Bad{"tcp://127.0.0.1:-1", "the port '-1'"},
                       Bad{"tcp://127.0.0.1:55x", "the port '55x'"}, Bad{"tcp://127.0.0.1", "no port"},
                       Bad{"tcp://[::1]", "no port"}, Bad{"tcp://:5570", "host name or address"},
                       Bad{"127.0.0.1:5570", "expected tcp://HOST:PORT"}, Bad{"udp://1.2.3.4:5", "expected tcp://HOST:PORT"},
                       Bad{"ipc://", "needs a path"}}) {
    auto r = check_endpoint(b.endpoint, true);
    ASSERT_FALSE(r) << b.endpoint;
    EXPECT_TRUE(has(r.error(), b.says)) << b.endpoint << ": " << r.error();
  }
}

TEST(Endpoints, TheFlagsRefuseThemNamingTheFlag) {
  console::LinkFlags f;
  auto flags = console::link_flags(f, link::LinkRole::Remote);
  const char* argv[] = {"pd-remote", "--listen", "tcp://127.0.0.1:99999"};
  auto r = cli::parse(3, const_cast<char**>(argv), flags);
  ASSERT_FALSE(r);
  EXPECT_TRUE(r.error().starts_with("--listen: ")) << r.error();
  auto cf = console::link_flags(f, link::LinkRole::Operator);
  const char* cargv[] = {"pd-console", "--connect=tcp://robot.local:70000"};
  auto c = cli::parse(2, const_cast<char**>(cargv), cf);
  ASSERT_FALSE(c);
  EXPECT_TRUE(c.error().starts_with("--connect: ")) << c.error();
}

TEST(LineLog, LinesThatCannotBeWrittenAreCountedNotFatal) {
  auto log = console::LineLog::open("/dev/full");
  ASSERT_TRUE(log) << log.error();
  for (int i = 0; i < 2000; ++i) (*log)->line(fmt::format("{},a trace line of some length", i));
  EXPECT_FALSE((*log)->close());
  EXPECT_EQ((*log)->lines(), 2000u);
  EXPECT_EQ((*log)->lost(), 2000u) << "every line, those still gathered at the close too";
  EXPECT_EQ((*log)->error(), "No space left on device");
}

using LineLogFile = TempDir;

TEST_F(LineLogFile, EveryLineReachesAFileThatTakesThem) {
  const std::string path = (dir / "trace.csv").string();
  auto log = console::LineLog::open(path);
  ASSERT_TRUE(log) << log.error();
  for (int i = 0; i < 3000; ++i) (*log)->line(fmt::format("{}", i));
  EXPECT_TRUE((*log)->close());
  EXPECT_EQ((*log)->lost(), 0u);
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) EXPECT_EQ(line, fmt::format("{}", n++));
  EXPECT_EQ(n, 3000);
  auto folder = console::LineLog::open(dir.string());
  ASSERT_FALSE(folder);
  EXPECT_TRUE(has(folder.error(), "cannot open for writing: Is a directory")) << folder.error();
}

TEST(ProgramOutput, AWriteToAFullDeviceIsCountedAndDoesNotThrow) {
  std::FILE* full = std::fopen("/dev/full", "w");
  ASSERT_NE(full, nullptr);
  const uint64_t before = console::unwritten_lines();
  console::say(full, "pd-test: a status line {}\n", 1);   // fmt::print throws std::system_error here
  console::say(full, "pd-test: two\nlines\n");
  EXPECT_EQ(console::unwritten_lines(), before + 3);
  std::fclose(full);
}

int throws_runtime_error(int, char**) { throw std::runtime_error("the map's octree lost a node"); }
int throws_int(int, char**) { throw 7; }
int returns_3(int, char**) { return 3; }

TEST(ProgramOutput, TheLastResortTurnsAnEscapedExceptionIntoOneLineAndExitStatus1) {
  char name[] = "pd-test";
  char* argv[] = {name, nullptr};
  EXPECT_EQ(console::run_main("pd-test", returns_3, 1, argv), 3);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(console::run_main("pd-test", throws_runtime_error, 1, argv), 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "pd-test: internal error: the map's octree lost a node (please report)\n");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(console::run_main("pd-test", throws_int, 1, argv), 1);
  const std::string other = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(other.starts_with("pd-test: internal error: ")) << other;
  EXPECT_EQ(std::count(other.begin(), other.end(), '\n'), 1);
}

TEST(Hud, OutagesAndLostMessagesAreTwoCountsEachNamed) {
  display::HudState s;
  s.link_up = true;
  s.link_losses = 0;
  s.lost_messages = 197;
  const auto lines = display::hud_lines(s, {});
  EXPECT_NE(std::find(lines.begin(), lines.end(), "0 outages, 197 msgs lost"), lines.end());
  for (const auto& l : lines) EXPECT_FALSE(has(l, " losses")) << "'losses' said outages where messages were lost: " << l;
}

}  // namespace
}  // namespace pd
